#include <algorithm>
#include <cmath>

#include "panohead/neck/gaze.hpp"
#include "panohead/neck/limits.hpp"

namespace panohead::neck {

std::string validate(const JointRange& r) {
  for (int j = 0; j < kJoints; ++j) {
    const std::string name = joint_name(j);
    if (!(std::isfinite(r.min_rad[j]) && std::isfinite(r.max_rad[j]) && r.min_rad[j] < r.max_rad[j]))
      return name + ": range must be finite with min < max";
    if (!(std::isfinite(r.soft_margin_rad[j]) && r.soft_margin_rad[j] >= 0.0))
      return name + ": soft margin must be finite and >= 0";
    if (r.soft_min(j) >= r.soft_max(j)) return name + ": soft margins leave no range";
  }
  if (!(std::isfinite(r.hard_limit_tolerance_rad) && r.hard_limit_tolerance_rad >= 0.0))
    return "hard limit tolerance must be finite and >= 0";
  return {};
}

TargetCheck check_joint_target(const JointRange& r, const Vec3& target_rad, Vec3& clamped, bool& clamped_any) {
  if (!all_finite(target_rad)) return TargetCheck::not_finite;
  for (int j = 0; j < kJoints; ++j) {
    if (target_rad[j] < r.min_rad[j] || target_rad[j] > r.max_rad[j]) return TargetCheck::out_of_range;
  }
  clamped = clamp_to_soft(r, target_rad);
  clamped_any = clamped != target_rad;
  return TargetCheck::ok;
}

Vec3 clamp_to_soft(const JointRange& r, const Vec3& q) {
  Vec3 out{};
  for (int j = 0; j < kJoints; ++j) out[j] = std::clamp(q[j], r.soft_min(j), r.soft_max(j));
  return out;
}

int past_hard_limit(const JointRange& r, const Vec3& measured_rad) {
  for (int j = 0; j < kJoints; ++j) {
    if (!std::isfinite(measured_rad[j]) || measured_rad[j] < r.min_rad[j] - r.hard_limit_tolerance_rad ||
        measured_rad[j] > r.max_rad[j] + r.hard_limit_tolerance_rad)
      return j;
  }
  return -1;
}

std::string validate(const GazeConfig& g) {
  if (!(std::isfinite(g.k_roll) && std::fabs(g.k_roll) <= 1.0)) return "k_roll must be finite within [-1, 1]";
  if (!(std::isfinite(g.disparity_far) && std::isfinite(g.disparity_near) && g.disparity_far >= 0.0 &&
        g.disparity_near > g.disparity_far))
    return "disparity thresholds must be finite with 0 <= disparity_far < disparity_near";
  return {};
}

bool gaze_input_valid(double azimuth_rad, double elevation_rad, double disparity) {
  return std::isfinite(azimuth_rad) && std::isfinite(elevation_rad) && std::isfinite(disparity) &&
         std::fabs(azimuth_rad) <= kPi && std::fabs(elevation_rad) <= kPi / 2.0 && disparity >= 0.0;
}

double nearness(const GazeConfig& g, double disparity) {
  return std::clamp((disparity - g.disparity_far) / (g.disparity_near - g.disparity_far), 0.0, 1.0);
}

Vec3 gaze_to_joints(const GazeConfig& g, double azimuth_rad, double elevation_rad, double disparity) {
  return {azimuth_rad, elevation_rad, g.k_roll * elevation_rad * nearness(g, disparity)};
}

}  // namespace panohead::neck
