// The plain PCL ground segmentation of the paper: SACSegmentation with a plane perpendicular to +z_base.
// The only file that includes PCL's segmentation headers.
#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>

#include "stages.hpp"

namespace kart::perception::detail {

struct PclGround::Impl {
  GroundParams params;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
};

PclGround::PclGround(const GroundParams& params) : impl_(std::make_unique<Impl>()) {
  impl_->params = params;
  // PCL prints "no solution found" to the console on every frame without ground; the pipeline logs that itself
  // at a limited rate.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  auto& seg = impl_->seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setAxis(Eigen::Vector3f::UnitZ());
  seg.setEpsAngle(params.axis_tolerance_rad);
  seg.setDistanceThreshold(params.distance_threshold_m);
  seg.setMaxIterations(params.max_iterations);
}

PclGround::~PclGround() = default;
PclGround::PclGround(PclGround&&) noexcept = default;
PclGround& PclGround::operator=(PclGround&&) noexcept = default;

GroundFit PclGround::fit(const Eigen::Vector3f* points, std::size_t count, std::vector<std::uint8_t>& inlier_mask) {
  GroundFit result;
  inlier_mask.assign(count, 0);
  if (count < 3) return result;
  auto& cloud = *impl_->cloud;
  cloud.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    cloud[i].x = points[i].x();
    cloud[i].y = points[i].y();
    cloud[i].z = points[i].z();
  }
  cloud.width = static_cast<std::uint32_t>(count);
  cloud.height = 1;
  cloud.is_dense = true;
  impl_->inliers.indices.clear();
  impl_->coefficients.values.clear();
  impl_->seg.setInputCloud(impl_->cloud);
  impl_->seg.segment(impl_->inliers, impl_->coefficients);
  const auto& c = impl_->coefficients.values;
  if (c.size() != 4) return result;
  Eigen::Vector4f plane(c[0], c[1], c[2], c[3]);
  const float norm = plane.head<3>().norm();
  if (!(norm > 1e-6f) || !plane.allFinite()) return result;
  plane /= norm;
  if (plane.z() < 0.f) plane = -plane;
  if (plane.z() < std::cos(impl_->params.axis_tolerance_rad)) return result;
  for (int idx : impl_->inliers.indices) {
    if (idx >= 0 && static_cast<std::size_t>(idx) < count) inlier_mask[static_cast<std::size_t>(idx)] = 1;
  }
  result.inliers = impl_->inliers.indices.size();
  if (result.inliers < static_cast<std::size_t>(impl_->params.min_inliers)) {
    std::fill(inlier_mask.begin(), inlier_mask.end(), 0);
    return result;
  }
  result.found = true;
  result.plane = plane;
  return result;
}

}  // namespace kart::perception::detail
