// `kart perception`: the perception participant's flags (src/participants/perception).
#include "dds_options.hpp"
#include "framework/topics.hpp"
#include "kart/common/method.hpp"
#include "participant_command.hpp"
#include "perception/perception.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "perception", "perception participant: cloud in, cost grid out",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<kart::perception_participant::Options>();
      sub.add_option("--vehicle", o->vehicle, "vehicle parameters (default profiles/kart/vehicle.yaml)");
      sub.add_option("--config", o->config, "perception parameters (default profiles/kart/perception.yaml)");
      sub.add_option("--mode", o->mode, "override the config's mode: paper or fast")
          ->check(CLI::IsMember({"paper", "fast"}));
      sub.add_option("--with", o->with, "additions to --mode paper, comma-separated (see below)");
      sub.footer(kart::method::help_text());
      sub.add_option("--max-cloud-age-s", o->max_cloud_age_s, "drop clouds stamped longer ago than this")
          ->capture_default_str();
      sub.add_flag("--publish-nonground", o->publish_nonground, "also publish the obstacle points on " +
                                                                    std::string(kart::dds::topic::kPointsNonGround));
      kart::cli::add_dds_options(sub, o->dds);
      return [o]() -> int {
        return kart::cli::run_participant(
            [&](const kart::dds::StopToken& stop) { return kart::perception_participant::run(*o, stop); });
      };
    }});
