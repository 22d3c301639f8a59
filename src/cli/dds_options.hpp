#pragma once
// The DDS flags every participant and DDS tool takes, filling the framework's DdsOptions (the framework itself
// knows no command line).
#include <CLI/CLI.hpp>

#include "framework/participant.hpp"

namespace kart::cli {

/// Adds --dds-profiles, --dds-participant-profile, --domain, --dds-interface, --discovery-server, --dds-security and
/// --dds-identity.
void add_dds_options(CLI::App& app, dds::DdsOptions& options);

}  // namespace kart::cli
