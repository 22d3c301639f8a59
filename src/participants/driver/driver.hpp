#pragma once
// The driver participant (`kart driver`): LiDAR packets in, rt/kart/lidar/points out; rt/kart/cmd, the path and
// driver requests in, CAN setpoints out, CAN feedback in, rt/kart/vehicle/state out. See driver.cpp.
#include <string>

#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::driver_participant {

struct Options {
  std::string vehicle;
  std::string lidar_config;
  std::string can_config;
  std::string lidar_bind;  // ADDR:PORT, overrides the lidar config
  std::string can_uri;     // overrides the can config
  bool no_lidar = false;
  bool no_can = false;
  double watchdog_timeout_s = -1.0;  // overrides of the config (lockstep simulation)
  double max_command_age_s = -1.0;
  dds::DdsOptions dds;
};

/// Runs until `stop`; returns the exit code. Throws dds::OptionsError for options that cannot work.
int run(const Options& options, const dds::StopToken& stop);

}  // namespace kart::driver_participant
