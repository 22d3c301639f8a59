#pragma once
// The simulator participant (`kart sim`): the VLP-16 over UDP and the kart over CAN-over-UDP, laps of a track, a
// report and a picture. See sim.cpp.
#include <string>
#include <vector>

#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::simulation {

struct Options {
  std::string vehicle;
  std::string plant;  // the simulated kart's own vehicle parameters; empty: the same as `vehicle`
  std::vector<std::string> sets, plant_sets;  // overrides of the simulator's config and of the plant
  std::string config;
  std::string lidar_config;
  std::string can_config;
  std::string track;
  int laps = 1;
  bool lockstep = false;
  std::string mode = "fast";
  std::string lidar_to = "127.0.0.1:2368";
  std::string can_bind = "127.0.0.1:47001";
  std::string report;
  std::string plot;
  std::string pcap;
  double timeout_s = 0.0;
  double max_sim_time_s = 0.0;  // 0: from the config
  bool no_auto_arm = false;
  double standstill_end_s = -1.0;  // < 0: from the config
  std::string trace;
  dds::DdsOptions dds;
};

/// Runs the laps (or until `stop`); returns the exit code (sim::RunExit). Throws dds::OptionsError for options that
/// cannot work.
int run(const Options& options, const dds::StopToken& stop);

}  // namespace kart::simulation
