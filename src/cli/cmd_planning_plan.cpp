// `kart plan COSTMAP.png`: the expansion planner offline on a grid image. The image is 8-bit grayscale,
// cost = round(pixel * 100 / 255); the kart sits at row H/2, column W/2 (integer division) and forward is up
// (the row index decreases). Prints {"goal":{...},"path":[...]} on one line, in image rows and columns.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "kart/common/types.hpp"
#include "kart/planning/expansion_planner.hpp"

namespace {

using kart::cli::UsageError;
using kart::planning::Cell;

struct PlanOptions {
  std::string image_path;
  std::string check_width_text;
  std::string max_expansions_text;
  std::string resolution_text = "0.1";
  int check_width = 0;
  int max_expansions = 0;
  double resolution_m = 0.1;
  std::string draw_path;
  std::string tie_rule = "lower_neighbourhood";
};

kart::CostGrid grid_from_image(const cv::Mat& img, double resolution_m) {
  kart::CostGrid g;
  g.rows = img.rows;
  g.cols = img.cols;
  g.resolution_m = resolution_m;
  // The image's forward is up: the kart's cell (H/2, W/2) is at the base origin for the metric read-out.
  g.origin_x_m = -(img.rows / 2 + 0.5) * resolution_m;
  g.origin_y_m = (img.cols / 2 + 0.5) * resolution_m;
  g.quality = kart::GridQuality::ok;
  g.cost.resize(static_cast<std::size_t>(img.rows) * img.cols);
  for (int r = 0; r < img.rows; ++r) {
    const unsigned char* row = img.ptr<unsigned char>(r);
    for (int c = 0; c < img.cols; ++c) {
      g.cost[static_cast<std::size_t>(r) * img.cols + c] =
          static_cast<std::int8_t>(std::lround(row[c] * 100.0 / 255.0));
    }
  }
  return g;
}

void draw(const cv::Mat& gray, const kart::planning::ExpansionPath& path, int check_width, const std::string& out) {
  // Like the paper's expansion figure: each row's window shaded, the path's cells green, start blue, goal red.
  // Drawn at 8 pixels per cell so single cells stay visible.
  constexpr int kScale = 8;
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  cv::Mat big;
  cv::resize(bgr, big, cv::Size(), kScale, kScale, cv::INTER_NEAREST);
  const int half = check_width / 2;
  cv::Mat overlay = big.clone();
  for (std::size_t i = 1; i < path.cells.size(); ++i) {
    const Cell& prev = path.cells[i - 1];
    const int row = path.cells[i].row;
    const int c0 = std::max(0, prev.col - half), c1 = std::min(gray.cols - 1, prev.col + half);
    cv::rectangle(overlay, cv::Point(c0 * kScale, row * kScale), cv::Point((c1 + 1) * kScale - 1, (row + 1) * kScale - 1),
                  cv::Scalar(255, 200, 0), cv::FILLED);
  }
  cv::addWeighted(overlay, 0.35, big, 0.65, 0.0, big);
  auto fill = [&](const Cell& c, const cv::Scalar& colour) {
    cv::rectangle(big, cv::Point(c.col * kScale, c.row * kScale),
                  cv::Point((c.col + 1) * kScale - 1, (c.row + 1) * kScale - 1), colour, cv::FILLED);
  };
  for (std::size_t i = 1; i + 1 < path.cells.size(); ++i) fill(path.cells[i], cv::Scalar(0, 200, 0));
  fill(path.cells.front(), cv::Scalar(255, 0, 0));
  fill(path.goal, cv::Scalar(0, 0, 255));
  bool ok = false;
  try {
    ok = cv::imwrite(out, big);
  } catch (const cv::Exception& e) {
    throw UsageError("--draw " + out + ": cannot write the image (" + e.what() + ")");
  }
  if (!ok) throw UsageError("--draw " + out + ": cannot write the image (unknown extension or unwritable path)");
}

/// Strict number parsing: the whole text must be the number (so "12abc" or "" is an error naming the option).
int parse_int(const std::string& text, const char* option) {
  int value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end)
    throw UsageError(std::string(option) + ": '" + text + "' is not an integer");
  return value;
}

double parse_double(const std::string& text, const char* option) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size()) throw UsageError(std::string(option) + ": '" + text + "' is not a number");
  return value;
}

int run_plan(PlanOptions o) {
  o.check_width = parse_int(o.check_width_text, "--check-width");
  o.max_expansions = parse_int(o.max_expansions_text, "--max-expansions");
  o.resolution_m = parse_double(o.resolution_text, "--resolution");
  if (o.check_width < 1) throw UsageError("--check-width must be at least 1 cell, got " + std::to_string(o.check_width));
  if (o.max_expansions < 1)
    throw UsageError("--max-expansions must be at least 1, got " + std::to_string(o.max_expansions));
  if (!std::isfinite(o.resolution_m) || o.resolution_m <= 0.0)
    throw UsageError("--resolution must be a positive number of metres");
  kart::planning::ExpansionParams params;
  if (o.tie_rule == "lower_neighbourhood") params.tie_rule = kart::planning::TieRule::lower_neighbourhood;
  else if (o.tie_rule == "previous_step") params.tie_rule = kart::planning::TieRule::previous_step;
  else if (o.tie_rule == "start_column") params.tie_rule = kart::planning::TieRule::start_column;
  else throw UsageError("--tie-rule must be lower_neighbourhood, previous_step or start_column");
  params.check_width_cells = o.check_width;
  params.max_expansions = o.max_expansions;
  try {
    params.validate();
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }

  if (!std::filesystem::is_regular_file(o.image_path)) throw UsageError(o.image_path + ": no such file");
  cv::Mat img;
  try {
    img = cv::imread(o.image_path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw UsageError(o.image_path + ": cannot read the image (" + e.what() + ")");
  }
  if (img.empty()) throw UsageError(o.image_path + ": not a readable image");
  if (img.type() != CV_8UC1)
    throw UsageError(o.image_path + ": must be 8-bit grayscale, got " + std::to_string(img.channels()) +
                     " channel(s) of " + std::to_string(8 * img.elemSize1()) + " bits");
  const int rows_ahead = img.rows / 2;  // rows 0 .. H/2 - 1 lie above the kart
  if (o.max_expansions > rows_ahead)
    throw UsageError("--max-expansions " + std::to_string(o.max_expansions) + " needs more rows than the " +
                     std::to_string(rows_ahead) + " above the kart in a " + std::to_string(img.rows) + "-row image");

  const kart::CostGrid grid = grid_from_image(img, o.resolution_m);
  kart::planning::ExpansionPath path;
  path.reserve(params.max_expansions);
  kart::planning::expansion_plan(grid, Cell{img.rows / 2, img.cols / 2}, -1, params, path);

  nlohmann::ordered_json out = {{"goal", {{"row", path.goal.row}, {"col", path.goal.col}}},
                                {"path", nlohmann::ordered_json::array()}};
  for (const Cell& c : path.cells) out["path"].push_back(nlohmann::ordered_json{{"row", c.row}, {"col", c.col}});
  std::printf("%s\n", out.dump().c_str());
  // Metric read-out on stderr so stdout stays exactly the JSON.
  std::fprintf(stderr, "goal %.2f m ahead, %.2f m to the %s (resolution %.3f m)\n",
               (img.rows / 2 - path.goal.row) * o.resolution_m, std::abs(path.goal.col - img.cols / 2) * o.resolution_m,
               path.goal.col >= img.cols / 2 ? "right" : "left", o.resolution_m);
  if (!o.draw_path.empty()) draw(img, path, params.check_width_cells, o.draw_path);
  return 0;
}

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "plan", "run the planner offline on a cost-grid image", [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<PlanOptions>();
      sub.add_option("costmap", o->image_path, "8-bit grayscale PNG: cost = round(pixel * 100 / 255)")->required();
      sub.add_option("--check-width", o->check_width_text, "window width in cells")->required();
      sub.add_option("--max-expansions", o->max_expansions_text, "rows to expand forward (up)")->required();
      sub.add_option("--resolution", o->resolution_text, "metres per cell (for the metric read-out)")
          ->capture_default_str();
      sub.add_option("--draw", o->draw_path, "draw the windows and the path on the image into this PNG");
      sub.add_option("--tie-rule", o->tie_rule, "lower_neighbourhood, previous_step or start_column")
          ->capture_default_str();
      return [o]() { return run_plan(*o); };
    }});

}  // namespace
