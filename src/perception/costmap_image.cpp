#include "kart/perception/costmap_image.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <stdexcept>

namespace kart::perception {

void write_costmap_image(const CostGrid& grid, const std::string& path, const ImageOptions& options) {
  if (grid.rows <= 0 || grid.cols <= 0 || grid.cost.size() != static_cast<std::size_t>(grid.rows) * grid.cols)
    throw std::runtime_error("cost grid is malformed (" + std::to_string(grid.rows) + " x " +
                             std::to_string(grid.cols) + ", " + std::to_string(grid.cost.size()) + " cells)");
  const int scale = options.scale;
  if (scale < 1 || scale > 16) throw std::runtime_error("image scale must be 1..16");
  cv::Mat img(grid.rows, grid.cols, options.mark_lidar ? CV_8UC3 : CV_8UC1);
  for (int r = 0; r < grid.rows; ++r) {
    const int row = grid.rows - 1 - r;  // forward up
    for (int c = 0; c < grid.cols; ++c) {
      const int v = grid.at(row, c);
      const auto g = static_cast<std::uint8_t>(v < 0 ? 255 : (std::min(v, 100) * 255 + 50) / 100);
      if (!options.mark_lidar) img.at<std::uint8_t>(r, c) = g;
      else img.at<cv::Vec3b>(r, c) = v < 0 ? cv::Vec3b(96, 32, 0) : cv::Vec3b(g, g, g);  // BGR
    }
  }
  cv::Mat out = img;
  if (scale > 1) cv::resize(img, out, cv::Size(grid.cols * scale, grid.rows * scale), 0, 0, cv::INTER_NEAREST);
  if (options.mark_lidar) {
    const int lr = grid.rows - 1 - grid.rows / 2, lc = grid.cols / 2;
    cv::circle(out, cv::Point(lc * scale + scale / 2, lr * scale + scale / 2), std::max(1, scale), cv::Scalar(0, 0, 255),
               cv::FILLED);
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, out);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write the image: " + e.what());
  }
  if (!ok) throw std::runtime_error(path + ": cannot write the image (unknown extension or unwritable path)");
}

}  // namespace kart::perception
