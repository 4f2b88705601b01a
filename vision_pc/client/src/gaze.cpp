#include "panohead/vision/gaze.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace panohead::vision {

BaseGaze rig_to_base_gaze(const geometry::Rig& rig, const perception::JointSample& head, double azimuth_rad,
                          double elevation_rad, double depth_m) {
  const double dz_m = depth_m * std::tan(elevation_rad);
  const Eigen::Vector3d p_rig = rig.f2() + Eigen::Vector3d(depth_m * std::cos(azimuth_rad), depth_m * std::sin(azimuth_rad), dz_m);
  const Eigen::Vector3d p_b = perception::head_rotation(head) * (rig.mounting.rotation() * p_rig + rig.mounting.translation_m);
  BaseGaze g;
  g.azimuth_rad = std::atan2(p_b.y(), p_b.x());
  g.elevation_rad = std::atan2(p_b.z(), std::hypot(p_b.x(), p_b.y()));
  g.disparity_rad = std::clamp(elevation_rad - std::atan2(dz_m - rig.d_v_m, depth_m), 0.0, std::numbers::pi);
  return g;
}

}  // namespace panohead::vision
