#include "panohead/geometry/stereo.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace panohead::geometry {

bool depth_eq14(double d_v_m, double elevation2_rad, double elevation3_rad, double& depth_m) {
  const double den = std::tan(elevation2_rad) - std::tan(elevation3_rad);
  if (!(den > 1e-12) || !std::isfinite(den)) return false;
  depth_m = d_v_m / den;
  return true;
}

StereoRig::StereoRig(const Rig& rig, const StereoOptions& options)
    : rig_(rig), options_(options), cam1_(rig.camera1()), cam2_(rig.camera2()), cam3_(rig.camera3()) {}

namespace {

// Least-squares (midpoint) solution of p1 + λ1 d1 ≈ p3 + λ3 d3 and its derivatives.
struct Midpoint {
  Eigen::Matrix2d a;
  Eigen::Matrix2d a_inv;
  Eigen::Vector2d lambda;
};

Midpoint solve_midpoint(const Eigen::Vector3d& d1, const Eigen::Vector3d& d3, const Eigen::Vector3d& w) {
  Midpoint m;
  m.a << d1.dot(d1), -d1.dot(d3), d1.dot(d3), -d3.dot(d3);
  m.a_inv = m.a.inverse();
  m.lambda = m.a_inv * Eigen::Vector2d(-d1.dot(w), -d3.dot(w));
  return m;
}

void fill_angles(const Eigen::Vector3d& x, double h_m, Triangulation& t) {
  t.depth_m = std::hypot(x.x(), x.y());
  t.azimuth_rad = std::atan2(x.y(), x.x());
  t.elevation_rad = std::atan2(x.z() - h_m, t.depth_m);
}

}  // namespace

Triangulation StereoRig::triangulate_rays(const Eigen::Vector3d& d1, const Eigen::Vector3d& d3) const {
  Triangulation t;
  const Eigen::Vector3d p1 = rig_.f1(), p3 = rig_.f3();
  const double cos_par = std::clamp(d1.dot(d3), -1.0, 1.0);
  if (!(std::sqrt(1.0 - cos_par * cos_par) > options_.min_parallax_rad)) return t;  // parallel rays
  const Midpoint m = solve_midpoint(d1, d3, p1 - p3);
  const Eigen::Vector3d x1 = p1 + m.lambda(0) * d1, x3 = p3 + m.lambda(1) * d3;
  t.point_m = 0.5 * (x1 + x3);
  t.gap_m = (x1 - x3).norm();
  fill_angles(t.point_m, rig_.h_m, t);
  if (m.lambda(0) <= 0.0 || m.lambda(1) <= 0.0) {
    t.status = Status::kBehindCamera;
  } else if (t.gap_m > options_.max_gap_rad * std::min(m.lambda(0), m.lambda(1))) {
    t.status = Status::kInconsistent;
  } else {
    t.status = Status::kValid;
  }
  return t;
}

Triangulation StereoRig::triangulate(const Eigen::Vector2d& px1, const Eigen::Vector2d& px3) const {
  Eigen::Matrix<double, 3, 2> j1, j3;
  const BackProjection b1 = cam1_.back_project(px1, &j1);
  const BackProjection b3 = cam3_.back_project(px3, &j3);
  if (!b1.valid() || !b3.valid()) {
    Triangulation t;
    t.status = b1.valid() ? b3.status : b1.status;
    return t;
  }
  Triangulation t = triangulate_rays(b1.ray, b3.ray);
  if (!t.valid()) return t;

  // First-order propagation: ∂X/∂d from differentiating A(d)·λ = r(d) (δλ = A⁻¹(δr − δA·λ)).
  const Eigen::Vector3d d1 = b1.ray, d3 = b3.ray, w = rig_.f1() - rig_.f3();
  const Midpoint m = solve_midpoint(d1, d3, w);
  Eigen::Matrix3d dx_dd1, dx_dd3;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d dl = Eigen::Vector3d::Unit(k);
    Eigen::Matrix2d da;
    da << 2.0 * d1.dot(dl), -dl.dot(d3), dl.dot(d3), 0.0;
    Eigen::Vector2d dlam = m.a_inv * (Eigen::Vector2d(-dl.dot(w), 0.0) - da * m.lambda);
    dx_dd1.col(k) = 0.5 * (dlam(0) * d1 + m.lambda(0) * dl + dlam(1) * d3);
    da << 0.0, -d1.dot(dl), d1.dot(dl), -2.0 * d3.dot(dl);
    dlam = m.a_inv * (Eigen::Vector2d(0.0, -dl.dot(w)) - da * m.lambda);
    dx_dd3.col(k) = 0.5 * (dlam(0) * d1 + dlam(1) * d3 + m.lambda(1) * dl);
  }
  const Eigen::Vector3d& x = t.point_m;
  const Eigen::RowVector3d ddepth_dx =
      t.depth_m > 0.0 ? Eigen::RowVector3d(x.x() / t.depth_m, x.y() / t.depth_m, 0.0) : Eigen::RowVector3d::Zero();
  Eigen::Matrix<double, 1, 4> g;
  g << ddepth_dx * dx_dd1 * j1, ddepth_dx * dx_dd3 * j3;
  t.sigma_depth_m = options_.sigma_px * g.norm();
  if (!std::isfinite(t.sigma_depth_m)) t = Triangulation{};
  return t;
}

Rectified1Desired StereoRig::rectify_1desired(const Eigen::Vector2d& px1, const Eigen::Vector2d& px3) const {
  Rectified1Desired out;
  const BackProjection b1 = cam1_.back_project(px1);
  const BackProjection b3 = cam3_.back_project(px3);
  if (!b1.valid() || !b3.valid()) {
    out.status = b1.valid() ? b3.status : b1.status;
    return out;
  }
  const Eigen::Vector3d f1 = rig_.f1(), f2 = rig_.f2(), f3 = rig_.f3();
  // Ω is the vertical plane through the z axis and X_M^3; its azimuth is that of X_M^3.
  const Eigen::Vector3d u = b3.mirror_point - f2;
  out.azimuth_rad = std::atan2(u.y(), u.x());
  if (std::abs(std::sin(out.azimuth_rad)) < std::sin(options_.epipole_band_rad)) {
    out.status = Status::kEpipoleBand;  // Π and Ω (nearly) coincide: the line Π ∩ Ω is undefined
    return out;
  }
  const Eigen::Vector3d n_pi = (f1 - f2).cross(b1.mirror_point - f2);
  const Eigen::Vector3d n_omega = (f3 - f2).cross(u);
  Eigen::Vector3d l = n_pi.cross(n_omega);
  const Eigen::Vector3d horiz(std::cos(out.azimuth_rad), std::sin(out.azimuth_rad), 0.0);
  const double l_norm = l.norm();
  if (!(l_norm > 1e-15) || !(n_pi.norm() > 1e-15)) return out;
  l /= l_norm;
  if (l.dot(horiz) < 0.0) l = -l;  // the root with the azimuth of X_M^3
  if (!(l.dot(horiz) > 1e-9)) return out;
  const Projection p2 = cam2_.project_direction(l);
  out.pixel_1desired = p2.pixel;
  out.mirror_point_m = p2.mirror_point;
  out.elevation2_rad = std::asin(std::clamp(l.z(), -1.0, 1.0));
  out.elevation3_rad = std::atan2(b3.ray.z(), std::hypot(b3.ray.x(), b3.ray.y()));
  if (!p2.valid()) {
    out.status = p2.status;
    return out;
  }
  if (!depth_eq14(rig_.d_v_m, out.elevation2_rad, out.elevation3_rad, out.depth_eq14_m)) {
    out.status = Status::kDegenerate;
    return out;
  }
  out.status = Status::kValid;
  return out;
}

}  // namespace panohead::geometry
