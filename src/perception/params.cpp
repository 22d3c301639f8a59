#include "kart/common/angles.hpp"
#include "kart/perception/params.hpp"

#include <cmath>
#include <sstream>

namespace kart::perception {
namespace {
}

const char* to_string(Mode mode) { return mode == Mode::paper ? "paper" : "fast"; }

int PerceptionParams::rows() const { return static_cast<int>(std::lround(grid.length_m / grid.resolution_m)); }
int PerceptionParams::cols() const { return static_cast<int>(std::lround(grid.width_m / grid.resolution_m)); }

void PerceptionParams::validate() const {
  using config::require_that;
  const std::string w = "perception";
  require_that(max_input_points >= 1000 && max_input_points <= 5000000, w, "max_input_points", "must be in [1000, 5e6]");
  require_that(min_points >= 3, w, "min_points", "must be at least 3");
  require_that(roi.z_min_m < roi.z_max_m, w, "roi.z_min_m/z_max_m", "z_min_m must be below z_max_m");
  require_that(roi.self_x_min_m <= roi.self_x_max_m && roi.self_y_half_m >= 0.0, w, "roi.self_*",
               "self box must have self_x_min_m <= self_x_max_m and self_y_half_m >= 0");
  require_that(ground.max_iterations >= 1 && ground.max_iterations <= 100000, w, "ground.max_iterations",
               "must be in [1, 100000]");
  require_that(ground.distance_threshold_m > 0.0 && ground.distance_threshold_m <= 0.5, w,
               "ground.distance_threshold_m", "must be in (0, 0.5] m");
  require_that(ground.axis_tolerance_rad > 0.0 && ground.axis_tolerance_rad < 0.7854, w, "ground.axis_tolerance_deg",
               "must be in (0, 45) deg");
  require_that(ground.min_inliers >= 3, w, "ground.min_inliers", "must be at least 3");
  require_that(ground.max_height_error_m > 0.0 && ground.max_height_error_m <= 2.0, w, "ground.max_height_error_m",
               "must be in (0, 2] m");
  require_that(ground.fast_sample_points >= 16 && ground.fast_sample_points <= 100000, w, "ground.fast_sample_points",
               "must be in [16, 100000]");
  require_that(ground.fast_iterations >= 0 && ground.fast_iterations <= 10000, w, "ground.fast_iterations",
               "must be in [0, 10000]");
  require_that(ground.fast_candidate_band_m > ground.distance_threshold_m && ground.fast_candidate_band_m <= 3.0, w,
               "ground.fast_candidate_band_m", "must exceed distance_threshold_m and be at most 3 m");
  require_that(ground.fast_refine_passes >= 0 && ground.fast_refine_passes <= 10, w, "ground.fast_refine_passes",
               "must be in [0, 10]");
  require_that(ground.find_mount_after_frames >= 0 && ground.find_mount_after_frames <= 1000, w,
               "ground.find_mount_after_frames", "must be in [0, 1000] (0: never)");
  require_that(ground.mount_tilt_report_rad > 0.0 && ground.mount_tilt_report_rad < 0.5, w,
               "ground.mount_tilt_report_deg", "must be in (0, 28) deg");
  require_that(ground.mount_tilt_frames >= 1 && ground.mount_tilt_frames <= 100000, w, "ground.mount_tilt_frames",
               "must be in [1, 100000]");
  require_that(isolation.base_m >= 0.0 && isolation.base_m <= 2.0, w, "isolation.base_m", "must be in [0, 2] m");
  require_that(isolation.both_within_m >= 0.0 && isolation.both_within_m <= 200.0, w, "isolation.both_within_m",
               "must be in [0, 200] m");
  require_that(isolation.per_m >= 0.0 && isolation.per_m <= 0.2, w, "isolation.per_m", "must be in [0, 0.2]");
  const auto& lg = ground.local;
  require_that(lg.sectors >= 1 && lg.sectors <= 360, w, "ground.local.sectors", "must be in [1, 360]");
  require_that(lg.zones >= 1 && lg.zones <= 50 && lg.sectors * lg.zones <= 65535, w, "ground.local.zones",
               "must be in [1, 50]");
  require_that(lg.zone_m >= 0.5 && lg.zone_m <= 100.0, w, "ground.local.zone_m", "must be in [0.5, 100] m");
  require_that(lg.band_m > 0.0 && lg.band_m <= 2.0, w, "ground.local.band_m", "must be in (0, 2] m");
  require_that(lg.max_step_m > 0.0 && lg.max_step_m <= lg.band_m, w, "ground.local.max_step_m",
               "must be in (0, band_m] m");
  require_that(lg.min_points >= 3 && lg.min_points <= 100000, w, "ground.local.min_points", "must be in [3, 100000]");
  require_that(lg.prior_width_m >= 0.0 && lg.prior_width_m <= 100.0, w, "ground.local.prior_width_m", "must be in [0, 100] m");
  require_that(lg.max_slope_change >= 0.0 && lg.max_slope_change <= 1.0, w, "ground.local.max_slope_change",
               "must be in [0, 1]");
  require_that(grid.resolution_m >= 0.01 && grid.resolution_m <= 2.0, w, "grid.resolution_m", "must be in [0.01, 2] m");
  require_that(grid.length_m >= 1.0 && grid.width_m >= 1.0, w, "grid.length_m/width_m", "must be at least 1 m");
  require_that(rows() >= 4 && cols() >= 4 && rows() <= 4000 && cols() <= 4000, w, "grid",
               "length_m / resolution_m and width_m / resolution_m must give 4..4000 cells");
  require_that(std::abs(rows() * grid.resolution_m - grid.length_m) < 1e-6 * grid.length_m + 1e-9 &&
                   std::abs(cols() * grid.resolution_m - grid.width_m) < 1e-6 * grid.width_m + 1e-9,
               w, "grid", "length_m and width_m must be whole multiples of resolution_m");
  require_that(grid.max_obstacle_height_m > ground.distance_threshold_m, w, "grid.max_obstacle_height_m",
               "must exceed ground.distance_threshold_m");
  require_that(blur.sigma_min_m > 0.0 && blur.sigma_min_m <= blur.sigma_max_m && blur.sigma_max_m <= 10.0, w,
               "blur.sigma_min_m/sigma_max_m", "need 0 < sigma_min_m <= sigma_max_m <= 10 m");
  require_that(blur.sigma_m >= blur.sigma_min_m && blur.sigma_m <= blur.sigma_max_m, w, "blur.sigma_m",
               "must lie in [sigma_min_m, sigma_max_m]");
  require_that(blur.cell_peak_cost > 0.0 && blur.cell_peak_cost <= 10000.0, w, "blur.cell_peak_cost",
               "must be in (0, 10000]");
  require_that(blur.cone_radius_m >= grid.resolution_m && blur.cone_radius_m <= 2.0, w, "blur.cone_radius_m",
               "must be in [resolution_m, 2] m");
  require_that(blur.width_gain > 0.0 && blur.width_gain < 0.5, w, "blur.width_gain",
               "must be in (0, 0.5): at sigma >= w/2 the valley between two walls disappears");
  require_that(blur.spacing_gain > 0.0 && blur.spacing_gain <= 2.0, w, "blur.spacing_gain", "must be in (0, 2]");
  require_that(blur.track_width_min_m > 0.0 && blur.track_width_min_m < blur.track_width_max_m, w,
               "blur.track_width_min_m/max_m", "need 0 < min < max");
  require_that(blur.cone_spacing_min_m > 0.0 && blur.cone_spacing_min_m < blur.cone_spacing_max_m, w,
               "blur.cone_spacing_min_m/max_m", "need 0 < min < max");
  require_that(blur.default_track_width_m >= blur.track_width_min_m &&
                   blur.default_track_width_m <= blur.track_width_max_m,
               w, "blur.default_track_width_m", "must lie in [track_width_min_m, track_width_max_m]");
  require_that(blur.default_cone_spacing_m >= blur.cone_spacing_min_m &&
                   blur.default_cone_spacing_m <= blur.cone_spacing_max_m,
               w, "blur.default_cone_spacing_m", "must lie in [cone_spacing_min_m, cone_spacing_max_m]");
  require_that(blur.window_m > 1.0, w, "blur.window_m", "must exceed 1 m");
  require_that(blur.smoothing > 0.0 && blur.smoothing <= 1.0, w, "blur.smoothing", "must be in (0, 1]");
  require_that(blur.max_cone_area_m2 > 0.0, w, "blur.max_cone_area_m2", "must be positive");
  require_that(blur.cone_merge_distance_m >= 0.0, w, "blur.cone_merge_distance_m", "must not be negative");
  require_that(blur.max_downsample >= 1 && blur.max_downsample <= 8, w, "blur.max_downsample", "must be in [1, 8]");
  require_that(blur.valley_cost >= 0.0 && blur.valley_cost <= 60.0, w, "blur.valley_cost", "must be in [0, 60]");
  require_that(blur.valley_gain > 0.0 && blur.valley_gain <= 1.0, w, "blur.valley_gain", "must be in (0, 1]");
  require_that(blur.link_spacing_gain > 1.0 && blur.link_spacing_gain <= 3.0, w, "blur.link_spacing_gain",
               "must be in (1, 3]: a link must reach the next cone but not the one after it");
  require_that(blur.link_width_fraction > 0.0 && blur.link_width_fraction < 1.0, w, "blur.link_width_fraction",
               "must be in (0, 1): a link must never reach across the track");
  require_that(blur.link_max_m > 0.0 && blur.link_max_m <= 10.0, w, "blur.link_max_m", "must be in (0, 10] m");
  require_that(blur.link_pair_max_m >= 0.0 && blur.link_pair_max_m <= 10.0, w, "blur.link_pair_max_m",
               "must be in [0, 10] m (0: off)");
  require_that(blur.link_pair_min_angle_deg >= 120.0 && blur.link_pair_min_angle_deg <= 180.0, w,
               "blur.link_pair_min_angle_deg", "must be in [120, 180] deg");
  require_that(memory.lowest_beam_deg < 0.0 && memory.lowest_beam_deg > -60.0, w, "memory.lowest_beam_deg",
               "must be in (-60, 0) degrees");
  require_that(memory.min_obstacle_height_m > ground.distance_threshold_m && memory.min_obstacle_height_m <= 2.0, w,
               "memory.min_obstacle_height_m", "must be above ground.distance_threshold_m and at most 2 m");
  require_that(memory.margin_m >= 0.0 && memory.margin_m <= 2.0, w, "memory.margin_m", "must be in [0, 2] m");
  require_that(memory.max_gap_revolutions >= 1 && memory.max_gap_revolutions <= 100, w,
               "memory.max_gap_revolutions", "must be in [1, 100]");
  require_that(memory.register_gate_m > 0.0 && memory.register_gate_m <= 2.0, w, "memory.register_gate_m",
               "must be in (0, 2] m");
  require_that(memory.register_iterations >= 1 && memory.register_iterations <= 20, w,
               "memory.register_iterations", "must be in [1, 20]");
  require_that(memory.register_min_matches >= 3 && memory.register_min_matches <= 10000, w,
               "memory.register_min_matches", "must be in [3, 10000]");
  require_that(memory.register_max_shift_m > 0.0 && memory.register_max_shift_m <= 3.0, w,
               "memory.register_max_shift_m", "must be in (0, 3] m");
  require_that(memory.register_max_turn_rad > 0.0 && memory.register_max_turn_rad <= 30.0 / kRadToDeg, w,
               "memory.register_max_turn_deg", "must be in (0, 30] deg");
  require_that(memory.keep_revolutions >= 0 && memory.keep_revolutions <= 100, w, "memory.keep_revolutions",
               "must be in [0, 100] (0: the blind zone only)");
  require_that(memory.confirm_revolutions >= 0 && memory.confirm_revolutions <= 100, w, "memory.confirm_revolutions",
               "must be in [0, 100] (0: no confirmation)");
  require_that(blur.link_cost > 0.0 && blur.link_cost <= 200.0, w, "blur.link_cost", "must be in (0, 200]");
}

PerceptionParams load_perception(config::Reader& r) {
  PerceptionParams p;
  std::string mode = to_string(p.mode);
  r.get("mode", mode);
  if (mode == "paper") p.mode = Mode::paper;
  else if (mode == "fast") p.mode = Mode::fast;
  else r.fail("mode", "must be 'paper' or 'fast', got '" + mode + "'");
  r.get("max_input_points", p.max_input_points);
  r.get("min_points", p.min_points);
  {
    config::Reader c = r.child("roi");
    c.get("z_min_m", p.roi.z_min_m);
    c.get("z_max_m", p.roi.z_max_m);
    c.get("self_x_min_m", p.roi.self_x_min_m);
    c.get("self_x_max_m", p.roi.self_x_max_m);
    c.get("self_y_half_m", p.roi.self_y_half_m);
    c.finish();
  }
  if (r.has("isolation")) {
    config::Reader c = r.child("isolation");
    c.get("enabled", p.isolation.enabled);
    c.get("base_m", p.isolation.base_m);
    c.get("per_m", p.isolation.per_m);
    c.get("both_within_m", p.isolation.both_within_m);
    c.finish();
  }
  {
    config::Reader c = r.child("ground");
    c.get("max_iterations", p.ground.max_iterations);
    c.get("distance_threshold_m", p.ground.distance_threshold_m);
    c.get_deg_as_rad("axis_tolerance_deg", p.ground.axis_tolerance_rad);
    c.get("min_inliers", p.ground.min_inliers);
    c.get("max_height_error_m", p.ground.max_height_error_m);
    c.get("fast_sample_points", p.ground.fast_sample_points);
    c.get("fast_iterations", p.ground.fast_iterations);
    c.get("fast_candidate_band_m", p.ground.fast_candidate_band_m);
    c.get("fast_refine_passes", p.ground.fast_refine_passes);
    c.get("find_mount_after_frames", p.ground.find_mount_after_frames);
    c.get_deg_as_rad("mount_tilt_report_deg", p.ground.mount_tilt_report_rad);
    c.get("mount_tilt_frames", p.ground.mount_tilt_frames);
    if (c.has("local")) {
      config::Reader l = c.child("local");
      auto& g = p.ground.local;
      l.get("enabled", g.enabled);
      l.get("sectors", g.sectors);
      l.get("zone_m", g.zone_m);
      l.get("zones", g.zones);
      l.get("band_m", g.band_m);
      l.get("max_step_m", g.max_step_m);
      l.get("min_points", g.min_points);
      l.get("prior_width_m", g.prior_width_m);
      l.get("max_slope_change", g.max_slope_change);
      l.finish();
    }
    c.finish();
  }
  {
    config::Reader c = r.child("grid");
    c.get("length_m", p.grid.length_m);
    c.get("width_m", p.grid.width_m);
    c.get("resolution_m", p.grid.resolution_m);
    c.get("max_obstacle_height_m", p.grid.max_obstacle_height_m);
    c.finish();
  }
  {
    config::Reader c = r.child("memory");
    c.get("enabled", p.memory.enabled);
    c.get("lowest_beam_deg", p.memory.lowest_beam_deg);
    c.get("min_obstacle_height_m", p.memory.min_obstacle_height_m);
    c.get("margin_m", p.memory.margin_m);
    c.get("max_gap_revolutions", p.memory.max_gap_revolutions);
    c.get("keep_revolutions", p.memory.keep_revolutions);
    c.get("confirm_revolutions", p.memory.confirm_revolutions);
    c.get("register_scan", p.memory.register_scan);
    c.get("register_gate_m", p.memory.register_gate_m);
    c.get("register_iterations", p.memory.register_iterations);
    c.get("register_min_matches", p.memory.register_min_matches);
    c.get("register_max_shift_m", p.memory.register_max_shift_m);
    c.get_deg_as_rad("register_max_turn_deg", p.memory.register_max_turn_rad);
    c.finish();
  }
  {
    config::Reader c = r.child("blur");
    c.get("sigma_m", p.blur.sigma_m);
    c.get("auto_tune", p.blur.auto_tune);
    c.get("cell_peak_cost", p.blur.cell_peak_cost);
    c.get("cone_normalize", p.blur.cone_normalize);
    c.get("cone_radius_m", p.blur.cone_radius_m);
    c.get("width_gain", p.blur.width_gain);
    c.get("spacing_gain", p.blur.spacing_gain);
    c.get("sigma_min_m", p.blur.sigma_min_m);
    c.get("sigma_max_m", p.blur.sigma_max_m);
    c.get("default_track_width_m", p.blur.default_track_width_m);
    c.get("default_cone_spacing_m", p.blur.default_cone_spacing_m);
    c.get("track_width_min_m", p.blur.track_width_min_m);
    c.get("track_width_max_m", p.blur.track_width_max_m);
    c.get("cone_spacing_min_m", p.blur.cone_spacing_min_m);
    c.get("cone_spacing_max_m", p.blur.cone_spacing_max_m);
    c.get("window_m", p.blur.window_m);
    c.get("smoothing", p.blur.smoothing);
    c.get("max_cone_area_m2", p.blur.max_cone_area_m2);
    c.get("cone_merge_distance_m", p.blur.cone_merge_distance_m);
    c.get("max_downsample", p.blur.max_downsample);
    c.get("valley_cost", p.blur.valley_cost);
    c.get("valley_gain", p.blur.valley_gain);
    c.get("link_cones", p.blur.link_cones);
    c.get("link_spacing_gain", p.blur.link_spacing_gain);
    c.get("link_width_fraction", p.blur.link_width_fraction);
    c.get("link_max_m", p.blur.link_max_m);
    c.get("link_pair_max_m", p.blur.link_pair_max_m);
    c.get("link_pair_min_angle_deg", p.blur.link_pair_min_angle_deg);
    c.get("link_cost", p.blur.link_cost);
    c.finish();
  }
  r.finish();
  p.validate();
  return p;
}

PerceptionParams load_perception_file(const std::string& path) {
  config::Reader root = config::Reader::from_file(path);
  config::Reader r = root.section("perception");
  PerceptionParams p = load_perception(r);
  root.finish();
  return p;
}

std::string describe(const PerceptionParams& p) {
  std::ostringstream o;
  o << "perception:\n"
    << "  mode: " << to_string(p.mode) << "\n"
    << "  additions in use: " << [&] {
         std::string used;
         for (auto a : {method::Addition::fast_ground, method::Addition::tuned_blur, method::Addition::cone_normalise,
                        method::Addition::cone_links, method::Addition::valley, method::Addition::blind_zone_memory})
           if (p.uses(a)) used += std::string(used.empty() ? "" : ", ") + method::name(a);
         return used.empty() ? std::string("none (the paper's pipeline)") : used;
       }() << "\n"
    << "  max_input_points: " << p.max_input_points << "\n"
    << "  min_points: " << p.min_points << "\n"
    << "  roi: {z_min_m: " << p.roi.z_min_m << ", z_max_m: " << p.roi.z_max_m << ", self_x_min_m: " << p.roi.self_x_min_m
    << ", self_x_max_m: " << p.roi.self_x_max_m << ", self_y_half_m: " << p.roi.self_y_half_m << "}\n"
    << "  isolation: {enabled: " << (p.isolation.enabled ? "true" : "false") << ", base_m: " << p.isolation.base_m
    << ", per_m: " << p.isolation.per_m << ", both_within_m: " << p.isolation.both_within_m << "}\n"
    << "  ground: {max_iterations: " << p.ground.max_iterations
    << ", distance_threshold_m: " << p.ground.distance_threshold_m
    << ", axis_tolerance_deg: " << p.ground.axis_tolerance_rad * kRadToDeg << ", min_inliers: " << p.ground.min_inliers
    << ", max_height_error_m: " << p.ground.max_height_error_m
    << ", fast_sample_points: " << p.ground.fast_sample_points << ", fast_iterations: " << p.ground.fast_iterations
    << ", fast_candidate_band_m: " << p.ground.fast_candidate_band_m
    << ", fast_refine_passes: " << p.ground.fast_refine_passes
    << ", find_mount_after_frames: " << p.ground.find_mount_after_frames
    << ", mount_tilt_report_deg: " << p.ground.mount_tilt_report_rad * kRadToDeg
    << ", mount_tilt_frames: " << p.ground.mount_tilt_frames << ", local: {enabled: "
    << (p.ground.local.enabled ? "true" : "false") << ", sectors: " << p.ground.local.sectors
    << ", zone_m: " << p.ground.local.zone_m << ", zones: " << p.ground.local.zones
    << ", band_m: " << p.ground.local.band_m << ", max_step_m: " << p.ground.local.max_step_m << ", min_points: " << p.ground.local.min_points
    << ", prior_width_m: " << p.ground.local.prior_width_m << ", max_slope_change: " << p.ground.local.max_slope_change
    << "}}\n"
    << "  grid: {length_m: " << p.grid.length_m << ", width_m: " << p.grid.width_m
    << ", resolution_m: " << p.grid.resolution_m << ", max_obstacle_height_m: " << p.grid.max_obstacle_height_m << "}\n"
    << "  blur: {sigma_m: " << p.blur.sigma_m << ", auto_tune: " << (p.blur.auto_tune ? "true" : "false")
    << ", cell_peak_cost: " << p.blur.cell_peak_cost << ", cone_normalize: " << (p.blur.cone_normalize ? "true" : "false")
    << ", cone_radius_m: " << p.blur.cone_radius_m << ", width_gain: " << p.blur.width_gain
    << ", spacing_gain: " << p.blur.spacing_gain << ", sigma_min_m: " << p.blur.sigma_min_m
    << ", sigma_max_m: " << p.blur.sigma_max_m << ", default_track_width_m: " << p.blur.default_track_width_m
    << ", default_cone_spacing_m: " << p.blur.default_cone_spacing_m
    << ", track_width_min_m: " << p.blur.track_width_min_m << ", track_width_max_m: " << p.blur.track_width_max_m
    << ", cone_spacing_min_m: " << p.blur.cone_spacing_min_m << ", cone_spacing_max_m: " << p.blur.cone_spacing_max_m
    << ", window_m: " << p.blur.window_m << ", smoothing: " << p.blur.smoothing
    << ", max_cone_area_m2: " << p.blur.max_cone_area_m2 << ", cone_merge_distance_m: " << p.blur.cone_merge_distance_m
    << ", max_downsample: " << p.blur.max_downsample << ", valley_cost: " << p.blur.valley_cost
    << ", valley_gain: " << p.blur.valley_gain << ", link_cones: " << (p.blur.link_cones ? "true" : "false")
    << ", link_spacing_gain: " << p.blur.link_spacing_gain << ", link_width_fraction: " << p.blur.link_width_fraction
    << ", link_max_m: " << p.blur.link_max_m << ", link_pair_max_m: " << p.blur.link_pair_max_m
    << ", link_pair_min_angle_deg: " << p.blur.link_pair_min_angle_deg << ", link_cost: " << p.blur.link_cost << "}\n"
    << "  memory: {enabled: " << (p.memory.enabled ? "true" : "false")
    << ", lowest_beam_deg: " << p.memory.lowest_beam_deg << ", min_obstacle_height_m: " << p.memory.min_obstacle_height_m
    << ", margin_m: " << p.memory.margin_m << ", max_gap_revolutions: " << p.memory.max_gap_revolutions
    << ", keep_revolutions: " << p.memory.keep_revolutions << ", confirm_revolutions: " << p.memory.confirm_revolutions
    << ", register_scan: " << (p.memory.register_scan ? "true" : "false")
    << ", register_gate_m: " << p.memory.register_gate_m << ", register_iterations: " << p.memory.register_iterations
    << ", register_min_matches: " << p.memory.register_min_matches
    << ", register_max_shift_m: " << p.memory.register_max_shift_m
    << ", register_max_turn_deg: " << p.memory.register_max_turn_rad * kRadToDeg << "}\n";
  return o.str();
}

}  // namespace kart::perception
