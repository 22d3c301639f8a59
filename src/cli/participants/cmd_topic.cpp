// `kart topic`: the topic tool's flags (src/participants/tools).
#include <cstdio>

#include "dds_options.hpp"
#include "participant_command.hpp"
#include "tools/topic.hpp"

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "topic", "publish test samples on a kart topic, print what arrives, or list the topics",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<kart::dds::TopicOptions>();
      sub.require_subcommand(1);
      auto* pub = sub.add_subcommand("pub", "publish deterministic test samples and print their digests");
      auto* echo = sub.add_subcommand("echo", "print one JSON line (stamp, size, digest) per sample received");
      auto* list = sub.add_subcommand("list", "list the kart's topics and their DDS type names");
      for (auto* s : {pub, echo}) {
        s->add_option("topic", o->topic, "DDS topic name, e.g. rt/kart/cmd")->required();
        s->add_option("--count", o->count, "samples to send / to wait for (0: until stopped)")->capture_default_str();
        s->add_option("--timeout-s", o->timeout_s, "give up after this long")->capture_default_str();
        kart::cli::add_dds_options(*s, o->dds);
      }
      pub->add_option("--size", o->size, "points (cloud), cells (grid) or poses (path) per sample")->capture_default_str();
      pub->add_option("--rate-hz", o->rate_hz, "publishing rate")->capture_default_str()->check(CLI::Range(0.1, 10000.0));
      pub->add_option("--wait-readers", o->wait_readers, "wait for this many readers first")->capture_default_str();
      pub->add_flag("--go-on-stdin", o->go_on_stdin, "after the readers matched, wait for a line on stdin");
      pub->add_option("--replay", o->replay,
                      "send the commands recorded by `echo --record` (rt/kart/cmd; --count 0 sends them all)");
      pub->add_option("--stamp-offset-s", o->stamp_offset_s,
                      "stamp each sample at wall-clock now plus this (negative: in the past); default: the test "
                      "stamps, or the recorded ones with --replay");
      pub->add_option("--source-seq-offset", o->source_seq_offset,
                      "with --replay: shift the cloud sequence each command names by this (a wrong frame counter)");
      echo->add_option("--record", o->record,
                       "write each command received (content, stamp, source cloud) to this file (rt/kart/cmd)");
      pub->add_flag("--live", o->live,
                    "stamp samples with the current time and name a related sample numbered 1, 2, ... (what a "
                    "driver needs to accept commands)");
      echo->add_flag("--ros-types", o->ros_types, "read with the unbounded ROS-shaped types, as a ROS 2 tool would");
      return [o, pub, list]() -> int {
        if (list->parsed()) {
          for (const auto& [t, type] : kart::dds::topic_list()) std::printf("%-32s %s\n", t.c_str(), type.c_str());
          return 0;
        }
        return kart::cli::run_participant(
            [&](const kart::dds::StopToken& stop) { return kart::dds::run_topic(*o, pub->parsed(), stop); });
      };
    }});
