// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw: the real-time runtime of the SS-LbPINN controller (see firmware/src/fw_app.cpp).
#include "sslbpinn/firmware/fw_app.hpp"

int main(int argc, char** argv) { return sslbpinn::firmware::run_fw(argc, argv); }
