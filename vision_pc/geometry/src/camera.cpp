#include "panohead/geometry/camera.hpp"

#include <cmath>

#include <Eigen/Dense>

namespace panohead::geometry {

const char* to_string(Status s) {
  switch (s) {
    case Status::kValid: return "valid";
    case Status::kUnreachable: return "unreachable (beyond the mirror's asymptote)";
    case Status::kInsideMirror: return "inside the mirror";
    case Status::kSelfView: return "self view (mirror radius < r_min)";
    case Status::kBeyondRim: return "beyond the rim (mirror radius > r_max)";
    case Status::kOutsideImage: return "outside the image";
    case Status::kEpipoleBand: return "in the epipole band";
    case Status::kDegenerate: return "degenerate geometry";
    case Status::kBehindCamera: return "behind a viewpoint";
    case Status::kInconsistent: return "rays do not meet";
  }
  return "unknown";
}

OmniCamera::OmniCamera(const CameraCalibration& calib, const Eigen::Vector3d& viewpoint_rig_m)
    : calib_(calib), viewpoint_(viewpoint_rig_m), e_(calib.mirror.e_m()) {}

Eigen::Vector3d OmniCamera::pinhole() const { return viewpoint_ - Eigen::Vector3d(0.0, 0.0, 2.0 * e_); }

bool OmniCamera::in_image(const Eigen::Vector2d& px) const {
  const auto& k = calib_.intrinsics;
  return px.x() >= -0.5 && px.x() <= k.width_px - 0.5 && px.y() >= -0.5 && px.y() <= k.height_px - 0.5;
}

Status OmniCamera::radius_status(double r_m) const {
  if (r_m < calib_.mirror.r_min_m) return Status::kSelfView;
  if (r_m > calib_.mirror.r_max_m) return Status::kBeyondRim;
  return Status::kValid;
}

Eigen::Vector2d OmniCamera::distort_to_pixel(const Eigen::Vector2d& xn, Eigen::Matrix2d* j) const {
  const auto& d = calib_.distortion;
  const auto& k = calib_.intrinsics;
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double l = 1.0 + d.k1 * r2 + d.k2 * r2 * r2;
  const double xd = x * l + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x);
  const double yd = y * l + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y;
  if (j) {
    const double dl = 2.0 * d.k1 + 4.0 * d.k2 * r2;  // ∂l/∂x = dl·x, ∂l/∂y = dl·y
    Eigen::Matrix2d jd;
    jd(0, 0) = l + dl * x * x + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
    jd(0, 1) = dl * x * y + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    jd(1, 0) = dl * x * y + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    jd(1, 1) = l + dl * y * y + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
    Eigen::Matrix2d kk;
    kk << k.fx_px, k.skew, 0.0, k.fy_px;
    *j = kk * jd;
  }
  return {k.fx_px * xd + k.skew * yd + k.cx_px, k.fy_px * yd + k.cy_px};
}

bool OmniCamera::pixel_to_normalised(const Eigen::Vector2d& px, Eigen::Vector2d& xn) const {
  const auto& k = calib_.intrinsics;
  const double yd = (px.y() - k.cy_px) / k.fy_px;
  const double xd = (px.x() - k.cx_px - k.skew * yd) / k.fx_px;
  xn = {xd, yd};
  if (calib_.distortion.is_zero()) return true;
  // Newton on the full pixel map: converges in a few steps for calibrated (moderate) distortion.
  for (int i = 0; i < 30; ++i) {
    Eigen::Matrix2d j;
    const Eigen::Vector2d r = distort_to_pixel(xn, &j) - px;
    if (r.norm() < 1e-12) return true;
    const double det = j.determinant();
    if (!(std::abs(det) > 1e-30)) return false;
    xn -= j.inverse() * r;
    if (!xn.allFinite()) return false;
  }
  return (distort_to_pixel(xn) - px).norm() < 1e-9;
}

Projection OmniCamera::project(const Eigen::Vector3d& x_rig_m, Eigen::Matrix<double, 2, 3>* j_px_m) const {
  Projection out;
  const Eigen::Vector3d w = x_rig_m - viewpoint_;
  const double n = w.norm();
  if (!(n > 1e-12) || !w.allFinite()) return out;  // at the viewpoint: no direction
  const double a = calib_.mirror.a_m, b = calib_.mirror.b_m;
  const double den_s = a * n - e_ * w.z();  // > 0 ⇔ d_z < a/e (the upper sheet is hit on the X side)
  if (!(den_s > 1e-12 * n)) {
    out.status = Status::kUnreachable;
    return out;
  }
  const double s = b * b * n / den_s;  // |M − F|
  if (s >= n) {
    out.status = Status::kInsideMirror;
    return out;
  }
  return project_direction(w, j_px_m);  // ∂/∂X = ∂/∂w
}

Projection OmniCamera::project_direction(const Eigen::Vector3d& w, Eigen::Matrix<double, 2, 3>* j_px_dir) const {
  Projection out;
  const double n = w.norm();
  if (!(n > 0.0) || !w.allFinite()) return out;
  const double a = calib_.mirror.a_m, b = calib_.mirror.b_m, e = e_;
  const double den_s = a * n - e * w.z();
  if (!(den_s > 1e-12 * n)) {
    out.status = Status::kUnreachable;
    return out;
  }
  const double s_over_n = b * b / den_s;
  out.mirror_point = viewpoint_ + s_over_n * w;
  out.mirror_radius_m = s_over_n * std::hypot(w.x(), w.y());
  // Normalised coordinates in closed form: x = b² w_x / D, D = 2ae·n − (e² + a²)·w_z (docs/geometry.md).
  const double dd = 2.0 * a * e * n - (e * e + a * a) * w.z();
  const Eigen::Vector2d xn(b * b * w.x() / dd, b * b * w.y() / dd);
  Eigen::Matrix2d jk;
  out.pixel = distort_to_pixel(xn, j_px_dir ? &jk : nullptr);
  if (j_px_dir) {
    const Eigen::Vector3d grad_d = (2.0 * a * e / n) * w - Eigen::Vector3d(0.0, 0.0, e * e + a * a);
    Eigen::Matrix<double, 2, 3> jn;
    jn.row(0) = (b * b / (dd * dd)) * (Eigen::Vector3d(dd, 0.0, 0.0) - w.x() * grad_d).transpose();
    jn.row(1) = (b * b / (dd * dd)) * (Eigen::Vector3d(0.0, dd, 0.0) - w.y() * grad_d).transpose();
    *j_px_dir = jk * jn;
  }
  if (!out.pixel.allFinite()) {
    out = Projection{};
    return out;
  }
  out.status = radius_status(out.mirror_radius_m);
  if (out.status == Status::kValid && !in_image(out.pixel)) out.status = Status::kOutsideImage;
  return out;
}

BackProjection OmniCamera::back_project(const Eigen::Vector2d& px, Eigen::Matrix<double, 3, 2>* j_ray_px) const {
  BackProjection out;
  if (!px.allFinite()) return out;
  if (!in_image(px)) {
    out.status = Status::kOutsideImage;
    return out;
  }
  Eigen::Vector2d xn;
  if (!pixel_to_normalised(px, xn)) return out;
  const double a = calib_.mirror.a_m, b = calib_.mirror.b_m, e = e_;
  const double x = xn.x(), y = xn.y();
  const double q2 = x * x + y * y;
  const double w = std::sqrt(1.0 + q2);
  const double den = e - a * w;
  if (!(den > 1e-15)) {
    out.status = Status::kUnreachable;
    return out;
  }
  const double t = b * b / den;  // distance along (x, y, 1) from P to the upper sheet
  // M − F = (t x, t y, t − 2e) in the local frame (P = −e, F = +e).
  const Eigen::Vector3d g(t * x, t * y, t - 2.0 * e);
  const double gn = g.norm();
  out.ray = g / gn;
  out.mirror_point = pinhole() + Eigen::Vector3d(t * x, t * y, t);
  out.mirror_radius_m = t * std::sqrt(q2);
  out.status = radius_status(out.mirror_radius_m);
  if (j_ray_px) {
    // ∂t/∂x = t²·a·x / (b² w); ∂g/∂(x, y); ∂ray/∂g = (I − ray rayᵀ)/|g|; ∂xn/∂px = (∂px/∂xn)⁻¹.
    const double dt_dx = t * t * a * x / (b * b * w);
    const double dt_dy = t * t * a * y / (b * b * w);
    Eigen::Matrix<double, 3, 2> jg;
    jg << t + x * dt_dx, x * dt_dy, y * dt_dx, t + y * dt_dy, dt_dx, dt_dy;
    Eigen::Matrix2d jpx;
    distort_to_pixel(xn, &jpx);
    const Eigen::Matrix3d jr = (Eigen::Matrix3d::Identity() - out.ray * out.ray.transpose()) / gn;
    *j_ray_px = jr * jg * jpx.inverse();
  }
  return out;
}

bool mei_project(const CameraCalibration& calib, const Eigen::Vector3d& unit_ray, Eigen::Vector2d& pixel) {
  const double xi = calib.mirror.xi();
  const double eta = calib.mirror.eta();
  const double den = xi - unit_ray.z();
  if (!(den > 0.0)) return false;
  const double x = eta * unit_ray.x() / den, y = eta * unit_ray.y() / den;
  const auto& d = calib.distortion;
  const auto& k = calib.intrinsics;
  const double r2 = x * x + y * y;
  const double l = 1.0 + d.k1 * r2 + d.k2 * r2 * r2;
  const double xd = x * l + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x);
  const double yd = y * l + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y;
  pixel = {k.fx_px * xd + k.skew * yd + k.cx_px, k.fy_px * yd + k.cy_px};
  return true;
}

}  // namespace panohead::geometry
