// SPDX-License-Identifier: Apache-2.0
// CanBus helpers: the CAN_RAW_FILTER rule and error-frame decoding into bus state and counters.
#include "sslbpinn/hal/can_bus.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>

namespace sslbpinn::hal {
namespace {

TEST(CanFilter, MatchesIdWidthAndRejectsRemoteAndErrorFrames) {
  const canid_t ids[] = {0x061, 0x069, 0x1ABCDE | CAN_EFF_FLAG};
  EXPECT_TRUE(filter_accepts(ids, CanFrame::classic(0x061, {})));
  EXPECT_TRUE(filter_accepts(ids, CanFrame::classic(0x069, {1})));
  EXPECT_FALSE(filter_accepts(ids, CanFrame::classic(0x062, {})));
  CanFrame rtr = CanFrame::classic(0x061, {});
  rtr.raw.can_id |= CAN_RTR_FLAG;
  EXPECT_FALSE(filter_accepts(ids, rtr));
  // Same low bits, extended: a different identifier.
  EXPECT_FALSE(filter_accepts(ids, CanFrame::classic(0x061 | CAN_EFF_FLAG, {})));
  EXPECT_TRUE(filter_accepts(ids, CanFrame::classic(0x1ABCDE | CAN_EFF_FLAG, {})));
  EXPECT_FALSE(filter_accepts(ids, make_bus_off_error_frame()));
  EXPECT_TRUE(filter_accepts({}, CanFrame::classic(0x7FF, {})));
  EXPECT_FALSE(filter_accepts({}, make_bus_off_error_frame()));
}

TEST(CanErrorFrames, StateFollowsWarningPassiveBusOffAndRestart) {
  BusState s = BusState::error_active;
  CanCounters c;
  apply_error_frame(make_controller_error_frame(CAN_ERR_CRTL_TX_WARNING), s, c);
  EXPECT_EQ(s, BusState::error_warning);
  EXPECT_EQ(c.error_warning, 1U);
  apply_error_frame(make_controller_error_frame(CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_RX_WARNING), s, c);
  EXPECT_EQ(s, BusState::error_passive);
  EXPECT_EQ(c.error_passive, 1U);
  EXPECT_EQ(c.error_warning, 1U);  // passive wins when both bits arrive together
  apply_error_frame(make_bus_off_error_frame(), s, c);
  EXPECT_EQ(s, BusState::bus_off);
  EXPECT_EQ(c.bus_off, 1U);
  // A late warning does not lift bus-off; only a restart does.
  apply_error_frame(make_controller_error_frame(CAN_ERR_CRTL_TX_WARNING), s, c);
  EXPECT_EQ(s, BusState::bus_off);
  apply_error_frame(make_restarted_error_frame(), s, c);
  EXPECT_EQ(s, BusState::error_active);
  EXPECT_EQ(c.restarted, 1U);
  apply_error_frame(make_controller_error_frame(CAN_ERR_CRTL_TX_PASSIVE), s, c);
  apply_error_frame(make_controller_error_frame(CAN_ERR_CRTL_ACTIVE), s, c);
  EXPECT_EQ(s, BusState::error_active);
  apply_error_frame(make_tx_timeout_error_frame(), s, c);
  apply_error_frame(make_controller_error_frame(CAN_ERR_CRTL_RX_OVERFLOW), s, c);
  EXPECT_EQ(c.tx_timeouts, 1U);
  EXPECT_EQ(c.controller_overflow, 1U);
  EXPECT_EQ(c.error_frames, 9U);
  EXPECT_EQ(to_string(BusState::error_passive), "error-passive");
}

TEST(CanErrorFrames, ABusErrorCountsEveryClassItCarriesAndLeavesTheStateAlone) {
  BusState s = BusState::error_active;
  CanCounters c;
  // What a controller reports for a frame nobody acknowledged: ACK with BUSERROR and a protocol
  // error located in the ACK slot, plus the error counters (CAN_ERR_CNT) in data[6..7].
  const std::uint8_t ack[CAN_ERR_DLC] = {0, 0, CAN_ERR_PROT_UNSPEC, CAN_ERR_PROT_LOC_ACK, 0, 0, 88, 0};
  apply_error_frame(make_error_frame(CAN_ERR_ACK | CAN_ERR_BUSERROR | CAN_ERR_PROT | CAN_ERR_CNT, ack), s, c);
  EXPECT_EQ(c.ack_errors, 1U);
  EXPECT_EQ(c.bus_errors, 1U);
  EXPECT_EQ(c.protocol_errors, 1U);
  EXPECT_EQ(c.error_frames, 1U);
  EXPECT_EQ(s, BusState::error_active);
  // A stuff error and a shorted CAN_L, then a lost arbitration: each in its counter.
  const std::uint8_t stuff[CAN_ERR_DLC] = {0, 0, CAN_ERR_PROT_STUFF, CAN_ERR_PROT_LOC_DATA};
  apply_error_frame(make_error_frame(CAN_ERR_PROT | CAN_ERR_BUSERROR, stuff), s, c);
  const std::uint8_t trx[CAN_ERR_DLC] = {0, 0, 0, 0, CAN_ERR_TRX_CANL_SHORT_TO_GND};
  apply_error_frame(make_error_frame(CAN_ERR_TRX, trx), s, c);
  const std::uint8_t arb[CAN_ERR_DLC] = {3};
  apply_error_frame(make_error_frame(CAN_ERR_LOSTARB, arb), s, c);
  EXPECT_EQ(c.protocol_errors, 2U);
  EXPECT_EQ(c.bus_errors, 2U);
  EXPECT_EQ(c.transceiver_errors, 1U);
  EXPECT_EQ(c.lost_arbitration, 1U);
  EXPECT_EQ(c.ack_errors, 1U);
  EXPECT_EQ(c.error_frames, 4U);
  EXPECT_EQ(c.bus_off + c.error_passive + c.error_warning, 0U);
  EXPECT_EQ(s, BusState::error_active);
}

TEST(CanErrorFrames, AreNeverDataWhateverTheirPayload) {
  // An error frame whose class bits and payload also read as an MIT reply to host ID 0 from motor 1.
  const std::uint8_t reply_like[CAN_ERR_DLC] = {0x01, 0x80, 0x00, 0x80, 0x08, 0x00, 0x00, 0x00};
  for (const canid_t cls : {CAN_ERR_PROT, CAN_ERR_BUSERROR, CAN_ERR_TRX, CAN_ERR_LOSTARB, CAN_ERR_ACK, 0U}) {
    const CanFrame f = make_error_frame(cls, reply_like);
    EXPECT_TRUE(f.error());
    EXPECT_FALSE(f.is_classic_data());
    EXPECT_FALSE(filter_accepts({}, f));
    const canid_t host[] = {0x000, cls & CAN_SFF_MASK};
    EXPECT_FALSE(filter_accepts(host, f));
  }
}

TEST(CanFrameType, ClassicFactoryAccessorsAndEquality) {
  const CanFrame f = CanFrame::classic(0x123, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10});
  EXPECT_EQ(f.size(), 8U);  // cut to 8 bytes
  EXPECT_EQ(f.id(), 0x123U);
  EXPECT_FALSE(f.extended());
  CanFrame g = f;
  g.raw.data[12] = 0xAA;  // padding past len does not count
  EXPECT_EQ(f, g);
  g.raw.data[7] = 0;
  EXPECT_FALSE(f == g);
  const CanFrame x = CanFrame::classic(0x1234567 | CAN_EFF_FLAG, {});
  EXPECT_TRUE(x.extended());
  EXPECT_EQ(x.id(), 0x1234567U);
}

}  // namespace
}  // namespace sslbpinn::hal
