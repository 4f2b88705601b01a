#pragma once
// Gaze mapping (SPEC §1, paper Fig. 13, docs/frames.md): a target at azimuth α and elevation β in
// the base frame is looked at with
//   yaw = α,  pitch = β,  roll = k_roll · β · nearness(disp),
//   nearness(disp) = clamp((disp − disp_far) / (disp_near − disp_far), 0, 1)
// so a far target (disp ≤ disp_far) gives no roll and a near one (disp ≥ disp_near) the full
// k_roll · β head tilt. Disparity is in the unit the gaze request carries (see the DDS IDL);
// the thresholds in config are in that unit. The result is then clamped to the soft limits by
// the caller.
#include <string>

#include "panohead/neck/types.hpp"

namespace panohead::neck {

struct GazeConfig {
  double k_roll = 0.3;          // [-1, 1]
  double disparity_far = 0.0;   // nearness 0 at or below
  double disparity_near = 0.2;  // nearness 1 at or above; > disparity_far
};

std::string validate(const GazeConfig& g);

// Valid gaze input: α ∈ [−π, π], β ∈ [−π/2, π/2], disparity finite and ≥ 0.
bool gaze_input_valid(double azimuth_rad, double elevation_rad, double disparity);

double nearness(const GazeConfig& g, double disparity);

// Joint target (yaw, pitch, roll), before soft-limit clamping.
Vec3 gaze_to_joints(const GazeConfig& g, double azimuth_rad, double elevation_rad, double disparity);

}  // namespace panohead::neck
