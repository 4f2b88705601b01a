#pragma once
// Depth and 3-D from the 1-omni / 3-omni pair (SPEC §2): least-squares triangulation, corrected
// Eq. 14, per-correspondence rectification 1-omni → 1-desired, first-order depth uncertainty.
//
// Angles: azimuth α = atan2(y, x), elevation ε = atan2(z − h, √(x² + y²)) seen from F2 (rig frame);
// depth = √(x² + y²), the horizontal distance from the z axis. Units: m, rad, px.
#include <Eigen/Dense>

#include "panohead/geometry/camera.hpp"
#include "panohead/geometry/rig.hpp"

namespace panohead::geometry {

struct StereoOptions {
  double sigma_px = 0.5;                     // pixel noise (1σ, both axes, both cameras) for sigma_depth
  double epipole_band_rad = 0.0872664626;    // half-width of the singular band at azimuth 0 and π (5°)
  double max_gap_rad = 0.02;                 // rays must pass within this angle (seen from the nearer viewpoint)
  double min_parallax_rad = 1e-6;            // below this the rays are parallel: no depth
};

struct Triangulation {
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  // least-squares point (rig frame)
  double azimuth_rad = 0.0, elevation_rad = 0.0;      // of point_m, seen from F2
  double depth_m = 0.0;                                // √(x² + y²) of point_m
  double sigma_depth_m = 0.0;                          // first-order, from sigma_px on all four pixel coordinates
  double gap_m = 0.0;                                  // shortest distance between the two rays
  Status status = Status::kDegenerate;
  bool valid() const { return status == Status::kValid; }
};

struct Rectified1Desired {
  Eigen::Vector2d pixel_1desired = Eigen::Vector2d::Zero();  // in the virtual 2-omni image, px
  Eigen::Vector3d mirror_point_m = Eigen::Vector3d::Zero();  // X_M^{1-desired}, rig frame
  double azimuth_rad = 0.0;     // azimuth of X_M^3 (the common epipolar plane Ω)
  double elevation2_rad = 0.0;  // ε₂: elevation of the line Π ∩ Ω seen from F2
  double elevation3_rad = 0.0;  // ε₃: elevation of the 3-omni ray seen from F3
  double depth_eq14_m = 0.0;    // D_V / (tan ε₂ − tan ε₃)
  Status status = Status::kDegenerate;
  bool valid() const { return status == Status::kValid; }
};

// Corrected Eq. 14: d = D_V / (tan ε₂ − tan ε₃) with signed elevations from F2 and F3.
// Returns false (d untouched) when the denominator is not positive (point at or beyond infinity).
bool depth_eq14(double d_v_m, double elevation2_rad, double elevation3_rad, double& depth_m);

class StereoRig {
 public:
  explicit StereoRig(const Rig& rig, const StereoOptions& options = {});
  const Rig& rig() const { return rig_; }
  const OmniCamera& camera1() const { return cam1_; }
  const OmniCamera& camera2() const { return cam2_; }
  const OmniCamera& camera3() const { return cam3_; }
  const StereoOptions& options() const { return options_; }

  // Midpoint (least-squares) triangulation of the rays of F1 and F3 through px1 and px3, with
  // sigma_depth = sigma_px · ‖∂depth/∂(u1, v1, u3, v3)‖ (analytic chain rule).
  Triangulation triangulate(const Eigen::Vector2d& px1, const Eigen::Vector2d& px3) const;
  // Least-squares point of two rays (no pixel step); gap and statuses as above. No sigma.
  Triangulation triangulate_rays(const Eigen::Vector3d& ray1, const Eigen::Vector3d& ray3) const;
  // SPEC §2 rectification of a correspondence: X_M^{1-desired} = (Π ∩ Ω) ∩ mirror of 2-omni, then
  // Eq. 14. Invalid (never NaN) in the epipole band, in the centre disc and outside the valid region.
  Rectified1Desired rectify_1desired(const Eigen::Vector2d& px1, const Eigen::Vector2d& px3) const;

 private:
  Rig rig_;
  StereoOptions options_;
  OmniCamera cam1_, cam2_, cam3_;
};

}  // namespace panohead::geometry
