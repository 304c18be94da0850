# hal layer
