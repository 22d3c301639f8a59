#include "kart/sim/plot.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace kart::sim {
namespace {

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kAxis(90, 90, 90);
const cv::Scalar kText(30, 30, 30);
const cv::Scalar kBlue(200, 70, 0);
const cv::Scalar kYellow(0, 200, 250);
const cv::Scalar kOrange(0, 130, 255);
const cv::Scalar kGrey(150, 150, 150);
const cv::Scalar kRed(0, 0, 220);
const cv::Scalar kGreen(0, 160, 0);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

double nice_tick(double span, int target_ticks) {
  const double raw = span / std::max(1, target_ticks);
  const double mag = std::pow(10.0, std::floor(std::log10(std::max(raw, 1e-9))));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) return m * mag;
  return 10.0 * mag;
}

std::string fmt(const char* f, double v) {
  if (std::abs(v) < 1e-9) v = 0.0;  // no "-0" labels
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.5, const cv::Scalar& c = kText,
          int thickness = 1) {
  cv::putText(img, s, p, kFont, scale, c, thickness, cv::LINE_AA);
}

int text_width(const std::string& s, double scale, int thickness = 1) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, thickness, &base).width;
}

}  // namespace

PlotImage render_lap_plot(const Track& track, const LapSummary& summary, const PlotOptions& options) {
  // World extent.
  double min_x = std::numeric_limits<double>::infinity(), min_y = min_x, max_x = -min_x, max_y = -min_x;
  auto grow = [&](double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    min_x = std::min(min_x, x);
    max_x = std::max(max_x, x);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
  };
  for (const auto& c : track.cones) grow(c.x_m, c.y_m);
  for (const auto& c : track.centreline) grow(c.x_m, c.y_m);
  for (const auto& p : summary.path) grow(p.x_m, p.y_m);
  grow(track.start.x_m, track.start.y_m);
  if (!std::isfinite(min_x)) min_x = max_x = min_y = max_y = 0.0;
  const double pad_m = 3.0;
  min_x -= pad_m;
  min_y -= pad_m;
  max_x += pad_m;
  max_y += pad_m;

  const int width = std::max(400, options.width_px);
  const int ml = 70, mr = 30, mt = 100, mb = 45;
  const double span_x = std::max(1.0, max_x - min_x), span_y = std::max(1.0, max_y - min_y);
  const int max_map_h = static_cast<int>(width * 0.9);
  const double scale = std::min((width - ml - mr) / span_x, (max_map_h - mt - mb) / span_y);
  const int map_w = static_cast<int>(std::ceil(span_x * scale));
  const int map_h = static_cast<int>(std::ceil(span_y * scale));
  const int x0 = ml + ((width - ml - mr) - map_w) / 2;  // left edge of the map area, centred
  const int panel = std::max(0, options.speed_panel_px);
  const int height = mt + map_h + mb + panel;
  cv::Mat img(height, width, CV_8UC3, kWhite);

  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(x0 + (x - min_x) * scale)),
                     static_cast<int>(std::lround(mt + (max_y - y) * scale)));
  };

  // Grid and ticks in metres.
  const double tick = nice_tick(std::max(span_x, span_y), 10);
  for (double gx = std::ceil(min_x / tick) * tick; gx <= max_x; gx += tick) {
    const cv::Point a = px(gx, min_y), b = px(gx, max_y);
    cv::line(img, a, b, kGrid, 1);
    const std::string label = fmt("%g", gx);
    text(img, label, {a.x - text_width(label, 0.42) / 2, a.y + 16}, 0.42, kAxis);
  }
  for (double gy = std::ceil(min_y / tick) * tick; gy <= max_y; gy += tick) {
    const cv::Point a = px(min_x, gy), b = px(max_x, gy);
    cv::line(img, a, b, kGrid, 1);
    const std::string label = fmt("%g", gy);
    text(img, label, {a.x - 8 - text_width(label, 0.42), a.y + 5}, 0.42, kAxis);
  }
  cv::rectangle(img, px(min_x, max_y), px(max_x, min_y), kAxis, 1);
  text(img, "x [m]", {x0 + map_w - 40, mt + map_h + 36}, 0.45, kAxis);
  text(img, "y [m]", {8, mt + 14}, 0.45, kAxis);

  // Centreline (red), path (green), cones on top.
  const int line_px = std::clamp(static_cast<int>(std::lround(0.15 * scale)), 2, 3);
  if (track.centreline.size() >= 2) {
    std::vector<cv::Point> pts;
    for (const auto& c : track.centreline) pts.push_back(px(c.x_m, c.y_m));
    cv::polylines(img, pts, track.has_lap, kRed, line_px, cv::LINE_AA);
  }
  if (summary.path.size() >= 2) {
    std::vector<cv::Point> pts;
    for (const auto& p : summary.path) pts.push_back(px(p.x_m, p.y_m));
    cv::polylines(img, pts, false, kGreen, line_px, cv::LINE_AA);
  }
  const int cone_px = std::max(3, static_cast<int>(std::lround(0.3 * scale)));
  std::vector<char> hit(track.cones.size(), 0);
  for (std::size_t i : summary.hit_cones)
    if (i < hit.size()) hit[i] = 1;
  for (std::size_t i = 0; i < track.cones.size(); ++i) {
    const Cone& c = track.cones[i];
    cv::Scalar col = kGrey;
    int r = cone_px;
    if (c.kind == ConeKind::left) col = kBlue;
    else if (c.kind == ConeKind::right) col = kYellow;
    else if (c.kind == ConeKind::orange) col = kOrange;
    else if (c.kind == ConeKind::big_orange) col = kOrange, r = cone_px + 2;
    const cv::Point p = px(c.x_m, c.y_m);
    cv::circle(img, p, r, col, cv::FILLED, cv::LINE_AA);
    cv::circle(img, p, r, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    if (hit[i]) cv::circle(img, p, r + 4, kRed, 2, cv::LINE_AA);
  }
  for (const auto& b : options.obstacles) {
    const cv::Point a = px(b.x_m - b.half_width_m, b.y_m + b.half_width_m);
    const cv::Point c = px(b.x_m + b.half_width_m, b.y_m - b.half_width_m);
    cv::rectangle(img, a, c, cv::Scalar(90, 90, 90), cv::FILLED);
    cv::rectangle(img, a, c, options.obstacle_hit ? kRed : cv::Scalar(20, 20, 20), options.obstacle_hit ? 2 : 1);
  }
  // Start: an arrow along the start yaw.
  {
    const cv::Point a = px(track.start.x_m, track.start.y_m);
    const double len_m = std::max(3.0, 24.0 / scale);
    const cv::Point b = px(track.start.x_m + len_m * std::cos(track.start.yaw_rad),
                           track.start.y_m + len_m * std::sin(track.start.yaw_rad));
    cv::arrowedLine(img, a, b, kText, 2, cv::LINE_AA, 0, 0.3);
    text(img, "start", {a.x + 6, a.y + 18}, 0.45);
  }

  // Legend: one row above the map, right-aligned.
  {
    struct Item {
      bool cone;
      cv::Scalar colour;
      const char* label;
    };
    const Item items[] = {{true, kBlue, "left cones"},
                          {true, kYellow, "right cones"},
                          {true, kOrange, "orange cones"},
                          {false, kRed, "true centreline"},
                          {false, kGreen, "kart path"}};
    int total = 0;
    for (const Item& it : items) total += 34 + text_width(it.label, 0.45) + 18;
    int x = std::max(ml, width - mr - total);
    const int y = mt - 14;
    for (const Item& it : items) {
      if (it.cone) {
        cv::circle(img, {x + 12, y - 4}, 5, it.colour, cv::FILLED, cv::LINE_AA);
        cv::circle(img, {x + 12, y - 4}, 5, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
      } else {
        cv::line(img, {x + 2, y - 4}, {x + 24, y - 4}, it.colour, 3, cv::LINE_AA);
      }
      text(img, it.label, {x + 30, y}, 0.45);
      x += 34 + text_width(it.label, 0.45) + 18;
    }
  }

  // Title.
  {
    std::string t1 = options.title.empty() ? track.name : options.title;
    t1 += fmt("   (%.1f m", track.length_m) + (track.has_lap ? ", closed)" : ", open: no lap)");
    text(img, t1, {ml, 28}, 0.7, kText, 2);
    std::string t2 = "laps " + std::to_string(summary.laps_completed);
    if (!summary.lap_times_s.empty()) {
      t2 += "  lap times [s]:";
      for (std::size_t i = 0; i < summary.lap_times_s.size() && i < 12; ++i) t2 += fmt(" %.2f", summary.lap_times_s[i]);
    }
    t2 += fmt("   avg %.2f m/s", summary.avg_speed_mps) + "   cone hits " + std::to_string(summary.cone_hits) +
          (summary.off_track ? "   OFF TRACK" : "") + fmt("   cross-track rms %.2f m", summary.cross_track_rms_m);
    text(img, t2, {ml, 56}, 0.5);
    if (options.limit_lap_s > 0) {
      std::string t3 = fmt("centreline limit %.2f s from standstill", options.limit_lap_s);
      if (track.has_lap) t3 += fmt(", %.2f s flying", options.limit_flying_lap_s);
      if (!summary.lap_times_s.empty()) {
        t3 += "   laps at";
        for (std::size_t i = 0; i < summary.lap_times_s.size() && i < 12; ++i) {
          const double limit = i == 0 ? options.limit_lap_s : options.limit_flying_lap_s;
          t3 += fmt(" %.0f%%", 100.0 * limit / summary.lap_times_s[i]);
        }
        t3 += " of it";
      }
      text(img, t3, {ml, 78}, 0.5);
    }
  }

  // Speed along the path.
  if (panel > 0) {
    const int top = mt + map_h + mb + 10;
    const int left = ml, right = width - mr, bottom = height - 40;
    const double dmax = summary.path.empty() ? 1.0 : std::max(1.0, summary.path.back().distance_m);
    double vmax = 1.0;
    for (const auto& p : summary.path) vmax = std::max(vmax, p.speed_mps);
    vmax = nice_tick(vmax * 1.1, 1) * std::ceil(vmax * 1.1 / nice_tick(vmax * 1.1, 1));
    auto ppx = [&](double d, double v) {
      return cv::Point(static_cast<int>(std::lround(left + d / dmax * (right - left))),
                       static_cast<int>(std::lround(bottom - v / vmax * (bottom - top))));
    };
    const double vt = nice_tick(vmax, 5);
    for (double v = 0.0; v <= vmax + 1e-9; v += vt) {
      cv::line(img, ppx(0, v), ppx(dmax, v), kGrid, 1);
      const std::string label = fmt("%g", v);
      text(img, label, {left - 8 - text_width(label, 0.42), ppx(0, v).y + 5}, 0.42, kAxis);
    }
    const double dt = nice_tick(dmax, 10);
    for (double d = 0.0; d <= dmax + 1e-9; d += dt) {
      cv::line(img, ppx(d, 0), ppx(d, vmax), kGrid, 1);
      const std::string label = fmt("%g", d);
      text(img, label, {ppx(d, 0).x - text_width(label, 0.42) / 2, bottom + 16}, 0.42, kAxis);
    }
    cv::rectangle(img, ppx(0, vmax), ppx(dmax, 0), kAxis, 1);
    // Lap boundaries.
    for (std::size_t i = 1; i < summary.path.size(); ++i) {
      if (summary.path[i].lap != summary.path[i - 1].lap) {
        const cv::Point a = ppx(summary.path[i].distance_m, 0), b = ppx(summary.path[i].distance_m, vmax);
        for (int y = b.y; y < a.y; y += 8) cv::line(img, {a.x, y}, {a.x, std::min(a.y, y + 4)}, kAxis, 1);
        text(img, "lap " + std::to_string(summary.path[i].lap), {a.x + 4, b.y + 14}, 0.42, kAxis);
      }
    }
    if (summary.path.size() >= 2) {
      std::vector<cv::Point> pts;
      for (const auto& p : summary.path) pts.push_back(ppx(p.distance_m, p.speed_mps));
      cv::polylines(img, pts, false, kGreen, 2, cv::LINE_AA);
    }
    text(img, "speed [m/s]", {left + 6, top + 16}, 0.45, kAxis);
    text(img, "distance driven [m]", {right - 150, bottom + 34}, 0.45, kAxis);
  }

  PlotImage out;
  out.width = img.cols;
  out.height = img.rows;
  out.bgr.assign(img.data, img.data + img.total() * img.elemSize());
  return out;
}

void write_lap_plot(const Track& track, const LapSummary& summary, const std::string& png_path,
                    const PlotOptions& options) {
  PlotImage image = render_lap_plot(track, summary, options);
  const cv::Mat mat(image.height, image.width, CV_8UC3, image.bgr.data());
  bool ok = false;
  try {
    ok = cv::imwrite(png_path, mat);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(png_path + ": cannot write the plot: " + e.what());
  }
  if (!ok) throw std::runtime_error(png_path + ": cannot write the plot");
}

}  // namespace kart::sim
