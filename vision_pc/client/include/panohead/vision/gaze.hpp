#pragma once
// Rig-frame perception angles -> neck BASE-frame gaze target (docs/frames.md). Pure math, no I/O.
#include <optional>

#include "panohead/geometry/rig.hpp"
#include "panohead/perception/ego_motion.hpp"

namespace panohead::vision {

struct BaseGaze {
  double azimuth_rad = 0, elevation_rad = 0;  // seen from the neck pivot, base frame B
  double disparity_rad = 0;                   // ε2 − ε3 (SPEC §2) of the point, clamped to [0, π]
};

// A point seen from F2 at azimuth α, elevation ε and horizontal depth d (rig frame, frames.md):
//   p_rig = F2 + d·(cos α, sin α, tan ε);  p_B = R_BH(q)·(R_HR·p_rig + t_HR)
// with q the head pose at the image time; the gaze is α_B = atan2(y_B, x_B),
// β_B = atan2(z_B, √(x_B² + y_B²)) (the pivot is the origin of B, so parallax is included).
// disparity = ε − atan2(d·tan ε − D_V, d) (ε2 − ε3). depth_m must be > 0 and finite.
BaseGaze rig_to_base_gaze(const geometry::Rig& rig, const perception::JointSample& head, double azimuth_rad,
                          double elevation_rad, double depth_m);

}  // namespace panohead::vision
