// `kart up`: the supervisor's flags (src/participants/up).
#include "dds_options.hpp"
#include "kart/common/method.hpp"
#include "kart/sim/report.hpp"
#include "participant_command.hpp"
#include "up/up.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "up", "start and supervise the participants (and the simulator with --sim)",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<kart::up::Options>();
      sub.add_flag("--sim", o->sim, "also start the simulator (LiDAR over UDP, the kart over CAN-over-UDP)");
      sub.add_option("--track", o->track, "track file (EUFS/FSDS CSV, FSSIM YAML, centreline CSV); default: built-in");
      sub.add_option("--laps", o->laps, "laps to drive before the simulator stops")->capture_default_str()
          ->check(CLI::Range(1, 1000));
      sub.add_flag("--lockstep", o->lockstep, "the simulator waits for the command of each revolution");
      sub.add_option("--mode", o->mode,
                     "method: paper (the paper's pipeline, no addition) or fast (every addition)")
          ->capture_default_str()
          ->check(CLI::IsMember({"paper", "fast"}));
      sub.add_option("--with", o->with,
                     "additions to --mode paper, comma-separated, e.g. dead-end-stop,blind-zone-memory or safety");
      sub.add_option("--report", o->report, "write the lap report (JSON) here");
      sub.add_option("--plot", o->plot, "write the lap picture (PNG) here");
      sub.add_option("--pcap", o->pcap, "also write the simulated LiDAR packets to this pcap");
      sub.add_option("--vehicle", o->vehicle, "vehicle parameters (default: profiles/kart/vehicle.yaml)");
      sub.add_option("--plant", o->plant,
                     "with --sim: the simulated kart's own vehicle parameters (default: the stack's --vehicle)");
      sub.add_option("--config-dir", o->config_dir, "folder with lidar/perception/planner/can/sim.yaml");
      sub.add_option("--timeout-s", o->timeout_s, "stop the simulation after this much wall-clock time");
      sub.add_option("--sim-arg", o->sim_extra, "pass an extra argument to `kart sim` (repeatable)");
      kart::cli::add_dds_options(sub, o->dds);
      sub.footer(kart::method::help_text() + "With --sim the simulator's exit code is kart up's. " +
                 kart::sim::run_exit_help());
      return [o]() -> int {
        return kart::cli::run_participant([&](const kart::dds::StopToken& stop) { return kart::up::run(*o, stop); });
      };
    }});
