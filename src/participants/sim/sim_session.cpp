#include "sim_session.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"

namespace kart::simulation {
namespace {
constexpr const char* kLog = "sim";

std::vector<sim::ConeShape> cone_shapes(const sim::Track& track, bool tall) {
  std::vector<sim::ConeShape> shapes;
  shapes.reserve(track.cones.size());
  for (const auto& c : track.cones)
    shapes.push_back(tall ? sim::ConeShape::kart_tall(c.x_m, c.y_m) : sim::ConeShape::fs_small(c.x_m, c.y_m));
  return shapes;
}

void sleep_until_wall(std::int64_t mono_deadline_ns) {
  struct timespec ts {static_cast<time_t>(mono_deadline_ns / 1000000000), static_cast<long>(mono_deadline_ns % 1000000000)};
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}
}  // namespace

Session::Session(const SessionParams& params, const VehicleParams& vehicle, const sim::Track& track,
                 double cut_azimuth_deg, std::unique_ptr<can::Bus> bus, std::unique_ptr<can::VehicleCodec> codec,
                 PacketOut packets)
    : p_(params),
      vehicle_(vehicle),
      track_(track),
      cut_azimuth_deg_(cut_azimuth_deg),
      bus_(std::move(bus)),
      codec_(std::move(codec)),
      packets_(std::move(packets)),
      model_(vehicle, params.model),
      lidar_([&] {
        sim::LidarSimParams lp = params.lidar;
        // Start the head just past the driver's cut, so that revolution k of the simulator is the driver's cloud k:
        // its last packet is the one that crosses the cut and completes the cloud.
        lp.initial_azimuth_deg = std::fmod(cut_azimuth_deg + 0.05, 360.0);
        return lp;
      }(), params.world.mount.true_mount(vehicle.T_base_lidar)),
      body_(params.world.body),
      feedback_(params.world.feedback),
      eval_(track_, vehicle, [&] {
        // A cone is touched where the simulated cone stands: its body and its base plate, as the LiDAR sees them.
        sim::LapEvalParams lap = params.lap;
        const sim::ConeShape shape = params.use_tall_cones ? sim::ConeShape::kart_tall(0.0, 0.0)
                                                           : sim::ConeShape::fs_small(0.0, 0.0);
        lap.cone_radius_m = shape.base_radius_m;
        lap.cone_plate_half_width_m = shape.plate_half_width_m;
        return lap;
      }()) {
  lidar_.set_ground(p_.ground);
  const auto shapes = cone_shapes(track_, p_.use_tall_cones);
  lidar_.set_cones(shapes);
  lidar_.set_boxes(p_.obstacles);
  std::vector<sim::LapEvaluator::Obstacle> footprints;
  for (const auto& b : p_.obstacles) footprints.push_back({b.x_m, b.y_m, b.half_width_m});
  eval_.set_obstacles(std::move(footprints));
  model_.reset(track_.start, 0.0, 0.0);
  if (!p_.trace_path.empty()) {
    trace_.reset(std::fopen(p_.trace_path.c_str(), "w"));
    if (!trace_) throw std::runtime_error("cannot write the trace file '" + p_.trace_path + "'");
    // wall_s is CLOCK_REALTIME, so that a test can line the trace up with what it did (a fault at a known time).
    std::fprintf(trace_.get(),
                 "wall_s,sim_s,armed,x_m,y_m,yaw_rad,speed_mps,steering_rad,cmd_speed_mps,cmd_steering_rad,cmd_brake,"
                 "distance_m,laps,cone_hits\n");
  }
}

void Session::write_trace(const sim::KartState& s) {
  last_trace_s_ = s.time_s;
  const auto& sum = eval_.summary();
  std::fprintf(trace_.get(), "%.6f,%.3f,%d,%.3f,%.3f,%.4f,%.3f,%.4f,%.3f,%.4f,%.3f,%.2f,%d,%d\n",
               static_cast<double>(clock::wall_ns()) * 1e-9, s.time_s, armed_ ? 1 : 0, s.pose_map.x_m, s.pose_map.y_m,
               s.pose_map.yaw_rad, s.speed_mps, s.steering_rad, last_command_.speed_mps, last_command_.steering_rad,
               last_command_.brake, sum.distance_m, sum.laps_completed, sum.cone_hits);
}

void Session::step_model_to(double t_s) {
  while (model_.time_s() + 1e-9 < t_s) {
    const double dt = std::min(p_.step_s, t_s - model_.time_s());
    const double before_s = model_.time_s();
    model_.step(dt);
    // The model runs whole substeps: a step shorter than what it carries over moves nothing (and would give the
    // lap evaluation a sample whose time does not advance).
    if (!(model_.time_s() > before_s)) continue;
    const auto& s = model_.state();
    body_.step(model_.time_s() - before_s, s.accel_mps2, s.lat_accel_mps2);
    if (armed_) eval_.add(s.time_s, s.pose_map, s.speed_mps, s.steering_rad);
    if (std::abs(s.speed_mps) > 0.5) moved_ = true;
    if (moved_ && std::abs(s.speed_mps) < p_.lap.standstill_speed_mps) {
      if (standstill_since_s_ < 0) standstill_since_s_ = s.time_s;
    } else {
      standstill_since_s_ = -1.0;
    }
    if (s.time_s - last_feedback_s_ >= p_.feedback_period_s - 1e-9) send_feedback(s.time_s);
    if (trace_ && s.time_s - last_trace_s_ >= p_.trace_period_s - 1e-9) write_trace(s);
  }
}

void Session::send_feedback(double t_s) {
  last_feedback_s_ = t_s;
  can::VehicleFeedback fb;
  fb.speed_mps = feedback_.reported_speed(model_.state().speed_mps);
  fb.steering_rad = feedback_.reported_steering(model_.state().steering_rad);
  fb.has_steering = true;
  fb.state = can::ControllerState::active;
  fb.source_seq_echo = last_tag_;
  for (const auto& f : codec_->encode_feedback(fb)) bus_->send(f);
}

void Session::receive_frames(double sim_now_s, bool lockstep, bool counts_as_answer) {
  for (;;) {
    auto f = bus_->receive(std::chrono::nanoseconds(0));
    if (!f) return;
    can::DriveCommand cmd;
    can::CommandCheck check;
    if (!codec_->decode_command(*f, cmd, check)) {
      ++bad_frames_;
      KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "CAN frame %s rejected: %s", can::to_cansend_string(*f).c_str(),
                            can::to_string(check.verdict));
      continue;
    }
    if (!check.complete) continue;
    sim::ActuatorCommand a;
    a.steering_rad = cmd.steering_rad;
    a.speed_mps = cmd.speed_mps;
    a.brake = cmd.brake_fraction;
    const double apply_s = lockstep ? sim_now_s + p_.lockstep_latency_s : model_.time_s();
    sim::ActuatorCommand at_wheels = a;  // an actuator off centre turns the wheels off the command
    at_wheels.steering_rad = feedback_.wheel_angle(a.steering_rad);
    model_.command(at_wheels, apply_s);
    last_command_ = a;
    ++commands_applied_;
    if (cmd.mode == can::DriveMode::autonomous && !armed_) {
      armed_ = true;
      armed_at_s_ = model_.time_s();
      KART_LOG_INFO(kLog, "the kart is armed at sim time %.2f s: the lap starts", armed_at_s_);
    }
    if (!have_tag_ || cmd.source_seq != last_tag_) {
      have_tag_ = true;
      last_tag_ = cmd.source_seq;
      // Real time: a tag that changes answers the newest revolution. Lockstep: one found in the queue before
      // sending, or one for an earlier revolution, only updates the command.
      if (counts_as_answer && (!lockstep || answers_awaited_revolution(cmd.source_seq))) {
        new_tag_ = true;
        if (last_revolution_sent_ns_ > 0 && (!lockstep || in_step_))
          latencies_ms_.push_back(static_cast<double>(clock::mono_ns() - last_revolution_sent_ns_) * 1e-6);
      }
    }
  }
}

bool Session::answers_awaited_revolution(std::uint8_t tag) {
  // How far behind an answer may be and still be taken for a late one; further means the tags moved.
  constexpr int kLateWindow = 16;
  const auto awaited = static_cast<std::uint8_t>(awaited_revolution_ & 0xFF);
  if (in_step_) {
    const int diff = static_cast<std::int8_t>(static_cast<std::uint8_t>(tag - awaited - tag_offset_));
    if (diff == 0) return true;
    if (diff < 0 && diff >= -kLateWindow) {
      ++late_answers_;
      return false;
    }
    // Ahead (the driver skipped a cloud) or far behind (a restarted driver): follow the tags.
    tag_offset_ = static_cast<std::uint8_t>(tag - awaited);
    ++tag_jumps_;
    KART_LOG_WARN(kLog, "lockstep: revolution %lld answered by tag %u, %d from the one expected: following it",
                  static_cast<long long>(awaited_revolution_), static_cast<unsigned>(tag), diff);
    return true;
  }
  if (probing_) {
    // Sent while nothing else was outstanding: this answer is the awaited revolution's.
    tag_offset_ = static_cast<std::uint8_t>(tag - awaited);
    in_step_ = true;
    probing_ = false;
    in_step_from_ = awaited_revolution_;
    KART_LOG_INFO(kLog, "lockstep: revolution %lld answered by tag %u: in step from here",
                  static_cast<long long>(awaited_revolution_), static_cast<unsigned>(tag));
    return true;
  }
  // The stack answers, but whether this revolution or an earlier one is unknown: taken (it ends the wait), and the
  // simulator holds until the stack is quiet before the next revolution.
  need_quiet_ = true;
  return true;
}

bool Session::finished(std::string& why) const {
  const auto& s = eval_.summary();
  if (armed_ && track_.has_lap && s.laps_completed >= p_.laps) {
    why = "completed";
    return true;
  }
  if (armed_ && !track_.has_lap && s.progress_m >= track_.length_m - p_.open_track_end_margin_m) {
    why = "reached the end of the open track";
    return true;
  }
  if (armed_ && p_.standstill_end_s > 0 && standstill_since_s_ >= 0 &&
      model_.time_s() - standstill_since_s_ >= p_.standstill_end_s) {
    // Past an open track's finish line the kart is meant to stop in the braking zone behind it (the acceleration
    // event): standing still there, inside the track, is the run's end.
    const bool after_finish = !track_.has_lap && track_.finish_s_m > 0.0 && s.progress_m >= track_.finish_s_m;
    why = after_finish ? "stopped after the finish line" : "stopped";
    return true;
  }
  if (model_.time_s() >= p_.max_sim_time_s) {
    why = "sim time limit";
    return true;
  }
  if (p_.timeout_wall_s > 0 && static_cast<double>(clock::mono_ns() - wall_start_ns_) * 1e-9 >= p_.timeout_wall_s) {
    why = "wall-clock limit";
    return true;
  }
  return false;
}

sim::RunReport Session::run(const std::function<bool()>& stop,
                            const std::function<void(const std::string&)>& on_progress) {
  wall_start_ns_ = clock::mono_ns();
  const double T = lidar_.revolution_period_s();
  std::string why;
  std::int64_t last_progress_ns = wall_start_ns_;
  // The body's attitude is the one at the end of the interval being generated (at most one revolution, 0.1 s,
  // against the body's own lag of about 0.15 s).
  auto pose_fn = [this](double t) {
    Eigen::Isometry3d T_map_base = sim::base_pose_on_ground(model_.pose_at(t), p_.ground, {vehicle_.wheelbase_m, vehicle_.track_m});
    if (!p_.world.body.none()) T_map_base.linear() = T_map_base.linear() * body_.rotation();
    return T_map_base;
  };
  auto sink = [this](const lidar::vlp16::DataPacket& pkt, double stamp_s) {
    packets_(pkt.data(), pkt.size(), stamp_s);
  };
  auto progress = [&] {
    const std::int64_t now = clock::mono_ns();
    if (now - last_progress_ns < 1'000'000'000LL) return;
    last_progress_ns = now;
    if (trace_) std::fflush(trace_.get());
    const auto& s = eval_.summary();
    char line[256];
    std::snprintf(line, sizeof line, "%s lap %d/%d, %.1f m, %.2f m/s, sim %.1f s, %lld frames (%lld dropped)",
                  armed_ ? "driving:" : "waiting for the kart to be armed:", std::min(s.laps_completed + 1, p_.laps),
                  p_.laps, s.distance_m, model_.state().speed_mps, model_.time_s(), static_cast<long long>(frames_),
                  static_cast<long long>(frames_dropped_));
    on_progress(line);
  };
  bool ended = false;
  if (p_.lockstep) {
    // Each burst ends a few packets past the cut: the driver completes a cloud when it sees the first firing past
    // the cut, so those packets must belong to the burst whose answer is awaited.
    const double past_cut_s = 2.5 * lidar_.packet_period_s();
    for (std::int64_t k = 0; !ended && !stop(); ++k) {
      const double t0 = k * T + (k > 0 ? past_cut_s : 0.0), t1 = (k + 1) * T + past_cut_s;
      step_model_to(t1);
      receive_frames(t1, true, /*counts_as_answer=*/false);  // late answers to earlier revolutions
      lidar_.generate(t0, t1, pose_fn, sink);
      last_revolution_sent_ns_ = clock::mono_ns();
      ++frames_;
      // Wait for the command derived from this revolution (until in step: at most 0.5 s, the stack may not be up).
      new_tag_ = false;
      awaited_revolution_ = k;
      const bool probe = probing_;
      const double wait_s = in_step_ ? p_.lockstep_wait_s : std::min(p_.lockstep_wait_s, 0.5);
      const std::int64_t deadline = clock::mono_ns() + static_cast<std::int64_t>(wait_s * 1e9);
      while (!new_tag_ && clock::mono_ns() < deadline && !stop()) {
        receive_frames(t1, true, /*counts_as_answer=*/true);
        if (new_tag_) break;
        // Wait for the next frame on the bus's descriptor (bounded) rather than spinning.
        struct pollfd pfd {bus_->fd(), POLLIN, 0};
        ::poll(&pfd, 1, 5);
      }
      if (!new_tag_ && armed_) ++frames_dropped_;
      if (probe && !new_tag_) probing_ = false;  // the probe went unanswered: the stack is not up yet
      if (need_quiet_) {
        // Hold (the model does not move) until no new tag has come for 0.5 s, at most 1 s (the driver's lockstep
        // watchdog allows 2 s): every answer in flight is then in, and the next revolution is the only one
        // outstanding, so its answer tells which tag answers which revolution.
        need_quiet_ = false;
        const std::int64_t hold_start = clock::mono_ns();
        std::int64_t quiet_since = hold_start;
        std::uint8_t tag = last_tag_;
        while (!stop()) {
          const std::int64_t now = clock::mono_ns();
          if (now - quiet_since >= 500'000'000LL || now - hold_start >= 1'000'000'000LL) break;
          receive_frames(t1, true, /*counts_as_answer=*/false);
          if (last_tag_ != tag) {
            tag = last_tag_;
            quiet_since = clock::mono_ns();
          }
          struct pollfd pfd {bus_->fd(), POLLIN, 0};
          ::poll(&pfd, 1, 5);
        }
        probing_ = true;
      }
      if (!armed_ && static_cast<double>(clock::mono_ns() - wall_start_ns_) * 1e-9 > p_.startup_wait_s) {
        why = "the stack never armed the kart";
        break;
      }
      ended = finished(why);
      progress();
    }
    KART_LOG_INFO(kLog,
                  "lockstep: in step from revolution %lld; %llu late answers applied but not waited for, %llu tag "
                  "jumps followed",
                  static_cast<long long>(in_step_from_), static_cast<unsigned long long>(late_answers_),
                  static_cast<unsigned long long>(tag_jumps_));
  } else {
    const double chunk = lidar_.packet_period_s();
    double t = 0.0;
    double next_cut = T;
    while (!ended && !stop()) {
      const double t_next = t + chunk;
      step_model_to(t_next);
      lidar_.generate(t, t_next, pose_fn, sink);
      if (t_next >= next_cut) {
        last_revolution_sent_ns_ = clock::mono_ns();
        ++frames_;
        if (armed_ && !new_tag_) ++frames_dropped_;
        new_tag_ = false;
        next_cut += T;
      }
      receive_frames(t_next, false, /*counts_as_answer=*/true);
      t = t_next;
      sleep_until_wall(wall_start_ns_ + static_cast<std::int64_t>(t * 1e9));
      if (!armed_ && static_cast<double>(clock::mono_ns() - wall_start_ns_) * 1e-9 > p_.startup_wait_s) {
        why = "the stack never armed the kart";
        break;
      }
      ended = finished(why);
      progress();
    }
  }
  if (why.empty()) why = "interrupted";
  if (trace_) std::fflush(trace_.get());

  sim::RunReport r;
  sim::fill_from_summary(r, track_, eval_.summary());
  r.final_cone_clearance_m = eval_.final_cone_clearance_m();
  sim::fill_track_and_limit(r, track_, vehicle_);
  r.lockstep = p_.lockstep;
  r.laps_requested = p_.laps;
  r.sim_time_s = model_.time_s();
  r.wall_time_s = static_cast<double>(clock::mono_ns() - wall_start_ns_) * 1e-9;
  r.latency = sim::latency_stats(latencies_ms_);
  r.frames = frames_;
  r.frames_dropped = frames_dropped_;
  r.result = why;
  KART_LOG_INFO(kLog, "%s after %.1f s sim time (%.1f s wall): %llu commands applied, %llu bad CAN frames",
                why.c_str(), r.sim_time_s, r.wall_time_s, static_cast<unsigned long long>(commands_applied_),
                static_cast<unsigned long long>(bad_frames_));
  return r;
}

}  // namespace kart::simulation
