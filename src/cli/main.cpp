// The `kart` program: one entry point, a subcommand per job. Setup errors end here with one clear line.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>

#include "command.hpp"
#include "kart/common/config.hpp"
#include "kart/common/log.hpp"

namespace kart::cli {
namespace {
std::vector<CommandSpec>& registry() {
  static std::vector<CommandSpec> r;
  return r;
}
}  // namespace

bool register_command(CommandSpec spec) {
  registry().push_back(std::move(spec));
  return true;
}
const std::vector<CommandSpec>& commands() { return registry(); }

}  // namespace kart::cli

namespace {
// The product's commands: a program built without some of them (kart-driver, the kart computer's program) names
// them and says where they are instead of pretending they do not exist.
const std::map<std::string, std::string> kProductCommands = {
    {"driver", "driver participant: LiDAR in, CAN out, vehicle state"},
    {"perception", "perception participant: cloud in, cost grid out"},
    {"planner", "planning/control participant: cost grid in, drive command out"},
    {"sim", "simulator: LiDAR packets over UDP and the kart over CAN"},
    {"up", "start and supervise the participants (and the simulator with --sim)"},
    {"decode", "decode a VLP-16 pcap or raw payload file to CSV or PCD"},
    {"perceive", "run perception offline on a cloud and write the cost grid as an image"},
    {"plan", "run the planner offline on a cost-grid image"},
};
}  // namespace

int main(int argc, char** argv) {
  const std::string program = argc > 0 ? std::filesystem::path(argv[0]).filename().string() : "kart";
  CLI::App app{"kart: a ROS-free autonomous kart stack on Fast DDS"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Show help for every subcommand");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "debug, info, warn or error")->capture_default_str();

  std::map<CLI::App*, kart::cli::Runner> runners;
  std::vector<std::pair<CLI::App*, std::string>> not_built;
  for (const auto& spec : kart::cli::commands()) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.summary);
    runners[sub] = spec.define(*sub);
  }
  for (const auto& [name, summary] : kProductCommands) {
    const auto& cmds = kart::cli::commands();
    if (std::any_of(cmds.begin(), cmds.end(), [&](const auto& c) { return c.name == name; })) continue;
    CLI::App* sub = app.add_subcommand(name, summary + " [not in this program]");
    sub->allow_extras();
    not_built.emplace_back(sub, name);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    kart::log::set_level(kart::log::parse_level(log_level.c_str()));
    for (const auto& [sub, name] : not_built) {
      if (sub->parsed()) {
        std::fprintf(stderr, "%s %s: not in this program: the `kart` program has every command\n", program.c_str(),
                     name.c_str());
        return 2;
      }
    }
    for (auto& [sub, run] : runners) {
      if (sub->parsed()) return run();
    }
  } catch (const kart::config::ConfigError& e) {
    std::fprintf(stderr, "kart: config error: %s\n", e.what());
    return 1;
  } catch (const kart::cli::UsageError& e) {
    std::fprintf(stderr, "kart: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kart: error: %s\n", e.what());
    return 1;
  }
  return 2;
}
