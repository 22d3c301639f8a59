// The DBC parser and the generic signal codec, against byte vectors worked out by hand.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>

#include "kart/can/dbc.hpp"

namespace kart::can {
namespace {

// A small database with awkward placements:
//  0x200 (4 bytes, Motorola):
//    M12 : 3|12@0+        MSB at byte 0 bit 3: byte 0 bits 3..0 hold the top 4 bits, byte 1 the low 8 bits.
//    T   : 21|10@0- (0.5,-10)  MSB at byte 2 bit 5: byte 2 bits 5..0 (top 6 bits), byte 3 bits 7..4 (low 4 bits).
//  0x201 (8 bytes, Intel):
//    I   : 10|12@1- (0.1,0)    LSB at byte 1 bit 2: byte 1 bits 2..7 (low 6 bits), byte 2 bits 0..5 (high 6 bits).
//    F   : 63|1@1+             the last bit of the frame.
//  0x18FEF1FE extended (DBC writes 0x80000000 | id = 2566844926).
constexpr const char* kTestDbc = R"(VERSION ""

NS_ :
	CM_
	BA_DEF_
	VAL_

BS_:

BU_: A B

BO_ 512 MOTO: 4 A
 SG_ M12 : 3|12@0+ (1,0) [0|4095] "" B
 SG_ T : 21|10@0- (0.5,-10) [-266|245.5] "degC" B,A

BO_ 513 INTEL: 8 A
 SG_ I : 10|12@1- (0.1,0) [-204.8|204.7] "m" B
 SG_ F : 63|1@1+ (1,0) [0|1] "" B

BO_ 2566844926 EXT: 8 B
 SG_ Speed : 0|16@1+ (0.01,0) [0|655.35] "km/h" A

CM_ "a comment that spans
two lines; with a semicolon inside";
CM_ SG_ 512 T "temperature";
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 10000;
BA_ "GenMsgCycleTime" BO_ 512 100;
VAL_ 513 F 1 "ON" 0 "OFF" ;
)";

TEST(DbcParserTest, ParsesMessagesSignalsAndValueTables) {
  const DbcDatabase db = parse_dbc(kTestDbc, "test.dbc");
  ASSERT_EQ(db.messages.size(), 3u);
  EXPECT_EQ(db.nodes, (std::vector<std::string>{"A", "B"}));
  const DbcMessage& moto = db.message("MOTO");
  EXPECT_EQ(moto.id, 0x200u);
  EXPECT_FALSE(moto.extended);
  EXPECT_EQ(moto.dlc, 4);
  EXPECT_EQ(moto.transmitter, "A");
  const DbcSignal& t = moto.signal("T");
  EXPECT_EQ(t.start_bit, 21);
  EXPECT_EQ(t.length, 10);
  EXPECT_EQ(t.byte_order, ByteOrder::motorola);
  EXPECT_TRUE(t.is_signed);
  EXPECT_DOUBLE_EQ(t.factor, 0.5);
  EXPECT_DOUBLE_EQ(t.offset, -10.0);
  EXPECT_DOUBLE_EQ(t.minimum, -266.0);
  EXPECT_DOUBLE_EQ(t.maximum, 245.5);
  EXPECT_EQ(t.unit, "degC");
  EXPECT_EQ(t.receivers, (std::vector<std::string>{"B", "A"}));
  const DbcMessage* ext = db.find(0x18FEF1FE, true);
  ASSERT_NE(ext, nullptr);
  EXPECT_EQ(ext->name, "EXT");
  EXPECT_EQ(db.find(0x18FEF1FE, false), nullptr);
  const DbcSignal& f = db.message("INTEL").signal("F");
  EXPECT_EQ(value_name(f, 1), "ON");
  EXPECT_EQ(value_name(f, 0), "OFF");
  EXPECT_EQ(value_name(f, 2), "");
}

TEST(DbcCodecTest, MotorolaUnsignedCrossingBytesMatchesHandVector) {
  const DbcDatabase db = parse_dbc(kTestDbc);
  const DbcSignal& m12 = db.message("MOTO").signal("M12");
  // 0xABC: top nibble 0xA into byte 0 bits 3..0, low byte 0xBC into byte 1.
  std::array<std::uint8_t, 8> d{};
  EXPECT_EQ(encode_signal(m12, 0xABC, d.data()), EncodeResult::exact);
  EXPECT_EQ(d, (std::array<std::uint8_t, 8>{0x0A, 0xBC, 0, 0, 0, 0, 0, 0}));
  // Decoding ignores the bits that are not the signal's: byte 0 bits 7..4 set.
  const std::array<std::uint8_t, 8> in{0xF5, 0x01, 0xFF, 0xFF, 0, 0, 0, 0};
  EXPECT_EQ(extract_raw(m12, in.data()), 0x501u);
}

TEST(DbcCodecTest, MotorolaSignedScaledMatchesHandVector) {
  const DbcDatabase db = parse_dbc(kTestDbc);
  const DbcSignal& t = db.message("MOTO").signal("T");
  // -60.5 degC: raw = (-60.5 - (-10)) / 0.5 = -101; 10-bit two's complement 1024 - 101 = 923 = 0b11100_11011.
  // Top 6 bits 111001 = 0x39 -> byte 2 bits 5..0; low 4 bits 1011 -> byte 3 bits 7..4 = 0xB0.
  std::array<std::uint8_t, 8> d{};
  EXPECT_EQ(encode_signal(t, -60.5, d.data()), EncodeResult::exact);
  EXPECT_EQ(d, (std::array<std::uint8_t, 8>{0, 0, 0x39, 0xB0, 0, 0, 0, 0}));
  EXPECT_EQ(extract_raw(t, d.data()), 923u);
  EXPECT_EQ(extract_signed(t, d.data()), -101);
  EXPECT_DOUBLE_EQ(decode_signal(t, d.data()), -60.5);
  // Encoding leaves the neighbours alone: M12 stays 0xABC.
  const DbcSignal& m12 = db.message("MOTO").signal("M12");
  encode_signal(m12, 0xABC, d.data());
  EXPECT_EQ(d, (std::array<std::uint8_t, 8>{0x0A, 0xBC, 0x39, 0xB0, 0, 0, 0, 0}));
  EXPECT_DOUBLE_EQ(decode_signal(t, d.data()), -60.5);
}

TEST(DbcCodecTest, IntelSignedScaledCrossingBytesMatchesHandVector) {
  const DbcDatabase db = parse_dbc(kTestDbc);
  const DbcSignal& i = db.message("INTEL").signal("I");
  // 123.4 m: raw 1234 = 0x4D2 = 0100 1101 0010. Low 6 bits 010010 = 0x12 -> byte 1 bits 2..7 = 0x12 << 2 = 0x48;
  // high 6 bits 010011 = 0x13 -> byte 2 bits 0..5.
  std::array<std::uint8_t, 8> d{};
  EXPECT_EQ(encode_signal(i, 123.4, d.data()), EncodeResult::exact);
  EXPECT_EQ(d, (std::array<std::uint8_t, 8>{0, 0x48, 0x13, 0, 0, 0, 0, 0}));
  EXPECT_NEAR(decode_signal(i, d.data()), 123.4, 1e-9);
  // -204.8: raw -2048 = 0x800: only the sign bit, byte 2 bit 5.
  d = {};
  encode_signal(i, -204.8, d.data());
  EXPECT_EQ(d, (std::array<std::uint8_t, 8>{0, 0, 0x20, 0, 0, 0, 0, 0}));
  EXPECT_NEAR(decode_signal(i, d.data()), -204.8, 1e-9);
  const DbcSignal& f = db.message("INTEL").signal("F");
  d = {};
  encode_signal(f, 1, d.data());
  EXPECT_EQ(d[7], 0x80);
}

TEST(DbcCodecTest, EncodeSaturatesRoundsAndRejectsNonFinite) {
  const DbcDatabase db = parse_dbc(kTestDbc);
  const DbcSignal& i = db.message("INTEL").signal("I");
  std::array<std::uint8_t, 8> d{};
  EXPECT_EQ(encode_signal(i, 1e6, d.data()), EncodeResult::saturated);
  EXPECT_EQ(extract_signed(i, d.data()), 2047);
  EXPECT_EQ(encode_signal(i, -1e6, d.data()), EncodeResult::saturated);
  EXPECT_EQ(extract_signed(i, d.data()), -2048);
  EXPECT_EQ(encode_signal(i, 0.04, d.data()), EncodeResult::rounded);
  EXPECT_EQ(extract_signed(i, d.data()), 0);
  EXPECT_EQ(encode_signal(i, std::nan(""), d.data()), EncodeResult::not_finite);
  EXPECT_EQ(extract_signed(i, d.data()), 0);
  const DbcSignal& m12 = db.message("MOTO").signal("M12");
  EXPECT_EQ(encode_signal(m12, -3, d.data()), EncodeResult::saturated);
  EXPECT_EQ(extract_raw(m12, d.data()), 0u);
}

void expect_error(const std::string& text, const std::string& fragment) {
  try {
    parse_dbc(text, "bad.dbc");
    ADD_FAILURE() << "parsed without error: " << text;
  } catch (const DbcError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(DbcParserTest, RejectsMalformedDatabasesWithLineAndReason) {
  const std::string head = "BO_ 256 M: 2 A\n";
  expect_error(head + " SG_ S : 12|8@1+ (1,0) [0|0] \"\" B\n", "does not fit in 2 bytes");
  expect_error(head + " SG_ S : 8|2@0+ (1,0) [0|0] \"\" B\n", "does not fit");
  expect_error(head + " SG_ S : 0|8@1+ (1,0) [0|0] \"\" B\n SG_ U : 7|1@0+ (1,0) [0|0] \"\" B\n", "overlaps");
  expect_error(head + " SG_ S : 0|8@2+ (1,0) [0|0] \"\" B\n", "byte order");
  expect_error(head + " SG_ S : 0|8@1+ (0,0) [0|0] \"\" B\n", "factor must not be zero");
  expect_error(head + " SG_ S : 0|8@1+ (1x,0) [0|0] \"\" B\n", "bad number");
  expect_error(head + " SG_ S M : 0|8@1+ (1,0) [0|0] \"\" B\n", "multiplexed");
  expect_error(head + " SG_ S : 0|8@1+ (1,0) [0|0] \"\" B\n SG_ S : 8|8@1+ (1,0) [0|0] \"\" B\n", "duplicate signal");
  expect_error(head + "BO_ 256 N: 2 A\n", "duplicate message id");
  expect_error("BO_ 4096 M: 8 A\n", "does not fit 11 bits");
  expect_error("BO_ 256 M: 9 A\n", "0..8 bytes");
  expect_error(" SG_ S : 0|8@1+ (1,0) [0|0] \"\" B\n", "SG_ outside a message");
  expect_error(head + "VAL_ 257 S 1 \"x\" ;\n", "unknown message");
  expect_error(head + "CM_ \"never closed;\n", "not terminated");
  expect_error(head + "FOO_ bar\n", "bad.dbc:2: unknown statement 'FOO_'");
  expect_error(head + "SIG_VALTYPE_ 256 S : 1;\n", "not supported");
}

TEST(DbcParserTest, LoadsTheShippedDatabase) {
  const DbcDatabase db = load_dbc_file(std::string(KART_SOURCE_DIR) + "/profiles/can/kart.dbc");
  EXPECT_EQ(db.version, "kart 1.0");
  EXPECT_EQ(db.message("KART_CMD").id, 0x100u);
  EXPECT_EQ(db.message("KART_FEEDBACK").id, 0x110u);
  EXPECT_EQ(value_name(db.message("KART_CMD").signal("Mode"), 2), "CONTROLLED_STOP");
  EXPECT_EQ(value_name(db.message("KART_FEEDBACK").signal("ControllerState"), 5), "FAULT");
  EXPECT_THROW(load_dbc_file("/nonexistent/kart.dbc"), DbcError);
}

}  // namespace
}  // namespace kart::can
