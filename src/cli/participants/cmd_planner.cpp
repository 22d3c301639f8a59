// `kart planner`: the planning/control participant's flags (src/participants/planner).
#include "dds_options.hpp"
#include "kart/common/method.hpp"
#include "participant_command.hpp"
#include "planner/planner.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "planner", "planning/control participant: cost grid in, drive command out",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<kart::planner_participant::Options>();
      sub.add_option("--vehicle", o->vehicle, "vehicle parameters (default profiles/kart/vehicle.yaml)");
      sub.add_option("--config", o->config, "planner parameters (default profiles/kart/planner.yaml)");
      sub.add_option("--mode", o->mode, "method, overriding the config: paper or fast")
          ->check(CLI::IsMember({"paper", "fast"}));
      sub.add_option("--with", o->with, "additions to --mode paper, comma-separated (see below)");
      sub.footer(kart::method::help_text());
      sub.add_option("--max-grid-age-s", o->max_grid_age_s, "override the oldest grid a command may come from");
      kart::cli::add_dds_options(sub, o->dds);
      return [o]() -> int {
        return kart::cli::run_participant(
            [&](const kart::dds::StopToken& stop) { return kart::planner_participant::run(*o, stop); });
      };
    }});
