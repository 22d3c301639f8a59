#pragma once
// The simulation loop behind `kart sim`: the kart model and the LiDAR ray-caster (kart_sim) on one side, real
// VLP-16 packets over UDP to the driver and real CAN frames over the UDP CAN backend on the other. No DDS here.
//
// Lockstep: the simulator sends one revolution's packets, then waits for the command derived from it, applies it
// after a fixed modelled pipeline latency, and only then advances. Results do not depend on how fast the machine
// is. Which command answers which revolution: the CAN command frame carries the low 8 bits of the driver's cloud
// sequence number, one per revolution, so revolution k is answered by tag k + offset. The offset is learnt once,
// from a revolution sent while nothing else is outstanding (after the stack has gone quiet); from then on an
// answer to an earlier revolution (late) is applied but not taken for the awaited one. Real time: packets go out
// at the sensor's rate and commands apply when they arrive.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "kart/can/bus.hpp"
#include "kart/can/codec.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/sim/kart_model.hpp"
#include "kart/sim/lap.hpp"
#include "kart/sim/lidar_sim.hpp"
#include "kart/sim/report.hpp"
#include "kart/sim/track.hpp"
#include "kart/sim/world.hpp"

namespace kart::simulation {

struct SessionParams {
  bool lockstep = false;
  int laps = 1;
  double lockstep_latency_s = 0.015;     ///< modelled sensor-to-actuator pipeline latency in lockstep
  double lockstep_wait_s = 1.0;          ///< wall time to wait for a revolution's command before moving on
  double startup_wait_s = 60.0;          ///< wall time to wait for the stack to answer at all
  double feedback_period_s = 0.02;       ///< CAN feedback frames every 20 ms of sim time
  double step_s = 0.005;                 ///< model and lap-evaluation step
  double max_sim_time_s = 600.0;         ///< ends the run (a kart that never finishes)
  double timeout_wall_s = 0.0;           ///< ends the run after this much wall time (0: none)
  double standstill_end_s = 3.0;         ///< a kart at a standstill this long after moving ends the run (0: never)
  std::string trace_path;                ///< write the kart's state every trace_period_s here (CSV); empty: none
  double trace_period_s = 0.01;
  double open_track_end_margin_m = 2.0;  ///< an open track ends this close to its end
  bool use_tall_cones = true;            ///< kart cones (0.7 m) instead of Formula Student cones (0.325 m)
  sim::LidarSimParams lidar;
  sim::KartModelParams model;
  sim::GroundSurface ground;
  std::vector<sim::BoxShape> obstacles;  ///< stationary boxes on the track (the LiDAR sees them, touching counts)
  sim::LapEvalParams lap;
  sim::WorldParams world;  ///< where the world differs from the stack's configuration (mount, body, feedback)
};

/// A sink for the LiDAR packets (the UDP socket, a pcap writer, or both).
using PacketOut = std::function<void(const std::uint8_t* data, std::size_t size, double stamp_s)>;

class Session {
 public:
  Session(const SessionParams& params, const VehicleParams& vehicle, const sim::Track& track, double cut_azimuth_deg,
          std::unique_ptr<can::Bus> bus, std::unique_ptr<can::VehicleCodec> codec, PacketOut packets);

  /// Runs until the laps are done, the kart stopped for good, a limit is reached or `stop()` returns true.
  /// `on_progress` is called about once per second of wall time. Returns the report.
  sim::RunReport run(const std::function<bool()>& stop, const std::function<void(const std::string&)>& on_progress);

  /// True once the kart answered with an autonomous command (the driver is armed).
  bool armed() const { return armed_; }
  const sim::LapSummary& summary() const { return eval_.summary(); }
  const sim::Track& track() const { return track_; }

 private:
  void receive_frames(double sim_now_s, bool lockstep, bool counts_as_answer);
  /// Lockstep: whether a new tag answers the awaited revolution (and learns or follows the tag offset).
  bool answers_awaited_revolution(std::uint8_t tag);
  void step_model_to(double t_s);
  void send_feedback(double t_s);
  void write_trace(const sim::KartState& s);
  bool finished(std::string& why) const;

  SessionParams p_;
  VehicleParams vehicle_;
  sim::Track track_;
  double cut_azimuth_deg_;
  std::unique_ptr<can::Bus> bus_;
  std::unique_ptr<can::VehicleCodec> codec_;
  PacketOut packets_;
  sim::KartModel model_;
  sim::LidarSim lidar_;
  sim::BodyAttitude body_;
  sim::FeedbackErrors feedback_;
  sim::LapEvaluator eval_;
  bool armed_ = false;
  bool have_tag_ = false;
  std::uint8_t last_tag_ = 0;
  bool new_tag_ = false;
  double last_feedback_s_ = -1.0;
  bool moved_ = false;
  double armed_at_s_ = 0.0;
  std::int64_t wall_start_ns_ = 0;
  double standstill_since_s_ = -1.0;
  std::int64_t frames_ = 0;
  std::int64_t frames_dropped_ = 0;
  std::uint64_t commands_applied_ = 0;
  std::uint64_t bad_frames_ = 0;
  std::vector<double> latencies_ms_;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> trace_{nullptr, &std::fclose};
  double last_trace_s_ = -1.0;
  sim::ActuatorCommand last_command_{};
  std::int64_t last_revolution_sent_ns_ = 0;
  // Lockstep tag bookkeeping (see the top of this file).
  bool in_step_ = false;            ///< tag_offset_ is known: revolution k is answered by tag k + tag_offset_
  bool probing_ = false;            ///< the awaited revolution was sent after the stack went quiet
  bool need_quiet_ = false;         ///< an answer came while the offset was unknown: hold, then probe
  std::uint8_t tag_offset_ = 0;
  std::int64_t awaited_revolution_ = 0;
  std::int64_t in_step_from_ = -1;  ///< the revolution whose answer set the offset
  std::uint64_t late_answers_ = 0;  ///< answers to earlier revolutions, applied but not taken for the awaited one
  std::uint64_t tag_jumps_ = 0;     ///< times the tags moved (a cloud the driver skipped, a restarted driver)
};

}  // namespace kart::simulation
