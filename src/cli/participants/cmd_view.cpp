// `kart view`: the live viewer's flags (src/participants/view).
#include "dds_options.hpp"
#include "participant_command.hpp"
#include "view/view.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "view", "live viewer of the cost grid, path, goal and kart state",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<kart::view::Options>();
      sub.add_flag("--headless", o->headless, "no window: write the frames as PNG files (needs --out)");
      sub.add_option("--out", o->out_dir, "folder for the PNG frames (frame_000001.png, ...) with --headless");
      sub.add_option("--max-frames", o->max_frames, "stop after this many frames written (or shown); 0: no limit")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
      sub.add_option("--every", o->every, "write every K-th frame only")->capture_default_str()->check(
          CLI::Range(1, 100000));
      sub.add_option("--scale", o->scale, "pixels per grid cell (1..8)")->capture_default_str()->check(CLI::Range(1, 8));
      sub.add_option("--timeout-s", o->timeout_s, "stop after this long (with --max-frames unmet: exit 3); 0: never")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
      kart::cli::add_dds_options(sub, o->dds);
      return [o]() -> int {
        return kart::cli::run_participant(
            [&](const kart::dds::StopToken& stop) { return kart::view::run(*o, stop); });
      };
    }});
