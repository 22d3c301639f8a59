// Bus backends: the UDP backend over real loopback sockets (bounded waits, no sleeps), the wire encoding,
// URI errors and the SocketCAN open errors.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>

#include "kart/can/bus.hpp"

namespace kart::can {
namespace {

using namespace std::chrono_literals;

TEST(WireFrameTest, EncodesLikeStructCanFrame) {
  CanFrame f;
  f.id = 0x117;
  f.extended = true;
  f.dlc = 4;
  f.data = {0x00, 0x00, 0xC7, 0x38, 0, 0, 0, 0};
  std::uint8_t b[kWireFrameSize];
  encode_wire(f, b);
  // can_id 0x80000117 little-endian, dlc 4, three zero bytes, data.
  const std::uint8_t expect[16] = {0x17, 0x01, 0x00, 0x80, 4, 0, 0, 0, 0x00, 0x00, 0xC7, 0x38, 0, 0, 0, 0};
  for (int i = 0; i < 16; ++i) EXPECT_EQ(b[i], expect[i]) << "byte " << i;
  EXPECT_EQ(decode_wire(b, 16), f);
  EXPECT_FALSE(decode_wire(b, 15));
  b[4] = 9;
  EXPECT_FALSE(decode_wire(b, 16));
  b[4] = 4;
  b[3] = 0x00;  // standard id flag with id 0x117: valid; with 0x1117 not
  b[1] = 0x11;
  EXPECT_FALSE(decode_wire(b, 16));
}

TEST(CansendTextTest, ParsesAndPrintsTheCanUtilsFormat) {
  const auto f = parse_cansend_string("100#50FB941100512AF5");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->id, 0x100u);
  EXPECT_FALSE(f->extended);
  EXPECT_EQ(f->dlc, 8);
  EXPECT_EQ(f->data[7], 0xF5);
  EXPECT_EQ(to_cansend_string(*f), "100#50FB941100512AF5");
  const auto e = parse_cansend_string("00000117#0000C738");
  ASSERT_TRUE(e);
  EXPECT_TRUE(e->extended);
  EXPECT_EQ(to_cansend_string(*e), "00000117#0000C738");
  EXPECT_FALSE(parse_cansend_string("800#00"));  // 0x800 is not an 11-bit id
  EXPECT_FALSE(parse_cansend_string("100#001122334455667788"));
  EXPECT_FALSE(parse_cansend_string("100#0"));
  EXPECT_FALSE(parse_cansend_string("10#00"));
  EXPECT_FALSE(parse_cansend_string("100##100"));
}

TEST(UdpBusTest, RoundTripBetweenTwoEndsOverLoopback) {
  // The "simulator" end knows no peer in advance (port 0): it answers whoever sent last.
  auto sim = open_bus("udp://127.0.0.1:0?listen=127.0.0.1:0");
  const std::uint16_t sim_port = udp_local_port(*sim);
  ASSERT_NE(sim_port, 0);
  auto driver = open_bus("udp://127.0.0.1:" + std::to_string(sim_port) + "?listen=0");
  ASSERT_NE(udp_local_port(*driver), 0);

  CanFrame reply;
  reply.id = 0x110;
  reply.dlc = 2;
  EXPECT_FALSE(sim->send(reply));  // nobody has spoken yet
  EXPECT_EQ(sim->stats().send_errors, 1u);

  CanFrame cmd;
  cmd.id = 0x100;
  cmd.dlc = 8;
  cmd.data = {1, 2, 3, 4, 5, 6, 7, 8};
  CanFrame ext;
  ext.id = 0x18FEF1FE;
  ext.extended = true;
  ext.dlc = 3;
  ext.data = {9, 8, 7, 0, 0, 0, 0, 0};
  ASSERT_TRUE(driver->send(cmd));
  ASSERT_TRUE(driver->send(ext));
  auto got = sim->receive(2s);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, cmd);
  got = sim->receive(2s);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, ext);

  reply.data = {0xAB, 0xCD, 0, 0, 0, 0, 0, 0};
  ASSERT_TRUE(sim->send(reply));
  got = driver->receive(2s);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, reply);
  EXPECT_EQ(driver->stats().sent, 2u);
  EXPECT_EQ(driver->stats().received, 1u);
  EXPECT_EQ(sim->stats().received, 2u);
  EXPECT_FALSE(driver->receive(0ns));  // nothing pending: a poll returns at once
}

TEST(UdpBusTest, MalformedDatagramsAndErrorFramesAreCountedNotReturned) {
  auto bus = open_bus("udp://127.0.0.1:0?listen=127.0.0.1:0");
  const std::uint16_t port = udp_local_port(*bus);
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(s, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  auto send_raw = [&](const std::uint8_t* p, std::size_t n) {
    ASSERT_EQ(::sendto(s, p, n, 0, reinterpret_cast<sockaddr*>(&to), sizeof to), static_cast<ssize_t>(n));
  };
  const std::uint8_t junk[5] = {1, 2, 3, 4, 5};
  send_raw(junk, sizeof junk);
  std::uint8_t w[kWireFrameSize];
  CanFrame bad_dlc;
  encode_wire(bad_dlc, w);
  w[4] = 12;
  send_raw(w, sizeof w);
  CanFrame busoff;  // an error frame of class CAN_ERR_BUSOFF (0x40)
  busoff.error = true;
  busoff.id = 0x40;
  busoff.dlc = 8;
  encode_wire(busoff, w);
  send_raw(w, sizeof w);
  CanFrame good;
  good.id = 0x123;
  good.dlc = 1;
  good.data[0] = 0x42;
  encode_wire(good, w);
  send_raw(w, sizeof w);
  ::close(s);
  const auto got = bus->receive(std::chrono::seconds(2));
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, good);
  EXPECT_EQ(bus->stats().malformed, 2u);
  EXPECT_EQ(bus->stats().error_frames, 1u);
  EXPECT_TRUE(bus->stats().bus_off);
  EXPECT_EQ(bus->stats().bus_off_events, 1u);
  EXPECT_EQ(bus->stats().received, 1u);
}

void expect_bus_error(const std::string& uri, const std::string& fragment) {
  try {
    open_bus(uri);
    ADD_FAILURE() << uri << " opened";
  } catch (const BusError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(BusOpenTest, ClearErrorsForBadUrisAndMissingInterfaces) {
  expect_bus_error("socketcan:nonexistent0", "no network interface named 'nonexistent0'");
  // On a kernel without AF_CAN (like the build machines) the error says so as well.
  const int fd = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
  if (fd < 0 && errno == EAFNOSUPPORT) expect_bus_error("socketcan:can0", "this kernel has no SocketCAN support");
  if (fd >= 0) ::close(fd);
  expect_bus_error("socketcan:lo", "not a CAN interface");
  expect_bus_error("socketcan:", "expected socketcan:IFNAME");
  expect_bus_error("can0", "unknown CAN bus");
  expect_bus_error("udp://127.0.0.1", "expected udp://HOST:PORT");
  expect_bus_error("udp://1.2.3:5", "not an IPv4 address");
  expect_bus_error("udp://127.0.0.1:70000", "bad port");
  expect_bus_error("udp://127.0.0.1:5?peer=3", "unknown option");
  auto a = open_bus("udp://127.0.0.1:9?listen=127.0.0.1:0");
  expect_bus_error("udp://127.0.0.1:9?listen=127.0.0.1:" + std::to_string(udp_local_port(*a)), "another process");
}

}  // namespace
}  // namespace kart::can
