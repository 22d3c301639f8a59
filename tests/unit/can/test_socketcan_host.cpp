// The SocketCAN backend on this host's own kernel (its own ctest entry, so that its skip on a kernel without
// AF_CAN shows as that one skip, while the other CAN tests show as passed).
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>

#include "kart/can/bus.hpp"

namespace kart::can {
namespace {

using namespace std::chrono_literals;

// The SocketCAN backend on this host's own kernel: two buses on one virtual CAN interface exchange a frame (a
// raw socket does not hear its own frames, a second one on the interface does). Needs AF_CAN and an interface
// that is up: `ip link add dev vcan0 type vcan && ip link set up vcan0` (KART_TEST_VCAN names another one). The
// build machines' kernel has no AF_CAN: the case skips there (tests/allowed-skips.txt) and vm_socketcan runs the
// backend in a VM.
TEST(SocketCanHostTest, ExchangesAFrameOnAVirtualCanInterface) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
  if (fd < 0 && errno == EAFNOSUPPORT) GTEST_SKIP() << "this kernel has no AF_CAN (SocketCAN)";
  if (fd >= 0) ::close(fd);
  const char* env = std::getenv("KART_TEST_VCAN");
  const std::string ifname = env && *env ? env : "vcan0";
  std::unique_ptr<Bus> a, b;
  try {
    a = open_bus("socketcan:" + ifname);
    b = open_bus("socketcan:" + ifname);
  } catch (const BusError& e) {
    GTEST_SKIP() << "no usable CAN interface '" << ifname << "' (" << e.what()
                 << "); ip link add dev vcan0 type vcan && ip link set up vcan0";
  }
  CanFrame f;
  f.id = 0x117;
  f.extended = true;
  f.dlc = 4;
  f.data = {0x00, 0x00, 0xC7, 0x38, 0, 0, 0, 0};
  ASSERT_TRUE(a->send(f));
  const auto got = b->receive(2s);
  ASSERT_TRUE(got) << "no frame on " << ifname << " within 2 s";
  EXPECT_EQ(*got, f);
}

}  // namespace
}  // namespace kart::can
