#pragma once
// Drawing one frame of the live view from core types: the cost grid, the planned path and goal, the kart and a text
// panel. No DDS here: `kart view` converts the messages and calls this; tests call it directly.
//
// Layout: the grid on the left, forward up (image row r shows grid row rows-1-r, image column c grid column c, so
// the kart's right is the image's right, as in kart/perception/costmap_image.hpp), each cell `scale` x `scale`
// pixels; the text panel on the right, as tall as the grid. Grey levels are the costs as in that file: cost 0
// black, 100 white, pixel = (cost * 255 + 50) / 100. Everything else has a colour that no grey can take.
#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "kart/common/types.hpp"

namespace kart::viz {

/// Colours (BGR), none of them a grey, so a pixel's colour says what it shows.
namespace colour {
inline const cv::Vec3b kUnknown{96, 32, 0};      ///< dark blue: a cell with no information (cost -1)
inline const cv::Vec3b kPath{0, 220, 0};         ///< green polyline through the path points
inline const cv::Vec3b kGoal{255, 0, 255};       ///< magenta ring and cross
inline const cv::Vec3b kKart{0, 165, 255};       ///< orange triangle, apex forward
inline const cv::Vec3b kSteering{255, 255, 0};   ///< cyan: measured road-wheel angle, from the kart's apex
inline const cv::Vec3b kCommand{0, 0, 230};      ///< red: commanded steering, from the kart's apex
inline const cv::Vec3b kPanel{40, 24, 24};       ///< panel background (a dark blue-grey, not a grey)
inline const cv::Vec3b kNoGrid{64, 0, 64};       ///< grid area before any grid (or a malformed one)
}  // namespace colour

/// The grey level of a known cost (0..100, larger costs clamp to 100).
inline std::uint8_t grey_of_cost(int cost) {
  const int c = cost < 0 ? 0 : (cost > 100 ? 100 : cost);
  return static_cast<std::uint8_t>((c * 255 + 50) / 100);
}

/// A point in `base` (x forward, y left), metres.
struct PointBase {
  double x_m = 0.0;
  double y_m = 0.0;
};

/// The driver's watchdog state (kart_msgs/VehicleState stop_state).
enum class StopState : std::uint8_t { armed = 0, braking = 1, latched = 2 };
const char* to_string(StopState s);

/// What the driver reports of the kart.
struct KartState {
  double speed_mps = 0.0;
  double steering_rad = 0.0;  ///< measured road-wheel angle, positive left
  bool autonomous = false;
  std::optional<StopState> stop_state;  ///< empty when the source does not say
  std::string stop_cause;               ///< empty when armed
  std::uint32_t trip_count = 0;
  double age_s = NAN;  ///< since it was received; NaN: unknown
};

/// The last drive command (rt/kart/cmd).
struct DriveCommand {
  double speed_mps = 0.0;
  double steering_rad = 0.0;  ///< positive left
  double accel_mps2 = 0.0;
  double age_s = NAN;  ///< since it was received; NaN: unknown
};

/// Everything one frame shows. Pointers and spans are borrowed for the call only.
struct Scene {
  const CostGrid* grid = nullptr;  ///< null: no grid yet
  double grid_age_s = NAN;         ///< now minus the grid's (source cloud's) stamp; NaN: unknown
  std::span<const PointBase> path_base;  ///< start first; drawn only with a grid
  std::optional<PointBase> goal_base;
  std::optional<KartState> state;
  std::optional<DriveCommand> command;
  std::uint64_t frame = 0;  ///< frame counter shown in the panel
};

struct RenderOptions {
  /// Pixels per cell side (1..8). 2 shows the default 401 x 201 grid in 802 x 402 pixels.
  int scale = 2;
  /// Width of the text panel, pixels (>= 160: the longest line must fit).
  int panel_width_px = 300;
  /// Grid area shown before the first grid arrives, cells (the default perception grid).
  int placeholder_rows = 401;
  int placeholder_cols = 201;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// Where things are in a rendered frame.
struct Layout {
  cv::Rect grid_px;   ///< the grid area
  cv::Rect panel_px;  ///< the text panel
};

/// True when `grid` has cells and as many costs as cells (what the renderer draws; otherwise it shows none).
bool drawable(const CostGrid& grid);

/// Pixel (sub-pixel, in the grid area's coordinates) of a point in `base`, for a drawable grid.
cv::Point2d base_to_pixel(const CostGrid& grid, int scale, const PointBase& p_base);
/// Centre pixel of cell (row, col).
cv::Point cell_pixel(const CostGrid& grid, int scale, int row, int col);
/// The LiDAR's cell: perception centres the grid on the LiDAR, with odd row and column counts, so the LiDAR lies
/// in cell (rows / 2, cols / 2).
inline int lidar_row(const CostGrid& grid) { return grid.rows / 2; }
inline int lidar_col(const CostGrid& grid) { return grid.cols / 2; }

/// Draws frames into reused images: after the first frame of a given grid size the images, the text buffer and the
/// shapes' point arrays are reused, so a frame does not allocate its own memory.
class Renderer {
 public:
  explicit Renderer(const RenderOptions& options = {});
  /// Renders `scene`; the returned image (CV_8UC3, BGR) stays valid until the next call. A malformed grid or
  /// non-finite path points are not drawn (the panel says so); this never throws on bad scene content.
  const cv::Mat& render(const Scene& scene);
  /// The layout of the last frame rendered.
  const Layout& layout() const { return layout_; }
  const RenderOptions& options() const { return options_; }

 private:
  void draw_grid(const CostGrid& grid);
  void draw_path(const Scene& scene, const CostGrid& grid);
  void draw_steering(const Scene& scene, const CostGrid& grid);
  void draw_kart(const CostGrid& grid);
  void draw_panel(const Scene& scene, bool grid_ok);

  RenderOptions options_;
  Layout layout_;
  cv::Mat cells_;   // one pixel per cell
  cv::Mat canvas_;  // the frame
  std::string text_;  // one panel line (its capacity is kept)
};

}  // namespace kart::viz
