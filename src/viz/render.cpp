#include "kart/common/angles.hpp"
#include "kart/viz/render.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace kart::viz {
namespace {
// Sub-pixel drawing: OpenCV takes fixed-point coordinates with this many fractional bits.
constexpr int kShift = 4;
constexpr double kShiftScale = 1 << kShift;

// The marker sizes, in metres, so they keep their meaning at any scale and resolution.
constexpr double kKartLength_m = 1.2;
constexpr double kKartWidth_m = 0.8;
constexpr double kGoalRadius_m = 0.4;
constexpr double kSteeringLine_m = 2.0;

const cv::Scalar kText{230, 230, 230};
const cv::Scalar kTextDim{150, 150, 150};
const cv::Scalar kTextWarn{0, 140, 255};
const cv::Scalar kTextBad{60, 60, 255};
const cv::Scalar kTextCommand{90, 90, 255};  // the command line's red, lightened to read on the panel

cv::Scalar scalar(const cv::Vec3b& c) { return cv::Scalar(c[0], c[1], c[2]); }

cv::Point fixed(const cv::Point2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x * kShiftScale)), static_cast<int>(std::lround(p.y * kShiftScale)));
}

bool finite(const PointBase& p) { return std::isfinite(p.x_m) && std::isfinite(p.y_m); }
}  // namespace

const char* to_string(StopState s) {
  switch (s) {
    case StopState::armed: return "ARMED";
    case StopState::braking: return "BRAKING";
    case StopState::latched: return "LATCHED";
  }
  return "?";
}

void RenderOptions::validate() const {
  if (scale < 1 || scale > 8) throw std::invalid_argument("viz scale must be 1..8 pixels per cell, not " +
                                                          std::to_string(scale));
  if (panel_width_px < 160 || panel_width_px > 2000)
    throw std::invalid_argument("viz panel_width_px must be 160..2000, not " + std::to_string(panel_width_px));
  if (placeholder_rows < 1 || placeholder_cols < 1 || placeholder_rows > 4096 || placeholder_cols > 4096)
    throw std::invalid_argument("viz placeholder grid must be 1..4096 cells each way");
}

bool drawable(const CostGrid& grid) {
  return grid.rows > 0 && grid.cols > 0 && grid.rows <= 4096 && grid.cols <= 4096 &&
         grid.cost.size() == static_cast<std::size_t>(grid.rows) * static_cast<std::size_t>(grid.cols) &&
         grid.resolution_m > 0.0 && std::isfinite(grid.resolution_m) && std::isfinite(grid.origin_x_m) &&
         std::isfinite(grid.origin_y_m);
}

cv::Point2d base_to_pixel(const CostGrid& grid, int scale, const PointBase& p) {
  // Continuous cell coordinates (row grows forward, column to the right), then image coordinates with pixel
  // centres at integers (as OpenCV draws).
  const double row_f = (p.x_m - grid.origin_x_m) / grid.resolution_m;
  const double col_f = (grid.origin_y_m - p.y_m) / grid.resolution_m;
  return cv::Point2d(col_f * scale - 0.5, (grid.rows - row_f) * scale - 0.5);
}

cv::Point cell_pixel(const CostGrid& grid, int scale, int row, int col) {
  return cv::Point(col * scale + scale / 2, (grid.rows - 1 - row) * scale + scale / 2);
}

Renderer::Renderer(const RenderOptions& options) : options_(options) { options_.validate(); }

const cv::Mat& Renderer::render(const Scene& scene) {
  const bool grid_ok = scene.grid != nullptr && drawable(*scene.grid);
  const int s = options_.scale;
  const int rows = grid_ok ? scene.grid->rows : options_.placeholder_rows;
  const int cols = grid_ok ? scene.grid->cols : options_.placeholder_cols;
  layout_.grid_px = cv::Rect(0, 0, cols * s, rows * s);
  layout_.panel_px = cv::Rect(cols * s, 0, options_.panel_width_px, rows * s);
  canvas_.create(rows * s, cols * s + options_.panel_width_px, CV_8UC3);  // no-op when the size is unchanged

  if (grid_ok) {
    const CostGrid& grid = *scene.grid;
    // Back to front: the steering lines under the path, the path under the goal, the kart on top.
    draw_grid(grid);
    draw_steering(scene, grid);
    draw_path(scene, grid);
    draw_kart(grid);
  } else {
    canvas_(layout_.grid_px).setTo(scalar(colour::kNoGrid));
  }
  draw_panel(scene, grid_ok);
  return canvas_;
}

void Renderer::draw_grid(const CostGrid& grid) {
  cells_.create(grid.rows, grid.cols, CV_8UC3);
  for (int r = 0; r < grid.rows; ++r) {
    const int row = grid.rows - 1 - r;  // forward up
    const std::int8_t* in = grid.cost.data() + static_cast<std::size_t>(row) * grid.cols;
    auto* out = cells_.ptr<cv::Vec3b>(r);
    for (int c = 0; c < grid.cols; ++c) {
      const int v = in[c];
      if (v < 0) {
        out[c] = colour::kUnknown;
      } else {
        const std::uint8_t g = grey_of_cost(v);
        out[c] = cv::Vec3b(g, g, g);
      }
    }
  }
  cv::Mat area = canvas_(layout_.grid_px);
  if (options_.scale == 1) cells_.copyTo(area);
  else cv::resize(cells_, area, area.size(), 0, 0, cv::INTER_NEAREST);
}

void Renderer::draw_path(const Scene& scene, const CostGrid& grid) {
  cv::Mat area = canvas_(layout_.grid_px);
  const int s = options_.scale;
  const int thickness = std::max(1, s);
  // Non-finite points break the line: the segments either side are drawn, nothing joins across them.
  const PointBase* prev = nullptr;
  for (const PointBase& p : scene.path_base) {
    if (!finite(p)) {
      prev = nullptr;
      continue;
    }
    if (prev) {
      cv::line(area, fixed(base_to_pixel(grid, s, *prev)), fixed(base_to_pixel(grid, s, p)), scalar(colour::kPath),
               thickness, cv::LINE_8, kShift);
    }
    prev = &p;
  }
  if (scene.path_base.size() == 1 && finite(scene.path_base[0])) {
    cv::circle(area, fixed(base_to_pixel(grid, s, scene.path_base[0])), static_cast<int>(thickness * kShiftScale),
               scalar(colour::kPath), cv::FILLED, cv::LINE_8, kShift);
  }
  if (scene.goal_base && finite(*scene.goal_base)) {
    const cv::Point2d g = base_to_pixel(grid, s, *scene.goal_base);
    const double r = std::max(3.0, kGoalRadius_m / grid.resolution_m * s);
    cv::circle(area, fixed(g), static_cast<int>(r * kShiftScale), scalar(colour::kGoal), thickness, cv::LINE_8,
               kShift);
    cv::line(area, fixed(g + cv::Point2d(-r, 0)), fixed(g + cv::Point2d(r, 0)), scalar(colour::kGoal), thickness,
             cv::LINE_8, kShift);
    cv::line(area, fixed(g + cv::Point2d(0, -r)), fixed(g + cv::Point2d(0, r)), scalar(colour::kGoal), thickness,
             cv::LINE_8, kShift);
  }
}

namespace {
// The kart marker: it faces +x_base, which is up in the image; the triangle's centroid sits on the LiDAR's cell.
struct KartMarker {
  cv::Point2d centre, apex, rear_left, rear_right;
};
KartMarker kart_marker(const CostGrid& grid, int scale) {
  const double px_per_m = scale / grid.resolution_m;
  const double length = std::max(9.0, kKartLength_m * px_per_m);
  const double width = std::max(7.0, kKartWidth_m * px_per_m);
  const cv::Point centre = cell_pixel(grid, scale, lidar_row(grid), lidar_col(grid));
  const cv::Point2d c(centre.x, centre.y);
  return KartMarker{c, c + cv::Point2d(0.0, -2.0 * length / 3.0), c + cv::Point2d(-width / 2.0, length / 3.0),
                    c + cv::Point2d(width / 2.0, length / 3.0)};
}
}  // namespace

void Renderer::draw_kart(const CostGrid& grid) {
  const KartMarker k = kart_marker(grid, options_.scale);
  const cv::Point corners[3] = {fixed(k.apex), fixed(k.rear_left), fixed(k.rear_right)};
  cv::fillConvexPoly(canvas_(layout_.grid_px), corners, 3, scalar(colour::kKart), cv::LINE_8, kShift);
}

void Renderer::draw_steering(const Scene& scene, const CostGrid& grid) {
  cv::Mat area = canvas_(layout_.grid_px);
  const int s = options_.scale;
  const cv::Point2d apex = kart_marker(grid, s).apex;
  // From the marker's apex; positive angles turn left (image -x).
  const double line_px = std::max(12.0, kSteeringLine_m * s / grid.resolution_m);
  auto steering_line = [&](double angle_rad, const cv::Vec3b& col) {
    if (!std::isfinite(angle_rad)) return;
    const cv::Point2d tip = apex + cv::Point2d(-std::sin(angle_rad) * line_px, -std::cos(angle_rad) * line_px);
    cv::line(area, fixed(apex), fixed(tip), scalar(col), std::max(1, s / 2 + 1), cv::LINE_8, kShift);
  };
  if (scene.command) steering_line(scene.command->steering_rad, colour::kCommand);
  if (scene.state) steering_line(scene.state->steering_rad, colour::kSteering);
}

void Renderer::draw_panel(const Scene& scene, bool grid_ok) {
  cv::Mat panel = canvas_(layout_.panel_px);
  panel.setTo(scalar(colour::kPanel));
  const double font_scale = 0.45;
  const int line_h = 18;
  int y = 20;
  char buf[128];
  auto line = [&](const cv::Scalar& col) {
    text_.assign(buf);
    cv::putText(panel, text_, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, font_scale, col, 1, cv::LINE_AA);
    y += line_h;
  };
  auto gap = [&] { y += line_h / 2; };

  std::snprintf(buf, sizeof buf, "kart view   frame %llu", static_cast<unsigned long long>(scene.frame));
  line(kText);
  gap();

  // The grid.
  if (!scene.grid) {
    std::snprintf(buf, sizeof buf, "no cost grid yet");
    line(kTextWarn);
  } else if (!grid_ok) {
    std::snprintf(buf, sizeof buf, "grid malformed: %d x %d, %zu costs", scene.grid->rows, scene.grid->cols,
                  scene.grid->cost.size());
    line(kTextBad);
  } else {
    const CostGrid& g = *scene.grid;
    std::snprintf(buf, sizeof buf, "grid %d x %d cells of %.2f m", g.rows, g.cols, g.resolution_m);
    line(kText);
    if (g.quality != GridQuality::ok) {
      std::snprintf(buf, sizeof buf, "grid %s (not to be trusted)", g.quality == GridQuality::empty ? "empty" : "degraded");
      line(kTextBad);
    }
  }
  if (std::isfinite(scene.grid_age_s)) {
    std::snprintf(buf, sizeof buf, "grid age %.3f s", scene.grid_age_s);
    line(scene.grid_age_s > 0.5 ? kTextWarn : kText);
  }
  gap();

  // The kart.
  if (!scene.state) {
    std::snprintf(buf, sizeof buf, "no vehicle state yet");
    line(kTextWarn);
  } else {
    const KartState& k = *scene.state;
    std::snprintf(buf, sizeof buf, "speed %.2f m/s", k.speed_mps);
    line(kText);
    std::snprintf(buf, sizeof buf, "steering %+.1f deg", k.steering_rad * kRadToDeg);
    line(scalar(colour::kSteering));
    std::snprintf(buf, sizeof buf, "mode %s", k.autonomous ? "autonomous" : "manual");
    line(kText);
    if (k.stop_state) {
      std::snprintf(buf, sizeof buf, "watchdog %s, %u trips", to_string(*k.stop_state), k.trip_count);
      line(*k.stop_state == StopState::armed ? kText : kTextWarn);
      if (!k.stop_cause.empty()) {
        // Long causes are cut to what fits the panel.
        const int fit = std::max(8, (options_.panel_width_px - 20) / 8);
        std::snprintf(buf, sizeof buf, "  %.*s", std::min(fit, 100), k.stop_cause.c_str());
        line(kTextDim);
      }
    }
    if (std::isfinite(k.age_s)) {
      std::snprintf(buf, sizeof buf, "state age %.3f s", k.age_s);
      line(kTextDim);
    }
  }
  gap();

  // The command.
  if (!scene.command) {
    std::snprintf(buf, sizeof buf, "no command yet");
    line(kTextWarn);
  } else {
    const DriveCommand& c = *scene.command;
    std::snprintf(buf, sizeof buf, "cmd %.2f m/s, %+.1f deg", c.speed_mps, c.steering_rad * kRadToDeg);
    line(kTextCommand);
    std::snprintf(buf, sizeof buf, "cmd accel %+.2f m/s2", c.accel_mps2);
    line(kText);
    if (std::isfinite(c.age_s)) {
      std::snprintf(buf, sizeof buf, "cmd age %.3f s", c.age_s);
      line(kTextDim);
    }
  }
  gap();

  // The plan.
  if (scene.path_base.empty()) {
    std::snprintf(buf, sizeof buf, "no path for this grid");
    line(kTextWarn);
  } else {
    double length_m = 0.0;
    for (std::size_t i = 1; i < scene.path_base.size(); ++i) {
      const PointBase& a = scene.path_base[i - 1];
      const PointBase& b = scene.path_base[i];
      if (finite(a) && finite(b)) length_m += std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    }
    std::snprintf(buf, sizeof buf, "path %zu points, %.1f m", scene.path_base.size(), length_m);
    line(scalar(colour::kPath));
  }
  if (scene.goal_base && finite(*scene.goal_base)) {
    std::snprintf(buf, sizeof buf, "goal x %.1f m, y %+.1f m", scene.goal_base->x_m, scene.goal_base->y_m);
    line(scalar(colour::kGoal));
  }

  // Legend and scale bar at the bottom.
  const int bottom = panel.rows - 10;
  const struct {
    const cv::Vec3b* col;
    const char* name;
  } legend[] = {{&colour::kPath, "path"},     {&colour::kGoal, "goal"},         {&colour::kKart, "kart"},
                {&colour::kSteering, "steer"}, {&colour::kCommand, "cmd steer"}, {&colour::kUnknown, "unknown"}};
  const int legend_rows = 3;
  int ly = bottom - line_h * (legend_rows + 1);
  if (ly > y) {
    for (int i = 0; i < 6; ++i) {
      const int lx = 10 + (i % 2) * (options_.panel_width_px / 2);
      const int row_y = ly + (i / 2) * line_h;
      cv::rectangle(panel, cv::Rect(lx, row_y - 10, 14, 10), scalar(*legend[i].col), cv::FILLED);
      text_.assign(legend[i].name);
      cv::putText(panel, text_, cv::Point(lx + 20, row_y), cv::FONT_HERSHEY_SIMPLEX, font_scale, kTextDim, 1,
                  cv::LINE_AA);
    }
    if (grid_ok) {
      // The longest round length that fits the panel.
      const double px_per_m = options_.scale / scene.grid->resolution_m;
      double bar_m = 10.0;
      for (double m : {10.0, 5.0, 2.0, 1.0, 0.5, 0.2}) {
        bar_m = m;
        if (m * px_per_m <= options_.panel_width_px - 90) break;
      }
      const int bar_px = static_cast<int>(std::lround(bar_m * px_per_m));
      cv::line(panel, cv::Point(10, bottom - 4), cv::Point(10 + bar_px, bottom - 4), kText, 2, cv::LINE_8);
      std::snprintf(buf, sizeof buf, "%g m", bar_m);
      text_.assign(buf);
      cv::putText(panel, text_, cv::Point(16 + bar_px, bottom), cv::FONT_HERSHEY_SIMPLEX, font_scale, kText, 1,
                  cv::LINE_AA);
    }
  }
}

}  // namespace kart::viz
