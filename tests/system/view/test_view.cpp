// `kart view` against the whole stack: `kart up --sim --lockstep` drives the built-in track while the viewer writes
// PNG frames; the last frame must show what the kart sees (cones on both sides), the planned path leaving the kart
// marker forward, and a filled text panel. A DDS observer in the same domain records every endpoint the viewer
// announces in discovery: readers only (best effort, volatile), no writer at all. Without a display (and without
// --headless) the viewer says so in one line; under Xvfb, when it is installed, the window shows frames.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include "framework/participant.hpp"
#include "kart/viz/render.hpp"
#include "process.hpp"

namespace {
using namespace std::chrono_literals;
namespace colour = kart::viz::colour;
constexpr int kDomain = 58;
constexpr int kScale = 2;

// Every endpoint announced in the domain, by participant name.
class DiscoveryLog : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  struct Endpoint {
    eprosima::fastrtps::rtps::GuidPrefix_t prefix;
    std::string topic;
    bool best_effort = false;
    bool volatile_durability = false;
  };
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    names_[info.info.m_guid.guidPrefix] = info.info.m_participantName.to_string();
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto& q = info.info.m_qos;
    readers_.push_back({info.info.guid().guidPrefix, info.info.topicName().to_string(),
                        q.m_reliability.kind == eprosima::fastdds::dds::BEST_EFFORT_RELIABILITY_QOS,
                        q.m_durability.kind == eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS});
    cv_.notify_all();
  }
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    std::lock_guard<std::mutex> lock(mutex_);
    writers_.push_back({info.info.guid().guidPrefix, info.info.topicName().to_string(), false, false});
    cv_.notify_all();
  }
  std::vector<Endpoint> readers_of(const std::string& participant) const { return of(readers_, participant); }
  std::vector<Endpoint> writers_of(const std::string& participant) const { return of(writers_, participant); }
  std::size_t writers_total() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return writers_.size();
  }
  bool wait_readers(const std::string& participant, std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return of_locked(readers_, participant).size() >= n; });
  }

 private:
  std::vector<Endpoint> of(const std::vector<Endpoint>& all, const std::string& participant) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return of_locked(all, participant);
  }
  std::vector<Endpoint> of_locked(const std::vector<Endpoint>& all, const std::string& participant) const {
    std::vector<Endpoint> out;
    for (const auto& e : all) {
      const auto it = names_.find(e.prefix);
      if (it != names_.end() && it->second == participant) out.push_back(e);
    }
    return out;
  }
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> names_;
  std::vector<Endpoint> readers_, writers_;
};

bool is_grey(const cv::Vec3b& v) { return v[0] == v[1] && v[1] == v[2]; }

// One line the viewer printed on stdout, where every line is a JSON object; a line that is not fails the test.
nlohmann::json json_line(const std::string& line) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::parse_error& e) {
    ADD_FAILURE() << "the viewer printed a line that is not JSON: " << line << "\n" << e.what();
    return nlohmann::json::object();
  }
  if (!j.is_object()) {
    ADD_FAILURE() << "the viewer printed a line that is not a JSON object: " << line;
    return nlohmann::json::object();
  }
  return j;
}

// The file of the last "frame" line the viewer printed.
std::string last_frame_file(const std::vector<std::string>& lines) {
  std::string file;
  for (const auto& l : lines) {
    const nlohmann::json j = json_line(l);
    if (j.value("event", "") == "frame") file = j.value("file", "");
  }
  return file;
}

class View : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
    dir_ = kart::test::temp_dir("view");
  }
  std::string dir_;
};

TEST_F(View, HeadlessFramesShowConesPathAndKartAndTheViewerHasNoWriter) {
  // The observer joins first, so that it sees the viewer's participant and every endpoint it announces.
  DiscoveryLog log;
  kart::dds::DdsOptions dds;
  dds.domain_id = kDomain;
  dds.profiles_file = kart::test::profiles_dir() + "/dds/single_host.xml";
  kart::dds::Participant observer(dds, "kart_test_observer");
  ASSERT_EQ(observer.raw()->set_listener(&log), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);

  const std::string out = dir_ + "/frames";
  kart::test::Process view({kart::test::kart_bin(), "view", "--headless", "--out", out, "--max-frames", "8", "--every",
                            "3", "--scale", std::to_string(kScale), "--timeout-s", "240", "--domain",
                            std::to_string(kDomain)});
  ASSERT_TRUE(log.wait_readers("kart_view", 5, 60s)) << "the viewer's readers were not discovered\n" << view.err_text();
  kart::test::Process up({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--laps", "1",
                          "--sim-arg=--max-sim-time-s=20", "--timeout-s", "300", "--domain", std::to_string(kDomain)});

  const auto done = view.wait_for_text("\"event\":\"done\"", 280s);
  ASSERT_TRUE(done.has_value()) << "the viewer did not finish\n" << view.err_text() << "\nkart up:\n" << up.err_text();
  EXPECT_EQ(view.wait(30s), 0) << view.err_text();
  EXPECT_EQ(json_line(*done).value("written", -1), 8) << *done;

  // Discovery: the viewer's readers are the five topics, all best effort and volatile; it announced no writer
  // (while the stack's own writers were seen, so the observer was listening).
  const auto readers = log.readers_of("kart_view");
  std::set<std::string> topics;
  for (const auto& r : readers) {
    topics.insert(r.topic);
    EXPECT_TRUE(r.best_effort) << r.topic;
    EXPECT_TRUE(r.volatile_durability) << r.topic;
  }
  EXPECT_EQ(topics, (std::set<std::string>{"rt/kart/perception/costmap", "rt/kart/planning/path",
                                           "rt/kart/planning/goal", "rt/kart/vehicle/state", "rt/kart/cmd"}));
  EXPECT_EQ(readers.size(), 5u);
  EXPECT_TRUE(log.writers_of("kart_view").empty()) << log.writers_of("kart_view").size() << " writers, first on "
                                                    << log.writers_of("kart_view").front().topic;
  EXPECT_GE(log.writers_of("kart_planner").size(), 3u) << "the observer did not see the stack's writers";

  up.signal(SIGINT);
  up.wait(60s);

  // The frames: numbered files, one in three.
  EXPECT_TRUE(std::filesystem::exists(out + "/frame_000001.png"));
  EXPECT_TRUE(std::filesystem::exists(out + "/frame_000004.png"));
  EXPECT_FALSE(std::filesystem::exists(out + "/frame_000002.png"));
  const std::string last = last_frame_file(view.out_lines());
  ASSERT_FALSE(last.empty()) << "no frame line";
  const cv::Mat img = cv::imread(last, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << last;

  // Layout: the grid (cols x rows cells, scale 2) with the panel on its right.
  const int panel_w = kart::viz::RenderOptions{}.panel_width_px;
  const int cols = (img.cols - panel_w) / kScale, rows = img.rows / kScale;
  ASSERT_EQ(cols, 201) << "profiles/kart/perception.yaml has a 201-column grid";
  ASSERT_EQ(rows, 401);
  const int lidar_x = (cols / 2) * kScale + kScale / 2;
  const int lidar_y = (rows - 1 - rows / 2) * kScale + kScale / 2;
  const double px_per_m = kScale / 0.1;

  // The kart marker on the LiDAR's cell.
  EXPECT_EQ(img.at<cv::Vec3b>(lidar_y, lidar_x), colour::kKart);

  // Occupied cells (cones, blurred into walls) on both sides of the kart, within 8 m ahead or behind.
  int occupied_left = 0, occupied_right = 0;
  const std::uint8_t occupied_grey = kart::viz::grey_of_cost(90);
  for (int y = std::max(0, lidar_y - static_cast<int>(8 * px_per_m));
       y < std::min(rows * kScale, lidar_y + static_cast<int>(8 * px_per_m)); ++y) {
    for (int x = 0; x < cols * kScale; ++x) {
      const cv::Vec3b v = img.at<cv::Vec3b>(y, x);
      if (!is_grey(v) || v[0] < occupied_grey) continue;
      if (x < lidar_x - px_per_m) ++occupied_left;
      if (x > lidar_x + px_per_m) ++occupied_right;
    }
  }
  EXPECT_GT(occupied_left, 100) << "no cones left of the kart";
  EXPECT_GT(occupied_right, 100) << "no cones right of the kart";

  // The path: present, starting at the kart marker (under it), and running forward.
  int path_pixels = 0, path_behind = 0;
  double nearest_px = 1e9;
  int top_y = img.rows;
  for (int y = 0; y < rows * kScale; ++y) {
    for (int x = 0; x < cols * kScale; ++x) {
      if (img.at<cv::Vec3b>(y, x) != colour::kPath) continue;
      ++path_pixels;
      nearest_px = std::min(nearest_px, std::hypot(x - lidar_x, y - lidar_y));
      top_y = std::min(top_y, y);
      path_behind += y > lidar_y + 0.5 * px_per_m;
    }
  }
  EXPECT_GT(path_pixels, 50) << "no path drawn in " << last;
  EXPECT_LT(nearest_px, 1.5 * px_per_m) << "the path does not start at the kart";
  EXPECT_GT(lidar_y - top_y, 5 * px_per_m) << "the path does not run 5 m forward";
  EXPECT_EQ(path_behind, 0) << "path pixels behind the kart";

  // The text panel has text.
  const cv::Mat panel = img(cv::Rect(cols * kScale, 0, panel_w, img.rows));
  int text_pixels = 0;
  for (int y = 0; y < panel.rows; ++y)
    for (int x = 0; x < panel.cols; ++x) text_pixels += panel.at<cv::Vec3b>(y, x) != colour::kPanel;
  EXPECT_GT(text_pixels, 1000) << "the text panel is empty";
}

TEST_F(View, WithoutADisplayItSaysSoInOneLine) {
  const auto r = kart::test::run({kart::test::kart_bin(), "view", "--domain", std::to_string(kDomain + 1)}, 30s,
                                 {"DISPLAY="});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no display"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--headless"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const auto bad = kart::test::run({kart::test::kart_bin(), "view", "--headless", "--domain",
                                    std::to_string(kDomain + 1)}, 30s);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--out DIR"), std::string::npos) << bad.err;
}

TEST_F(View, UnderXvfbTheWindowShowsFrames) {
  // A real X server without a screen: the window path (Qt highgui) must open, show frames and close.
  if (std::system("command -v Xvfb >/dev/null 2>&1") != 0) GTEST_SKIP() << "Xvfb is not installed (Debian: xvfb)";
  // -displayfd: Xvfb picks a free display and writes its number on the given descriptor once it accepts clients.
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t xvfb = ::fork();
  if (xvfb == 0) {
    ::close(fds[0]);
    const std::string fd = std::to_string(fds[1]);
    ::execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", "1280x1024x24", "-nolisten", "tcp",
             static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  char buf[16] = {};
  const ssize_t n = ::read(fds[0], buf, sizeof buf - 1);  // returns once Xvfb is ready (or gone)
  // The read end stays open while Xvfb runs: it treats a failed write to it as fatal.
  struct Reap {
    pid_t pid;
    int fd;
    ~Reap() {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, nullptr, 0);
      ::close(fd);
    }
  } reap{xvfb, fds[0]};
  ASSERT_GT(n, 0) << "Xvfb did not start";
  const std::string display = ":" + std::string(buf, std::strcspn(buf, "\n"));

  kart::test::Process up({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--laps", "1",
                          "--sim-arg=--max-sim-time-s=10", "--timeout-s", "200", "--domain",
                          std::to_string(kDomain + 1)});
  kart::test::Process view({kart::test::kart_bin(), "view", "--max-frames", "5", "--timeout-s", "150", "--domain",
                            std::to_string(kDomain + 1)},
                           {"DISPLAY=" + display});
  const auto done = view.wait_for_text("\"event\":\"done\"", 180s);
  ASSERT_TRUE(done.has_value()) << view.err_text();
  EXPECT_EQ(view.wait(30s), 0) << view.err_text();
  EXPECT_EQ(json_line(*done).value("shown", -1), 5) << *done;
  up.signal(SIGINT);
  up.wait(60s);
}

}  // namespace
