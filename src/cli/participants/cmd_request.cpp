// `kart request`: the operator's request tool's flags (src/participants/tools).
#include "dds_options.hpp"
#include "participant_command.hpp"
#include "tools/request.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "request", "ask the driver to stop (and latch) or to re-arm after a stop",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<kart::dds::RequestOptions>();
      sub.add_option("kind", o->kind, "stop or rearm")->required()->check(CLI::IsMember({"stop", "rearm"}));
      sub.add_option("--reason", o->reason, "logged by the driver")->capture_default_str();
      sub.add_option("--timeout-s", o->timeout_s, "wait this long for the driver")->capture_default_str();
      kart::cli::add_dds_options(sub, o->dds);
      return [o]() -> int {
        return kart::cli::run_participant(
            [&](const kart::dds::StopToken& stop) { return kart::dds::run_request(*o, stop); });
      };
    }});
