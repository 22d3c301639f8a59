// `kart driver`: the driver participant's flags (src/participants/driver).
#include "dds_options.hpp"
#include "driver/driver.hpp"
#include "participant_command.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "driver", "driver participant: LiDAR in, CAN out, vehicle state",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<kart::driver_participant::Options>();
      sub.add_option("--vehicle", o->vehicle, "vehicle parameters (default profiles/kart/vehicle.yaml)");
      sub.add_option("--lidar-config", o->lidar_config, "LiDAR parameters (default profiles/kart/lidar.yaml)");
      sub.add_option("--can-config", o->can_config, "CAN parameters (default profiles/kart/can.yaml)");
      sub.add_option("--lidar-bind", o->lidar_bind, "ADDRESS:PORT to receive VLP-16 packets on (overrides the config)");
      sub.add_option("--can", o->can_uri, "CAN bus URI: socketcan:can0 or udp://HOST:PORT[?listen=PORT]");
      sub.add_flag("--no-lidar", o->no_lidar, "run only the kart side");
      sub.add_option("--watchdog-timeout-s", o->watchdog_timeout_s,
                     "override the watchdog timeout (lockstep simulation, where wall-clock gaps do not move the kart)");
      sub.add_option("--max-command-age-s", o->max_command_age_s, "override the oldest command accepted");
      sub.add_flag("--no-can", o->no_can, "run only the LiDAR side");
      kart::cli::add_dds_options(sub, o->dds);
      return [o]() -> int {
        return kart::cli::run_participant(
            [&](const kart::dds::StopToken& stop) { return kart::driver_participant::run(*o, stop); });
      };
    }});
