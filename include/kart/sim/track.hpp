#pragma once
// A cone track in the `map` frame: the cones, the start pose, the recovered boundaries and the centreline,
// with the geometric queries the simulator and the lap evaluation need.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "kart/common/types.hpp"

namespace kart::sim {

/// A malformed or unusable track: "<file>:<line>: <reason>" (line 0 or omitted when the whole file is at fault).
class TrackError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a cone marks. Left cones are blue, right cones yellow (seen in the driving direction).
enum class ConeKind : std::uint8_t { left, right, orange, big_orange, unknown };
const char* to_string(ConeKind kind);

struct Cone {
  double x_m = 0.0;  ///< map frame
  double y_m = 0.0;
  ConeKind kind = ConeKind::unknown;
};

struct Point2 {
  double x_m = 0.0;
  double y_m = 0.0;
};

/// One centreline sample: position, arc length from the start and the free width to either boundary.
struct CentrelinePoint {
  double x_m = 0.0;
  double y_m = 0.0;
  double s_m = 0.0;            ///< arc length from the first point, along the driving direction
  double width_left_m = 0.0;   ///< centre to left boundary
  double width_right_m = 0.0;  ///< centre to right boundary
};

/// Where a point lies relative to the centreline.
struct TrackProjection {
  double s_m = 0.0;            ///< arc length of the foot point, in [0, length) on a closed track
  double lateral_m = 0.0;      ///< signed offset, positive to the left of the driving direction
  std::size_t segment = 0;     ///< index i of the segment (point i to point i+1, wrapping on a closed track)
  double width_left_m = 0.0;   ///< corridor half-widths interpolated at the foot point
  double width_right_m = 0.0;
  double heading_rad = 0.0;    ///< direction of the centreline at the foot point
};

struct Track {
  std::string name;
  std::vector<Cone> cones;
  Pose2 start;                           ///< T_map_base at the start
  std::vector<Point2> left_boundary;     ///< ordered in the driving direction; not repeated at the end when closed
  std::vector<Point2> right_boundary;
  std::vector<CentrelinePoint> centreline;  ///< ordered, first point at the start; not repeated when closed
  bool has_lap = false;                  ///< closed circuit (the last point connects back to the first)
  double length_m = 0.0;                 ///< centreline length, including the closing segment when closed
  /// Open track: arc length of its finish line, before the end (an FSSIM layout's last timekeeping line: the
  /// acceleration event's finish at 75 m, with its braking zone behind it up to the closing wall); -1 when it has
  /// none, and then its end is the finish.
  double finish_s_m = -1.0;

  /// Recomputes s_m along the centreline and length_m. Throws TrackError with fewer than 2 points.
  void finalize();

  std::size_t segment_count() const;
  /// Projects a point onto the centreline. With a hint (a previous result's segment), only segments within
  /// `window` of it are searched first, which keeps a trajectory on its own branch where the track passes
  /// near itself; the whole centreline is searched when that finds nothing within the corridor.
  TrackProjection project(double x_m, double y_m, std::optional<std::size_t> hint_segment = std::nullopt,
                          std::size_t window = 40) const;
  /// True when the point is within the corridor widened by `tolerance_m` on both sides.
  bool inside(double x_m, double y_m, double tolerance_m = 0.0) const;
  /// Signed cross-track error (positive left), the lateral offset of project().
  double cross_track_error_m(double x_m, double y_m) const;
  /// Index into `cones` of the cone nearest the point; empty when there are no cones.
  std::optional<std::size_t> nearest_cone(double x_m, double y_m) const;
  /// Position and heading on the centreline at arc length s (wrapped on a closed track, clamped on an open one).
  Pose2 pose_at(double s_m) const;
  /// Smallest and largest total corridor width (left + right) over the centreline.
  double min_width_m() const;
  double max_width_m() const;
  /// Median distance from a boundary cone (left or right) to the nearest cone of the same side; 0 with fewer
  /// than two such cones.
  double median_cone_spacing_m() const;
};

/// Builds cones-free geometry helpers shared by the loaders and the generator.
namespace geometry {
/// Arc-length resampling of a polyline at `step_m` (the closing segment included when `closed`).
std::vector<Point2> resample(const std::vector<Point2>& polyline, double step_m, bool closed);
/// Polyline length (with the closing segment when `closed`).
double polyline_length(const std::vector<Point2>& polyline, bool closed);
/// Distance from p to the polyline.
double distance_to_polyline(const std::vector<Point2>& polyline, Point2 p, bool closed);
/// True when two non-adjacent segments of the polyline cross.
bool self_intersects(const std::vector<Point2>& polyline, bool closed);
/// True when any segment of `a` crosses any segment of `b`.
bool polylines_intersect(const std::vector<Point2>& a, bool a_closed, const std::vector<Point2>& b, bool b_closed);
/// Smallest radius of curvature from three-point circles spaced `span` samples apart.
double min_radius_m(const std::vector<Point2>& polyline, bool closed, std::size_t span = 2);
}  // namespace geometry

}  // namespace kart::sim
