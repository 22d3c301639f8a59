// `kart check-config`: loads configuration files the way the participants do and reports the first problem.
#include <cstdio>

#include "command.hpp"
#include "kart/common/angles.hpp"
#include "kart/common/vehicle.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "check-config", "load configuration files as the participants would and report the first problem",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto vehicle = std::make_shared<std::string>();
      sub.add_option("--vehicle", *vehicle, "vehicle parameters (profiles/kart/vehicle.yaml)")->required();
      return [vehicle]() -> int {
        const kart::VehicleParams v = kart::load_vehicle_file(*vehicle);
        std::printf("%s: ok (%s, wheelbase %.3f m, steering limit %.1f deg)\n", vehicle->c_str(), v.name.c_str(),
                    v.wheelbase_m, kart::rad_to_deg(v.max_steering_rad));
        return 0;
      };
    }});
