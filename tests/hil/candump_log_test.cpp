// SPDX-License-Identifier: Apache-2.0
// Unit tests of the candump log parser on hand-written lines.
#include "candump_log.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace {

using sslbpinn::hil::CandumpRecord;
using sslbpinn::hil::format_candump_frame;
using sslbpinn::hil::parse_candump_line;
using sslbpinn::hil::parse_candump_log;

std::vector<int> bytes_of(const CandumpRecord& r) {
  std::vector<int> v;
  for (auto b : r.data()) v.push_back(b);
  return v;
}

TEST(CandumpLog, ClassicStandardFrame) {
  const auto r = parse_candump_line("(1700000000.123456) vcan0 123#DEADBEEF");
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->time_ns, 1700000000'123456000LL);
  EXPECT_DOUBLE_EQ(r->time_s(), 1700000000.123456);
  EXPECT_EQ(r->iface, "vcan0");
  EXPECT_EQ(r->id, 0x123U);
  EXPECT_FALSE(r->extended);
  EXPECT_FALSE(r->fd);
  EXPECT_FALSE(r->rtr);
  EXPECT_FALSE(r->error);
  EXPECT_EQ(bytes_of(*r), (std::vector<int>{0xDE, 0xAD, 0xBE, 0xEF}));
  EXPECT_EQ(r->direction, 0);
}

TEST(CandumpLog, ExtendedFrameWithSeparatorsAndLowerCase) {
  const auto r = parse_candump_line("(0000000012.000001) can1 1abcde00#01.02.a0\n");
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->time_ns, 12'000001000LL);
  EXPECT_EQ(r->iface, "can1");
  EXPECT_EQ(r->id, 0x1ABCDE00U);
  EXPECT_TRUE(r->extended);
  EXPECT_EQ(bytes_of(*r), (std::vector<int>{0x01, 0x02, 0xA0}));
}

TEST(CandumpLog, ShortStandardIdIsStillStandardAndZeroLengthFrame) {
  const auto r = parse_candump_line("(1.5) vcan0 00A#");
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->time_ns, 1'500000000LL);
  EXPECT_EQ(r->id, 0x00AU);
  EXPECT_FALSE(r->extended);
  EXPECT_EQ(r->len, 0);
  EXPECT_TRUE(r->data().empty());
}

TEST(CandumpLog, CanFdFrame) {
  std::string line = "(1700000000.000002) vcan0 181##1";
  for (int i = 0; i < 12; ++i) line += "A5";
  const auto r = parse_candump_line(line);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->fd);
  EXPECT_EQ(r->fd_flags, sslbpinn::hil::kCanFdBrs);
  EXPECT_EQ(r->len, 12);
  EXPECT_EQ(bytes_of(*r), std::vector<int>(12, 0xA5));
  EXPECT_EQ(format_candump_frame(*r), line.substr(line.find(' ', line.find(' ') + 1) + 1));
}

TEST(CandumpLog, RemoteErrorAndRawDlcFrames) {
  const auto rtr = parse_candump_line("(1.000000) vcan0 7FF#R4");
  ASSERT_TRUE(rtr.has_value());
  EXPECT_TRUE(rtr->rtr);
  EXPECT_EQ(rtr->len, 4);
  EXPECT_TRUE(rtr->data().empty());
  EXPECT_EQ(format_candump_frame(*rtr), "7FF#R4");

  const auto err = parse_candump_line("(1.000000) can0 20000040#0000000000000000");
  ASSERT_TRUE(err.has_value());
  EXPECT_TRUE(err->error);
  EXPECT_FALSE(err->extended);
  EXPECT_EQ(err->id, 0x40U);  // CAN_ERR_BUSOFF
  EXPECT_EQ(format_candump_frame(*err), "20000040#0000000000000000");

  const auto raw = parse_candump_line("(1.000000) can0 123#1122334455667788_C T");
  ASSERT_TRUE(raw.has_value());
  EXPECT_EQ(raw->len8_dlc, 0xC);
  EXPECT_EQ(raw->direction, 'T');
  EXPECT_EQ(format_candump_frame(*raw), "123#1122334455667788_C");
}

TEST(CandumpLog, RejectsMalformedLines) {
  const char* bad[] = {
      "vcan0 123#00",                           // no timestamp
      "(1.0) vcan0 123",                        // no '#'
      "(1.0) vcan0 1234#00",                    // 4-digit ID
      "(1.0) vcan0 800#00",                     // standard ID above 0x7FF
      "(1.0) vcan0 123#0",                      // odd hex digits
      "(1.0) vcan0 123#001122334455667788",     // 9 classic bytes
      "(1.0) vcan0 123#0G",                     // non-hex
      "(1.0) vcan0 123##100112233445566778899", // 9-byte FD frame: invalid FD length
      "(1.0) vcan0 123#00_9",                   // raw DLC without 8 bytes
      "(1.x) vcan0 123#00",                     // bad timestamp
      "(1.0) vcan0 123#00 X",                   // unknown trailing field
      "(1.0) vcan0",                            // missing frame
  };
  for (const char* line : bad) {
    std::string err;
    EXPECT_FALSE(parse_candump_line(line, &err).has_value()) << line;
    EXPECT_FALSE(err.empty()) << line;
  }
}

// Times are int64 nanoseconds: the largest is 9223372036.854775807 s. Beyond it (any 11- or
// 12-digit second count, as a corrupted log may have) the line is refused, not wrapped around.
TEST(CandumpLog, TimestampBeyondInt64NanosecondsIsRefused) {
  const auto last = parse_candump_line("(9223372036.854775807) vcan0 123#00");
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->time_ns, INT64_MAX);
  for (const char* line : {"(9223372036.854775808) vcan0 123#00", "(9223372037) vcan0 123#00",
                           "(9223372037.000000) vcan0 123#00", "(999999999999.999999999) vcan0 123#00"}) {
    std::string err;
    EXPECT_FALSE(parse_candump_line(line, &err).has_value()) << line;
    EXPECT_NE(err.find("timestamp out of range"), std::string::npos) << line << ": " << err;
  }
}

TEST(CandumpLog, ParsesAWholeLogAndReportsBadLines) {
  std::istringstream in(
      "(1700000000.000100) vcan0 101#0000000001020304\n"
      "(1700000000.000200) vcan0 181#00000000010203FB\n"
      "\n"
      "garbage\n"
      "(1700000000.001100) vcan0 1ABCDE00#00000000\n");
  const auto log = parse_candump_log(in);
  ASSERT_EQ(log.records.size(), 3U);
  EXPECT_EQ(log.records[0].id, 0x101U);
  EXPECT_EQ(log.records[1].id, 0x181U);
  EXPECT_EQ(log.records[1].data()[7], 0xFB);
  EXPECT_TRUE(log.records[2].extended);
  EXPECT_EQ(log.records[2].time_ns - log.records[0].time_ns, 1'000'000);
  ASSERT_EQ(log.errors.size(), 1U);
  EXPECT_EQ(log.errors[0].line, 4U);
  EXPECT_EQ(log.errors[0].text, "garbage");
}

TEST(CandumpLog, RoundTripsItsOwnFormatting) {
  const char* frames[] = {"123#DEADBEEF", "1ABCDE00#00", "000#", "7FF#R", "181##0", "181##3" "00112233445566778899AABBCCDDEEFF"};
  for (const char* f : frames) {
    const auto r = parse_candump_line(std::string("(1.0) vcan0 ") + f);
    ASSERT_TRUE(r.has_value()) << f;
    EXPECT_EQ(format_candump_frame(*r), f);
  }
}

}  // namespace
