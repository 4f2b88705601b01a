#pragma once
// Joint ranges, soft limits and command validation (SPEC §1, §4).
//
// Hard range: the mechanical stops of pitch (±40°) and roll (±30°) and the controller-enforced yaw
// range (±90°). Soft limits: the hard range shrunk by soft_margin on each side; every target is
// clamped into them. A request outside the hard range (or NaN/Inf) is rejected whole: nothing
// changes. A measured position past the hard range by more than the tolerance is a FAULT.
#include <string>

#include "panohead/neck/types.hpp"

namespace panohead::neck {

struct JointRange {
  Vec3 min_rad{deg_to_rad(-90.0), deg_to_rad(-40.0), deg_to_rad(-30.0)};
  Vec3 max_rad{deg_to_rad(90.0), deg_to_rad(40.0), deg_to_rad(30.0)};
  Vec3 soft_margin_rad{deg_to_rad(2.0), deg_to_rad(2.0), deg_to_rad(2.0)};
  double hard_limit_tolerance_rad = deg_to_rad(0.5);  // measured overtravel tolerated before FAULT

  double soft_min(int j) const { return min_rad[j] + soft_margin_rad[j]; }
  double soft_max(int j) const { return max_rad[j] - soft_margin_rad[j]; }
};

// Returns "" or the first problem (min ≥ max, margins negative or leaving no range, non-finite).
std::string validate(const JointRange& r);

enum class TargetCheck : unsigned char { ok, not_finite, out_of_range };

// Checks a joint target (yaw, pitch, roll): finite and inside the hard range. `clamped` receives
// the target clamped into the soft limits; `clamped_any` whether clamping changed anything.
TargetCheck check_joint_target(const JointRange& r, const Vec3& target_rad, Vec3& clamped, bool& clamped_any);

// Clamps into the soft limits.
Vec3 clamp_to_soft(const JointRange& r, const Vec3& q);

// Index of the first joint past its hard range by more than the tolerance, or −1.
int past_hard_limit(const JointRange& r, const Vec3& measured_rad);

}  // namespace panohead::neck
