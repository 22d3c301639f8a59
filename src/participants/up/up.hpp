#pragma once
// `kart up`: the participants as child processes of one supervisor. See up.cpp.
#include <string>
#include <vector>

#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::up {

struct Options {
  bool sim = false;
  std::string track;
  int laps = 1;
  bool lockstep = false;
  std::string mode = "fast";
  std::string with;  // additions to paper mode, passed to perception and the planner
  std::string report;
  std::string plot;
  std::string pcap;
  std::string vehicle;
  std::string plant;
  std::string config_dir;
  double timeout_s = 0.0;
  std::vector<std::string> sim_extra;
  dds::DdsOptions dds;
};

/// Starts the participants and supervises them until one ends or `stop` (whose signal number gives the exit code
/// 128 + signal); returns the exit code. Throws dds::OptionsError for options that cannot work.
int run(const Options& options, const dds::StopToken& stop);

}  // namespace kart::up
