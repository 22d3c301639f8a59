#pragma once
// The planning/control participant (`kart planner`): the cost grid and the vehicle state in, rt/kart/cmd, the path
// and the goal out. See planner.cpp.
#include <string>

#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::planner_participant {

struct Options {
  std::string vehicle;
  std::string config;
  std::string mode;  // empty: the configuration as it is (fast)
  std::string with;  // additions to paper mode (method::parse)
  double max_grid_age_s = -1.0;  // override of the config (lockstep simulation)
  dds::DdsOptions dds;
};

/// Runs until `stop`; returns the exit code. Throws dds::OptionsError for options that cannot work.
int run(const Options& options, const dds::StopToken& stop);

}  // namespace kart::planner_participant
