#pragma once
// Steering for a controlled stop: the driver's watchdog brakes the kart when commands stop coming (a participant
// died or froze, the LiDAR went silent). Holding the last steering angle drives a circle of the last curvature,
// which leaves a corridor that bends differently within the 10 m or so a stop from 11 m/s takes. Instead the
// driver keeps the newest planned path (where the planner meant to drive, in the `base` frame of the cloud it was
// planned from) and steers along it by dead reckoning from the kart's own feedback (speed and road-wheel angle,
// kinematic bicycle), with pure pursuit, until the kart stands or the path ends.
//
// Time is injected (wall-clock nanoseconds, the clock the driver stamps its clouds with): no clock, no threads, no
// DDS.
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "kart/common/config.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/control/path.hpp"
#include "kart/control/pure_pursuit.hpp"

namespace kart::control {

struct StopPathParams {
  /// s. A path planned from a cloud older than this when the stop starts is not followed (the steering is held).
  double max_path_age_s = 0.5;
  /// Pursuit point: lookahead_gain_s * speed, clamped to [min_lookahead_m, max_lookahead_m].
  double lookahead_gain_s = 0.5;
  double min_lookahead_m = 2.0;
  double max_lookahead_m = 6.0;
  /// s. Odometry kept for placing a path planned from an older cloud.
  double odometry_history_s = 2.0;

  /// Throws config::ConfigError naming the field.
  void validate() const;
};
/// Reads the `stop_path:` map of profiles/kart/can.yaml (unknown keys rejected) and validates it.
StopPathParams load_stop_path_params(config::Reader& reader);

/// A pose in the odometry frame (where the dead reckoning started).
struct OdomPose {
  std::int64_t stamp_ns = 0;
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
};

class StopPathFollower {
 public:
  StopPathFollower(const VehicleParams& vehicle, const StopPathParams& params = {});

  /// The kart's feedback at `now_ns`: measured speed and road-wheel angle. Integrates the pose (a gap longer than
  /// 0.5 s, or a clock going back, restarts the integration without moving).
  void on_odometry(double speed_mps, double steering_rad, std::int64_t now_ns);
  /// A planned path: points in `base` at the time of the cloud it was planned from (`cloud_stamp_ns`). Placed in
  /// the odometry frame with the pose at that time; a path from before the odometry history is ignored (false).
  bool on_path(const std::vector<PathPoint>& points_base, std::int64_t cloud_stamp_ns);
  /// The stop begins at `now_ns`: from now on steering() follows the newest path, if it is fresh enough and
  /// `follow` (false: this stop holds the steering, e.g. one the planner asked for).
  void begin_stop(std::int64_t now_ns, bool follow = true);
  /// The stop is over (re-armed): steering() says nothing until the next begin_stop().
  void end_stop();
  /// During a stop: the road-wheel angle that follows the path from the current pose; nothing when there is no
  /// stop, no usable path (none, too old when the stop began) or the kart has driven past its end.
  std::optional<double> steering() const;

  bool stopping() const { return stopping_; }
  bool following() const { return stopping_ && follow_; }
  const OdomPose& pose() const { return pose_; }
  /// The newest path in the odometry frame (empty when none).
  const std::vector<PathPoint>& path_odom() const { return path_odom_; }

 private:
  std::optional<OdomPose> pose_at(std::int64_t stamp_ns) const;

  VehicleParams vehicle_;
  StopPathParams params_;
  PurePursuitParams pursuit_;
  OdomPose pose_;
  bool have_pose_ = false;
  double speed_mps_ = 0.0;
  std::deque<OdomPose> history_;
  std::vector<PathPoint> path_odom_;
  std::int64_t path_stamp_ns_ = 0;
  bool stopping_ = false;
  bool follow_ = false;
};

}  // namespace kart::control
