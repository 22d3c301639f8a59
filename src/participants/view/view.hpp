#pragma once
// The live viewer (`kart view`): reads the grid, path, goal, state and command, draws a frame per grid. See
// view.cpp.
#include <string>

#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::view {

struct Options {
  bool headless = false;
  std::string out_dir;
  int max_frames = 0;
  int every = 1;
  int scale = 2;
  double timeout_s = 0.0;
  dds::DdsOptions dds;
};

/// Runs until `stop`, the window closes or the frames are written; returns the exit code (3: --max-frames unmet
/// within --timeout-s). Throws dds::OptionsError for options that cannot work.
int run(const Options& options, const dds::StopToken& stop);

}  // namespace kart::view
