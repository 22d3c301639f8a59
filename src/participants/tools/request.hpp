#pragma once
// `kart request stop|rearm`: an operator's request to the driver. See request.cpp.
#include <string>

#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::dds {

struct RequestOptions {
  std::string kind;
  std::string reason = "operator request";
  double timeout_s = 10.0;
  DdsOptions dds;
};

/// Sends the request and waits for the driver to acknowledge it; returns the exit code.
int run_request(const RequestOptions& options, const StopToken& stop);

}  // namespace kart::dds
