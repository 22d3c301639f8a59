// The participants' newest-sample hand-off (framework/mailbox.hpp): the newest sample wins, the older of two is
// dropped and counted, and a worker taking from a callback that keeps putting sees every stamp it takes rise.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "framework/mailbox.hpp"

namespace kart::dds {
namespace {

struct Sample {
  std::int64_t stamp_ns = 0;
  std::vector<int> data;
};
using Identity = Mailbox<Sample>::Identity;

Identity identity(std::int64_t seq) {
  Identity id;
  id.sequence_number(eprosima::fastrtps::rtps::SequenceNumber_t(0, static_cast<std::uint32_t>(seq)));
  return id;
}

TEST(Mailbox, TheNewestWaitsAndTheOlderOfTwoIsDropped) {
  Mailbox<Sample> box;
  Sample out;
  Identity id;
  EXPECT_FALSE(box.take(std::chrono::milliseconds(1), out, id)) << "nothing waits";
  EXPECT_TRUE(box.put(Sample{10, {1}}, identity(1), 10));
  EXPECT_TRUE(box.put(Sample{20, {2}}, identity(2), 20));   // replaces the one waiting
  EXPECT_FALSE(box.put(Sample{15, {3}}, identity(3), 15));  // older than the one waiting: dropped
  EXPECT_EQ(box.dropped(), 2u);
  ASSERT_TRUE(box.take(std::chrono::milliseconds(1), out, id));
  EXPECT_EQ(out.stamp_ns, 20);
  EXPECT_EQ(out.data, std::vector<int>{2});
  EXPECT_EQ(id.sequence_number().to64long(), 2);
  EXPECT_FALSE(box.take(std::chrono::milliseconds(1), out, id)) << "taken once only";
  // Into an empty box nothing is dropped, whatever the stamp.
  EXPECT_TRUE(box.put(Sample{5, {4}}, identity(4), 5));
  EXPECT_EQ(box.dropped(), 2u);
}

TEST(Mailbox, AWorkerTakingWhileACallbackPutsSeesRisingStampsAndLosesOnlyWhatIsCounted) {
  Mailbox<Sample> box;
  box.prepare([](Sample& s) { s.data.reserve(64); });
  constexpr int kPuts = 20000;
  std::atomic<bool> done{false};
  std::thread callback([&] {
    for (int i = 1; i <= kPuts; ++i) box.put(Sample{i, std::vector<int>(8, i)}, identity(i), i);
    done.store(true);
  });
  std::int64_t last = 0, taken = 0;
  bool rising = true, intact = true;
  Sample out;
  Identity id;
  while (true) {
    const bool finished = done.load();
    if (box.take(std::chrono::milliseconds(10), out, id)) {
      ++taken;
      rising = rising && out.stamp_ns > last;
      intact = intact && id.sequence_number().to64long() == out.stamp_ns && out.data.size() == 8 &&
               out.data.front() == out.stamp_ns;
      last = out.stamp_ns;
    } else if (finished) {
      break;
    }
  }
  callback.join();
  EXPECT_TRUE(rising);
  EXPECT_TRUE(intact) << "a sample's identity and data stay together";
  EXPECT_EQ(last, kPuts) << "the last sample put is always taken";
  EXPECT_EQ(static_cast<std::uint64_t>(taken) + box.dropped(), static_cast<std::uint64_t>(kPuts));
}

}  // namespace
}  // namespace kart::dds
