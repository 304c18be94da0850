# firmware layer
