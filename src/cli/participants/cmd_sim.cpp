// `kart sim`: the simulator's flags (src/participants/sim).
#include "dds_options.hpp"
#include "kart/sim/report.hpp"
#include "participant_command.hpp"
#include "sim/sim.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "sim", "simulator: LiDAR packets over UDP and the kart over CAN",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<kart::simulation::Options>();
      sub.add_option("--vehicle", o->vehicle, "vehicle parameters (default profiles/kart/vehicle.yaml)");
      sub.add_option("--plant", o->plant,
                     "the simulated kart's own vehicle parameters, where it differs from the stack's (default: "
                     "--vehicle)");
      sub.add_option("--set", o->sets,
                     "override the simulator's config, e.g. --set sim.mount.pitch_deg=2 (repeatable)");
      sub.add_option("--plant-set", o->plant_sets,
                     "override the plant, e.g. --plant-set vehicle.steering_lag_s=0.3 (repeatable)");
      sub.add_option("--config", o->config, "simulator parameters (default profiles/kart/sim.yaml)");
      sub.add_option("--lidar-config", o->lidar_config, "the driver's LiDAR parameters (for the cut azimuth)");
      sub.add_option("--can-config", o->can_config, "the driver's CAN parameters (for the database)");
      sub.add_option("--track", o->track,
                     "track file (EUFS/FSDS cone CSV, FSSIM YAML, centreline CSV), generated:SEED (kart tracks) or "
                     "generated-fs:SEED (Formula Student rules); default built-in");
      sub.add_option("--laps", o->laps, "laps to drive")->capture_default_str()->check(CLI::Range(1, 1000));
      sub.add_flag("--lockstep", o->lockstep, "wait for the command of each revolution before advancing");
      sub.add_option("--mode", o->mode, "the planner's mode, for the report")->capture_default_str();
      sub.add_option("--lidar-to", o->lidar_to, "where the driver listens for VLP-16 packets")->capture_default_str();
      sub.add_option("--can-bind", o->can_bind, "where the simulated kart listens for CAN frames")->capture_default_str();
      sub.add_option("--report", o->report, "write the report (JSON) here");
      sub.add_option("--plot", o->plot, "write the lap picture (PNG) here");
      sub.add_option("--pcap", o->pcap, "also write the LiDAR packets to this pcap");
      sub.add_option("--timeout-s", o->timeout_s, "stop after this much wall-clock time");
      sub.add_option("--max-sim-time-s", o->max_sim_time_s, "end the run after this much simulated time");
      sub.add_flag("--no-auto-arm", o->no_auto_arm, "do not arm the kart (re-arm request) when it stands latched");
      sub.add_option("--standstill-end-s", o->standstill_end_s,
                     "end the run when the kart has stood still this long after moving (0: never; default: config)")
          ->check(CLI::Range(0.0, 3600.0));
      sub.add_option("--trace", o->trace,
                     "write the kart's state every 10 ms of sim time to this CSV (wall clock, pose, speed, command)");
      kart::cli::add_dds_options(sub, o->dds);
      sub.footer(kart::sim::run_exit_help());
      return [o]() -> int {
        return kart::cli::run_participant(
            [&](const kart::dds::StopToken& stop) { return kart::simulation::run(*o, stop); });
      };
    }});
