// `kart perceive INPUT --costmap-png OUT.png`: the perception pipeline offline on one cloud, writing the cost grid
// as an image (forward up, like the paper's blurred-costmap figure). INPUT is a .pcd or a `kart decode` CSV
// (lidar frame), or, when the lidar module is built, a VLP-16 .pcap or raw payload file.
#include <cstdio>
#include <filesystem>
#include <string>

#include "command.hpp"
#include "kart/common/log.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/perception/cloud_io.hpp"
#include "kart/perception/costmap_image.hpp"
#include "kart/perception/pipeline.hpp"
#if KART_HAVE_LIDAR
#include "capture.hpp"
#endif

namespace {

using kart::cli::UsageError;
namespace kp = kart::perception;

struct PerceiveOptions {
  std::string input;
  std::string png;
  std::string obstacles;
  std::string config;
  std::string vehicle;
  std::string mode;
  int revolution = -1;
  int scale = 1;
  bool mark_lidar = false;
};

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}


int run(const PerceiveOptions& o) {
  kp::PerceptionParams params;
  if (!o.config.empty()) params = kp::load_perception_file(o.config);
  if (o.mode == "paper") params.mode = kp::Mode::paper;
  else if (o.mode == "fast") params.mode = kp::Mode::fast;
  else if (!o.mode.empty()) throw UsageError("--mode must be 'paper' or 'fast', got '" + o.mode + "'");
  kart::VehicleParams vehicle;
  if (!o.vehicle.empty()) vehicle = kart::load_vehicle_file(o.vehicle);
  if (!std::filesystem::exists(o.input)) throw UsageError(o.input + ": no such file");

  kp::Pipeline pipe(params, vehicle.T_base_lidar);
  kart::CostGrid grid;
  kp::FrameStats stats;
  std::size_t clouds = 0, points = 0;
  const std::string ext = extension_of(o.input);
  try {
    if (ext == ".pcd" || ext == ".csv") {
      const kart::PointCloud cloud = ext == ".pcd" ? kp::read_pcd(o.input) : kp::read_decoded_csv(o.input, o.revolution);
      pipe.process(cloud, grid, stats);
      clouds = 1;
      points = cloud.points.size();
    } else {
#if KART_HAVE_LIDAR
      // Revolutions before the chosen one are processed too, so that the ground seed and the blur estimates
      // are those the running pipeline would have.
      const int want = o.revolution < 0 ? 0 : o.revolution;
      int index = 0;
      kart::cli::for_each_revolution(o.input, kart::lidar::LidarParams{}, [&](const kart::PointCloud& cloud) {
        pipe.process(cloud, grid, stats);
        ++clouds;
        points = cloud.points.size();
        return index++ < want;
      });
      if (clouds == 0 || index <= want)
        throw UsageError(o.input + ": fewer than " + std::to_string(want + 1) + " complete revolutions in the capture");
#else
      throw UsageError(o.input + ": .pcap and raw VLP-16 input need the lidar module: this kart was built without "
                       "the lidar module (use a .pcd or a `kart decode` .csv)");
#endif
    }
  } catch (const kp::CloudFileError& e) {
    throw UsageError(e.what());
  }
  if (!o.obstacles.empty()) {
    // The points perception called obstacles, in base, with their height above the ground it found.
    std::FILE* f = std::fopen(o.obstacles.c_str(), "w");
    if (!f) throw UsageError(o.obstacles + ": cannot write");
    std::fprintf(f, "x_m,y_m,z_m,intensity,ring\n");
    for (const auto& q : pipe.non_ground_base().points)
      std::fprintf(f, "%.3f,%.3f,%.3f,%.0f,%u\n", q.x, q.y, q.z, static_cast<double>(q.intensity),
                   static_cast<unsigned>(q.ring));
    const bool ok = std::fclose(f) == 0;
    if (!ok) throw UsageError(o.obstacles + ": write failed");
  }
  try {
    kp::write_costmap_image(grid, o.png, kp::ImageOptions{o.scale, o.mark_lidar});
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  const char* quality = grid.quality == kart::GridQuality::ok ? "ok"
                        : grid.quality == kart::GridQuality::degraded ? "degraded" : "empty";
  std::printf("perceive: mode %s, %zu cloud(s), last %zu points: %zu valid, %zu in region, %zu ground, %zu obstacle\n",
              kp::to_string(params.mode), clouds, points, stats.valid_points, stats.cropped_points, stats.ground_points,
              stats.obstacle_points);
  std::printf("perceive: plane %s, lidar %.3f m above it, tilt %.2f deg; blur sigma along %.2f m across %.2f m "
              "(track %.2f m, cones %.2f m apart)\n",
              stats.plane_found ? "found" : "NOT found", stats.lidar_height_m, stats.plane_tilt_rad * 57.29577951308232,
              stats.sigma_along_m, stats.sigma_across_m, stats.track_width_m, stats.cone_spacing_m);
  std::printf("perceive: times crop %.3f ground %.3f flatten %.3f blur %.3f total %.3f ms\n", stats.crop_ns * 1e-6,
              stats.ground_ns * 1e-6, stats.flatten_ns * 1e-6, stats.blur_ns * 1e-6, stats.total_ns * 1e-6);
  std::printf("perceive: grid %d x %d at %.3f m, quality %s%s%s -> %s\n", grid.rows, grid.cols, grid.resolution_m,
              quality, *stats.reason ? ": " : "", stats.reason, o.png.c_str());
  return grid.quality == kart::GridQuality::empty ? 3 : 0;
}

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "perceive", "run perception offline on a cloud and write the cost grid as an image",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<PerceiveOptions>();
      sub.add_option("input", o->input, "cloud: .pcd or `kart decode` .csv (lidar frame), or .pcap / raw VLP-16 payloads")
          ->required();
      sub.add_option("--costmap-png", o->png, "output image (forward up, white = high cost)")->required();
      sub.add_option("--obstacles", o->obstacles, "also write the obstacle points (base frame) as CSV");
      sub.add_option("--config", o->config, "perception parameters (a file with a `perception:` map); default: built in");
      sub.add_option("--vehicle", o->vehicle, "vehicle parameters for T_base_lidar (a `vehicle:` map); default: built in");
      sub.add_option("--mode", o->mode, "paper or fast (overrides the config)");
      sub.add_option("--revolution", o->revolution,
                     "CSV: revolution number to use; capture: index of the complete revolution (default: the first)");
      sub.add_option("--scale", o->scale, "pixels per cell (1..16)")->capture_default_str();
      sub.add_flag("--mark-lidar", o->mark_lidar, "colour image with the LiDAR's cell in red");
      return [o] { return run(*o); };
    }});

}  // namespace
