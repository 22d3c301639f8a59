// `kart up`: starts the participants as separate processes (driver, perception, planner, and the simulator with
// --sim), forwards SIGINT/SIGTERM, stops them all cleanly, and says which one died if one does.
#include "up.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "kart/common/log.hpp"
#include "kart/common/method.hpp"
#include "supervisor.hpp"

namespace kart::up {
namespace {

// The simulator's LiDAR and CAN ports: inside the DDS domain's own port block (7400 + 250 * domain), above the
// ports its participants use (+0..+31 for a dozen participants; Fast DDS's unicast ports are 7410 + 250 * domain +
// 2 * participant id), so two runs on two domains never take the same port. (A port found by binding port 0 and
// released for the child to bind could be handed to another run's socket in between: two runs at once on the
// same machine failed so.)
int domain_udp_port(int domain, int k) { return 7400 + 250 * domain + 200 + k; }

std::vector<std::string> dds_args(const dds::DdsOptions& d) {
  std::vector<std::string> a;
  if (!d.profiles_file.empty()) a.insert(a.end(), {"--dds-profiles", d.profiles_file});
  if (d.domain_id >= 0) a.insert(a.end(), {"--domain", std::to_string(d.domain_id)});
  if (!d.interface_name.empty()) a.insert(a.end(), {"--dds-interface", d.interface_name});
  if (!d.discovery_server.empty()) a.insert(a.end(), {"--discovery-server", d.discovery_server});
  // Each child keeps its own security identity (its role); only the folder is passed on.
  if (const std::string sec = dds::resolve_security_dir(d); !sec.empty()) a.insert(a.end(), {"--dds-security", sec});
  if (d.participant_profile != "kart_participant")
    a.insert(a.end(), {"--dds-participant-profile", d.participant_profile});
  return a;
}

std::string self_exe() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

}  // namespace

int run(const Options& o, const dds::StopToken& stop) {
  try {
    (void)method::parse(o.mode, o.with);  // refused here, before any participant starts
  } catch (const std::invalid_argument& e) {
    throw dds::OptionsError(e.what());
  }
  if (!o.plant.empty() && !o.sim) throw dds::OptionsError("--plant is the simulated kart's: it needs --sim");
  const std::string exe = self_exe();
  const std::string cfg = o.config_dir.empty() ? dds::profiles_dir() + "/kart" : o.config_dir;
  const std::string vehicle = o.vehicle.empty() ? cfg + "/vehicle.yaml" : o.vehicle;
  const auto common = dds_args(o.dds);
  auto with = [&](std::vector<std::string> a, std::initializer_list<std::string> more) {
    a.insert(a.end(), more);
    a.insert(a.end(), common.begin(), common.end());
    return a;
  };
  const int domain = dds::domain_of(o.dds);
  const std::string lidar_port = std::to_string(o.sim ? domain_udp_port(domain, 0) : 2368);
  const std::string can_port = std::to_string(domain_udp_port(domain, 1));

  Supervisor sup;
  try {
    // Downstream first, so that nothing the driver publishes at start goes unread.
    // In lockstep the simulated kart does not move while the stack computes, so wall-clock gaps are no danger:
    // the age limits are relaxed so that a loaded machine cannot change a lap's result.
    // The method goes to every participant that has a part in it: perception and the planner.
    std::vector<std::string> method_args = {"--mode", o.mode};
    if (!o.with.empty()) method_args.insert(method_args.end(), {"--with", o.with});
    std::vector<std::string> planner = {exe, "planner", "--vehicle", vehicle, "--config", cfg + "/planner.yaml"};
    std::vector<std::string> perception = {exe, "perception", "--vehicle", vehicle, "--config",
                                           cfg + "/perception.yaml"};
    planner.insert(planner.end(), method_args.begin(), method_args.end());
    perception.insert(perception.end(), method_args.begin(), method_args.end());
    if (o.lockstep) {
      planner.insert(planner.end(), {"--max-grid-age-s", "2.0"});
      perception.insert(perception.end(), {"--max-cloud-age-s", "2.0"});
    }
    sup.start("planner", with(planner, {}));
    sup.start("perception", with(perception, {}));
    std::vector<std::string> driver = {exe,       "driver", "--vehicle", vehicle, "--lidar-config",
                                       cfg + "/lidar.yaml", "--can-config", cfg + "/can.yaml"};
    if (o.sim) {
      driver.insert(driver.end(), {"--lidar-bind", "127.0.0.1:" + lidar_port, "--can", "udp://127.0.0.1:" + can_port});
    }
    if (o.lockstep) driver.insert(driver.end(), {"--watchdog-timeout-s", "2.0", "--max-command-age-s", "2.0"});
    sup.start("driver", with(driver, {}));
    if (o.sim) {
      std::vector<std::string> sim = {exe,        "sim",     "--vehicle", vehicle, "--lidar-to",
                                      "127.0.0.1:" + lidar_port, "--can-bind", "127.0.0.1:" + can_port,
                                      "--laps",   std::to_string(o.laps)};
      // The simulator reads the same folder of profiles as the stack, unless --sim-arg names a file of its own.
      const auto named = [&](const std::string& opt) {
        for (const auto& a : o.sim_extra)
          if (a == opt || a.rfind(opt + "=", 0) == 0) return true;
        return false;
      };
      for (const auto& [opt, file] : {std::pair<std::string, std::string>{"--config", "sim.yaml"},
                                      {"--lidar-config", "lidar.yaml"},
                                      {"--can-config", "can.yaml"}})
        if (!named(opt)) sim.insert(sim.end(), {opt, cfg + "/" + file});
      if (!o.plant.empty()) sim.insert(sim.end(), {"--plant", o.plant});
      if (!o.track.empty()) sim.insert(sim.end(), {"--track", o.track});
      if (o.lockstep) sim.push_back("--lockstep");
      if (!o.report.empty()) sim.insert(sim.end(), {"--report", o.report});
      if (!o.plot.empty()) sim.insert(sim.end(), {"--plot", o.plot});
      if (!o.pcap.empty()) sim.insert(sim.end(), {"--pcap", o.pcap});
      if (o.timeout_s > 0) sim.insert(sim.end(), {"--timeout-s", std::to_string(o.timeout_s)});
      sim.insert(sim.end(), {"--mode", o.with.empty() ? o.mode : o.mode + "+" + o.with});
      sim.insert(sim.end(), o.sim_extra.begin(), o.sim_extra.end());
      sup.start("sim", with(sim, {}));
    }
  } catch (const std::exception& e) {
    sup.stop_all(std::chrono::seconds(3));
    throw;
  }

  int code = 0;
  const auto which = sup.wait_any(stop);
  if (!which) {
    const int sig = stop.signal_number();
    KART_LOG_INFO("up", "stopping all participants (signal %d)", sig);
    sup.stop_all(std::chrono::seconds(5));
    code = 128 + (sig ? sig : SIGTERM);
  } else {
    const Child& c = sup.children()[*which];
    const int status = *c.status;
    if (c.name == "sim" && WIFEXITED(status)) {
      code = WEXITSTATUS(status);
      KART_LOG_INFO("up", "the simulator finished (%s); stopping the participants", describe_status(status).c_str());
    } else {
      std::fprintf(stderr, "kart up: %s (pid %d) died: %s\n", c.name.c_str(), static_cast<int>(c.pid),
                   describe_status(status).c_str());
      code = 1;
    }
    sup.stop_all(std::chrono::seconds(5));
  }
  for (const auto& c : sup.children()) {
    if (c.status && c.name != "sim" && !(WIFEXITED(*c.status) && WEXITSTATUS(*c.status) == 0) &&
        !(WIFSIGNALED(*c.status) && WTERMSIG(*c.status) == SIGTERM) && code == 0) {
      std::fprintf(stderr, "kart up: %s %s at shutdown\n", c.name.c_str(), describe_status(*c.status).c_str());
      code = 1;
    }
  }
  return code;
}

}  // namespace kart::up
