#pragma once
// Central catadioptric camera: pinhole camera under a hyperbolic mirror (SPEC §2, docs/frames.md).
//
// Frames: the camera is placed in the rig frame by its viewpoint F (rig coordinates, metres); the
// mirror axis is parallel to the rig z axis, the pinhole is P = F − (0, 0, c) and looks up +z.
// Pixels (docs/frames.md): u = cx + fx·x_d + skew·y_d, v = cy + fy·y_d with (x_d, y_d) the
// distorted normalised coordinates of (x, y) = ((Mx − Px)/(Mz − Pz), (My − Py)/(Mz − Pz)),
// M the mirror point. u along +x, v along +y, no flip, pixel centres at integers.
// Distortion: radial-tangential (k1, k2, p1, p2), the model of cv::omnidir.
//
// Projection (world point X → pixel) and back-projection (pixel → unit ray from F) are closed
// form; Jacobians are analytic. Every result carries a Status; invalid results hold no NaN.
#include <Eigen/Dense>

#include "panohead/geometry/mirror.hpp"

namespace panohead::geometry {

struct Intrinsics {
  int width_px = 2560;
  int height_px = 1920;
  double fx_px = 2700.0;
  double fy_px = 2700.0;
  double cx_px = 1279.5;
  double cy_px = 959.5;
  double skew = 0.0;  // pixels per unit normalised y added to u (K[0][1])
};

struct Distortion {
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0;
  bool is_zero() const { return k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0; }
};

// Why a projection / back-projection is (in)valid.
enum class Status {
  kValid = 0,
  kUnreachable,     // ray direction the mirror cannot reflect into the camera (above the asymptote)
  kInsideMirror,    // world point lies between the mirror and its viewpoint
  kSelfView,        // mirror radius < r_min: the camera's own reflection (centre disc)
  kBeyondRim,       // mirror radius > r_max
  kOutsideImage,    // pixel outside [−0.5, W − 0.5] × [−0.5, H − 0.5]
  kEpipoleBand,     // rectification: within the singular band around the epipoles
  kDegenerate,      // numerically degenerate geometry (parallel rays, zero vector, …)
  kBehindCamera,    // triangulated point behind one of the viewpoints
  kInconsistent,    // rays of a correspondence miss each other by more than the tolerance
};
const char* to_string(Status s);

struct CameraCalibration {
  Mirror mirror;
  Intrinsics intrinsics;
  Distortion distortion;
};

struct Projection {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();       // px (zero when invalid)
  Eigen::Vector3d mirror_point = Eigen::Vector3d::Zero();  // rig frame, m
  double mirror_radius_m = 0.0;
  Status status = Status::kDegenerate;
  bool valid() const { return status == Status::kValid; }
};

struct BackProjection {
  Eigen::Vector3d ray = Eigen::Vector3d::UnitX();          // unit, from F toward the world (rig frame)
  Eigen::Vector3d mirror_point = Eigen::Vector3d::Zero();  // rig frame, m
  double mirror_radius_m = 0.0;
  Status status = Status::kDegenerate;
  bool valid() const { return status == Status::kValid; }
};

class OmniCamera {
 public:
  OmniCamera() = default;
  OmniCamera(const CameraCalibration& calib, const Eigen::Vector3d& viewpoint_rig_m);

  const CameraCalibration& calibration() const { return calib_; }
  const Eigen::Vector3d& viewpoint() const { return viewpoint_; }
  Eigen::Vector3d pinhole() const;

  // World point (rig frame, m) → pixel. M is where the segment X→F meets the upper sheet:
  // M = F + s·d, d = (X − F)/|X − F|, s = b²/(a − e·d_z) (the upper-sheet root; needs d_z < a/e).
  // J (optional) receives ∂(u, v)/∂X (px/m), valid when the status is kValid.
  Projection project(const Eigen::Vector3d& x_rig_m, Eigen::Matrix<double, 2, 3>* j_px_m = nullptr) const;
  // Direction from F (need not be unit) → pixel: the point at infinity along it.
  Projection project_direction(const Eigen::Vector3d& dir_rig,
                               Eigen::Matrix<double, 2, 3>* j_px_dir = nullptr) const;
  // Pixel → unit ray from F. The line from P through the pixel meets the upper sheet at
  // M = P + t·(x, y, 1), t = b²/(e − a·√(1 + x² + y²)); ray = (M − F)/|M − F|.
  // J (optional) receives ∂ray/∂(u, v) (1/px).
  BackProjection back_project(const Eigen::Vector2d& pixel_px,
                              Eigen::Matrix<double, 3, 2>* j_ray_px = nullptr) const;

  // Normalised (undistorted) coordinates ↔ pixels, with Jacobian ∂pixel/∂normalised.
  Eigen::Vector2d distort_to_pixel(const Eigen::Vector2d& xn, Eigen::Matrix2d* j = nullptr) const;
  // Inverse of distort_to_pixel (Newton iterations); false if it does not converge.
  bool pixel_to_normalised(const Eigen::Vector2d& px, Eigen::Vector2d& xn) const;
  bool in_image(const Eigen::Vector2d& px) const;

 private:
  Status radius_status(double r_m) const;
  CameraCalibration calib_;
  Eigen::Vector3d viewpoint_ = Eigen::Vector3d::Zero();
  double e_ = 0.0;
};

// The unified (Mei) model of the same camera, written independently as the cross-check of SPEC §2:
// for a unit ray d from F, x = η·d_x/(ξ − d_z), y = η·d_y/(ξ − d_z) (the camera looks along −z of
// the sphere frame), then distortion and K. Returns false when ξ − d_z ≤ 0.
bool mei_project(const CameraCalibration& calib, const Eigen::Vector3d& unit_ray, Eigen::Vector2d& pixel);

}  // namespace panohead::geometry
