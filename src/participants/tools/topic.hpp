#pragma once
// `kart topic pub|echo|list`: test samples on a kart topic, what arrives on one, the list of them. See topic.cpp.
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::dds {

struct TopicOptions {
  std::string topic;
  int count = 5;
  std::size_t size = 1000;
  double rate_hz = 10.0;
  int wait_readers = 1;
  bool go_on_stdin = false;
  bool ros_types = false;
  bool live = false;
  double timeout_s = 30.0;
  std::string record;                    // echo: write the commands received here (rt/kart/cmd)
  std::string replay;                    // pub: send the commands recorded here (rt/kart/cmd)
  std::optional<double> stamp_offset_s;  // pub: stamp each sample at wall-clock now plus this
  std::int64_t source_seq_offset = 0;    // pub --replay: shift the source sequence by this
  DdsOptions dds;
};

/// `kart topic pub` (`pub` true) or `kart topic echo`; returns the exit code. Throws OptionsError for options that
/// cannot work.
int run_topic(const TopicOptions& options, bool pub, const StopToken& stop);
/// The kart's topics and their DDS type names, by topic name.
std::map<std::string, std::string> topic_list();

}  // namespace kart::dds
