#pragma once
// The perception participant (`kart perception`): rt/kart/lidar/points in, rt/kart/perception/costmap out. See
// perception.cpp.
#include <string>

#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::perception_participant {

struct Options {
  std::string vehicle;
  std::string config;
  std::string mode;  // empty: from the config
  std::string with;  // additions to paper mode (method::parse)
  double max_cloud_age_s = 0.5;
  bool publish_nonground = false;
  dds::DdsOptions dds;
};

/// Runs until `stop`; returns the exit code. Throws dds::OptionsError for options that cannot work.
int run(const Options& options, const dds::StopToken& stop);

}  // namespace kart::perception_participant
