#include "panohead/perception/stereo_refine.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

namespace panohead::perception {
namespace {

// The region's own pixels: the largest connected component of the mask inside r.bbox (+ margin),
// as a crop whose column x0 + j is panorama column (x0 + j) mod W.
struct Component {
  cv::Mat mask;  // CV_8UC1, 255 on the component (dilated by the margin when asked)
  int x0 = 0, y0 = 0;
};

Component region_component(const cv::Mat& mask, const Region& r, int margin_px) {
  Component c;
  const int w = mask.cols;
  c.x0 = r.bbox.x - margin_px;
  c.y0 = std::max(0, r.bbox.y - margin_px);
  const int y1 = std::min(mask.rows, r.bbox.y + r.bbox.height + margin_px);
  const int cw = r.bbox.width + 2 * margin_px, ch = y1 - c.y0;
  if (ch <= 0 || cw <= 0) return c;
  cv::Mat crop(ch, cw, CV_8UC1);
  for (int i = 0; i < ch; ++i) {
    const auto* src = mask.ptr<std::uint8_t>(c.y0 + i);
    auto* dst = crop.ptr<std::uint8_t>(i);
    for (int j = 0; j < cw; ++j) {
      const int col = ((c.x0 + j) % w + w) % w;
      const bool inside_box = j >= margin_px && j < margin_px + r.bbox.width;  // other regions may share the margin
      dst[j] = inside_box && src[col] ? 255 : 0;
    }
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(crop, labels, stats, centroids, 8, CV_32S);
  int best = 0;
  for (int k = 1; k < n; ++k)
    if (best == 0 || stats.at<int>(k, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = k;
  c.mask = cv::Mat::zeros(ch, cw, CV_8UC1);
  if (best > 0) c.mask.setTo(255, labels == best);
  if (margin_px > 0 && best > 0)
    cv::dilate(c.mask, c.mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * margin_px + 1, 2 * margin_px + 1)));
  return c;
}

// The component's first and last rows holding a pixel, in crop rows ({-1, -1} when it has none).
std::pair<int, int> component_rows(const Component& c) {
  int row_min = -1, row_max = -1;
  for (int i = 0; i < c.mask.rows; ++i)
    if (cv::countNonZero(c.mask.row(i)) > 0) {
      if (row_min < 0) row_min = i;
      row_max = i;
    }
  return {row_min, row_max};
}

double elevation_of(const Eigen::Vector3d& d) { return std::atan2(d.z(), std::hypot(d.x(), d.y())); }

}  // namespace

StereoRefiner::StereoRefiner(const geometry::StereoRig& stereo, const PanoramaSpec& spec, const RefineConfig& config)
    : stereo_(stereo), spec_(spec), config_(config) {
  f1_ = stereo.rig().f1();
  f3_ = stereo.rig().f3();
  const Eigen::Vector3d b = f3_ - f1_;
  baseline_m_ = b.norm();
  const Eigen::Vector3d e3 = b / baseline_m_;
  // The rig's baseline has no y component, so ŷ is perpendicular to it (as in geometry::LonLatRectifier).
  const Eigen::Vector3d e2 = Eigen::Vector3d::UnitY();
  r_.col(0) = e2.cross(e3);
  r_.col(1) = e2;
  r_.col(2) = e3;
  if (config_.hypotheses < 5) config_.hypotheses = 5;
  if (config_.hypotheses % 2 == 0) ++config_.hypotheses;
}

RefinedDepth StereoRefiner::refine(const cv::Mat& bgr1, const cv::Mat& bgr3, const cv::Mat& mask1, const Region& r1,
                                   const Eigen::Vector3d& initial_m) const {
  // The centroid triangulation can be far off (silhouettes that differ between the cameras): when the
  // peak lies at an end of the range, search again about that end (twice at most).
  Eigen::Vector3d start = initial_m;
  for (int attempt = 0;; ++attempt) {
    bool at_end = false;
    const RefinedDepth r = refine_once(bgr1, bgr3, mask1, r1, start, at_end);
    if (r.valid || !at_end || attempt == 2) return r;
    start = r.point_m;
  }
}

RefinedDepth StereoRefiner::refine_once(const cv::Mat& bgr1, const cv::Mat& bgr3, const cv::Mat& mask1, const Region& r1,
                                        const Eigen::Vector3d& initial_m, bool& at_end) const {
  RefinedDepth out;
  if (!config_.enabled || bgr1.type() != CV_8UC3 || bgr3.type() != CV_8UC3 || mask1.type() != CV_8UC1 ||
      mask1.cols != spec_.width_px || mask1.rows != spec_.height_px)
    return out;
  const Component comp = region_component(mask1, r1, config_.mask_dilate_px);
  if (comp.mask.empty() || cv::countNonZero(comp.mask) == 0) return out;

  // Region extent in baseline coordinates (φ relative to the centroid's, θ), from its panorama pixels.
  const Eigen::Vector3d c1 = r_.transpose() * spec_.direction(r1.col, r1.row);
  const double phi_c = std::atan2(c1.y(), c1.x());
  double phi_lo = 1e9, phi_hi = -1e9, th_lo = 1e9, th_hi = -1e9;
  for (int i = 0; i < comp.mask.rows; ++i)
    for (int j = 0; j < comp.mask.cols; ++j) {
      if (!comp.mask.at<std::uint8_t>(i, j)) continue;
      // The pixel's four corners bound its footprint.
      for (const double di : {-0.5, 0.5})
        for (const double dj : {-0.5, 0.5}) {
          const Eigen::Vector3d v = r_.transpose() * spec_.direction(comp.x0 + j + dj, comp.y0 + i + di);
          const double phi = std::remainder(std::atan2(v.y(), v.x()) - phi_c, 2 * std::numbers::pi);
          const double th = std::acos(std::clamp(v.z(), -1.0, 1.0));
          phi_lo = std::min(phi_lo, phi), phi_hi = std::max(phi_hi, phi);
          th_lo = std::min(th_lo, th), th_hi = std::max(th_hi, th);
        }
    }
  const double sin_c = std::max(0.05, std::sin(std::acos(std::clamp(c1.z(), -1.0, 1.0))));
  double step = config_.step_rad;
  auto count = [&](double s) { return ((phi_hi - phi_lo) * sin_c / s + 1) * ((th_hi - th_lo) / s + 1); };
  if (count(step) > config_.max_samples) step *= std::sqrt(count(step) / config_.max_samples);
  const double step_phi = step / sin_c;
  const int n_phi = static_cast<int>(std::ceil((phi_hi - phi_lo) / step_phi)) + 1;
  const int n_th = static_cast<int>(std::ceil((th_hi - th_lo) / step)) + 3;  // + a row each side for ∂/∂θ
  const double th0 = th_lo - step;
  auto direction = [&](double phi, double th) {
    const double p = phi_c + phi;
    return Eigen::Vector3d(r_ * Eigen::Vector3d(std::sin(th) * std::cos(p), std::sin(th) * std::sin(p), std::cos(th)));
  };

  // Depth hypotheses about the centroid triangulation: D = horizontal distance from the 1-omni axis.
  const double d0 = std::hypot(initial_m.x() - f1_.x(), initial_m.y() - f1_.y());
  if (!(d0 > 0.05)) return out;
  const int n_hyp = config_.hypotheses;
  const double inv_near = 1.0 / (d0 * (1.0 - config_.search_rel)), inv_far = 1.0 / (d0 * (1.0 + config_.search_rel));
  auto hyp_depth = [&](double k) { return 1.0 / (inv_far + (inv_near - inv_far) * k / (n_hyp - 1)); };
  auto theta3 = [&](double sin1, double cos1, double rho) { return std::atan2(rho * sin1, rho * cos1 - baseline_m_); };

  // 1-omni template: the ROI grid sampled from the full-res image; member = inside the region (+ outline).
  cv::Mat map1x(n_th, n_phi, CV_32FC1, cv::Scalar(-1)), map1y(n_th, n_phi, CV_32FC1, cv::Scalar(-1));
  cv::Mat member(n_th, n_phi, CV_8UC1, cv::Scalar(0));
  std::vector<double> el1(static_cast<std::size_t>(n_th * n_phi));
  const geometry::OmniCamera& cam1 = stereo_.camera1();
  const geometry::OmniCamera& cam3 = stereo_.camera3();
  for (int i = 0; i < n_th; ++i)
    for (int j = 0; j < n_phi; ++j) {
      const Eigen::Vector3d d = direction(phi_lo + j * step_phi, th0 + i * step);
      el1[static_cast<std::size_t>(i * n_phi + j)] = elevation_of(d);
      const auto p = cam1.project_direction(d);
      if (!p.valid()) continue;
      map1x.at<float>(i, j) = static_cast<float>(p.pixel.x());
      map1y.at<float>(i, j) = static_cast<float>(p.pixel.y());
      const double az = std::atan2(d.y(), d.x());
      int col = static_cast<int>(std::lround(spec_.azimuth_to_col(az))) - comp.x0;
      col = ((col % spec_.width_px) + spec_.width_px) % spec_.width_px;  // the crop may start before the seam
      const int row = static_cast<int>(std::lround(spec_.elevation_to_row(elevation_of(d)))) - comp.y0;
      if (i > 0 && i < n_th - 1 && row >= 0 && row < comp.mask.rows && col < comp.mask.cols &&
          comp.mask.at<std::uint8_t>(row, col))
        member.at<std::uint8_t>(i, j) = 255;
    }

  // 3-omni: the same columns, θ3 over what the hypotheses can reach (+ 2 samples for interpolation).
  double t3_lo = 1e9, t3_hi = -1e9;
  for (const double th : {th_lo, th_hi, 0.5 * (th_lo + th_hi)})
    for (const double k : {0.0, static_cast<double>(n_hyp - 1)}) {
      const double rho = hyp_depth(k) / std::max(0.1, std::cos(elevation_of(direction(0.0, th))));
      const double t3 = theta3(std::sin(th), std::cos(th), rho);
      t3_lo = std::min(t3_lo, t3), t3_hi = std::max(t3_hi, t3);
    }
  t3_lo -= 2 * step, t3_hi += 2 * step;
  const int n_th3 = static_cast<int>(std::ceil((t3_hi - t3_lo) / step)) + 1;
  if (static_cast<double>(n_th3) * n_phi > 8.0 * config_.max_samples) return out;  // absurd search span
  cv::Mat map3x(n_th3, n_phi, CV_32FC1, cv::Scalar(-1)), map3y(n_th3, n_phi, CV_32FC1, cv::Scalar(-1));
  cv::Mat valid3(n_th3, n_phi, CV_8UC1, cv::Scalar(0));
  for (int i = 0; i < n_th3; ++i)
    for (int j = 0; j < n_phi; ++j) {
      const auto p = cam3.project_direction(direction(phi_lo + j * step_phi, t3_lo + i * step));
      if (!p.valid()) continue;
      map3x.at<float>(i, j) = static_cast<float>(p.pixel.x());
      map3y.at<float>(i, j) = static_cast<float>(p.pixel.y());
      valid3.at<std::uint8_t>(i, j) = 1;
    }
  cv::Mat patch1, patch3;
  cv::remap(bgr1, patch1, map1x, map1y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::remap(bgr3, patch3, map3x, map3y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::cvtColor(patch1, patch1, cv::COLOR_BGR2GRAY);
  cv::cvtColor(patch3, patch3, cv::COLOR_BGR2GRAY);
  patch1.convertTo(patch1, CV_32FC1);
  patch3.convertTo(patch3, CV_32FC1);

  struct Sample {
    float t;
    double sin1, cos1, inv_cos_el;
    int col;
  };
  std::vector<Sample> samples;
  double grad2 = 0.0;  // Σ (∂t/∂θ)², per radian²
  for (int i = 1; i < n_th - 1; ++i)
    for (int j = 0; j < n_phi; ++j) {
      if (!member.at<std::uint8_t>(i, j) || map1x.at<float>(i, j) < 0) continue;
      const double th = th0 + i * step;
      samples.push_back({patch1.at<float>(i, j), std::sin(th), std::cos(th),
                         1.0 / std::max(0.1, std::cos(el1[static_cast<std::size_t>(i * n_phi + j)])), j});
      if (map1x.at<float>(i - 1, j) >= 0 && map1x.at<float>(i + 1, j) >= 0) {
        const double g = (patch1.at<float>(i + 1, j) - patch1.at<float>(i - 1, j)) / (2 * step);
        grad2 += g * g;
      }
    }
  if (samples.size() < 30) return out;

  // ZNCC of the template with 3-omni under depth hypothesis k (−2: not evaluated or no information).
  std::vector<double> zncc(static_cast<std::size_t>(n_hyp), -2.0);
  std::vector<int> used(static_cast<std::size_t>(n_hyp), 0);
  auto evaluate = [&](int k) {
    const double dk = hyp_depth(k);
    double st = 0, stt = 0, si = 0, sii = 0, sti = 0;
    int n = 0;
    for (const auto& s : samples) {
      const double y = (theta3(s.sin1, s.cos1, dk * s.inv_cos_el) - t3_lo) / step;
      const int y0 = static_cast<int>(std::floor(y));
      if (y0 < 0 || y0 + 1 >= n_th3 || !valid3.at<std::uint8_t>(y0, s.col) || !valid3.at<std::uint8_t>(y0 + 1, s.col)) continue;
      const double f = y - y0;
      const double v = (1 - f) * patch3.at<float>(y0, s.col) + f * patch3.at<float>(y0 + 1, s.col);
      st += s.t, stt += double(s.t) * s.t, si += v, sii += v * v, sti += s.t * v;
      ++n;
    }
    used[static_cast<std::size_t>(k)] = n;
    if (n < static_cast<int>(samples.size() / 2)) return;  // most of the template must be seen by 3-omni
    const double vt = stt - st * st / n, vi = sii - si * si / n;
    if (vt <= 1e-6 * n || vi <= 1e-6 * n) return;  // flat texture: no information
    zncc[static_cast<std::size_t>(k)] = (sti - st * si / n) / std::sqrt(vt * vi);
  };
  // Every second hypothesis (both ends included: n_hyp is odd), then the neighbours of the best, at
  // 55 % of the cost. The coarse step is ≈ 0.5–2 samples of disparity (1.5–3 m, sample steps of
  // 0.125–0.5°), narrower than a correlation peak of the rendered textures (checked by hil.eval: the
  // depth errors did not change).
  for (int k = 0; k < n_hyp; k += 2) evaluate(k);
  const int coarse_best = static_cast<int>(std::max_element(zncc.begin(), zncc.end()) - zncc.begin());
  if (coarse_best > 0) evaluate(coarse_best - 1);
  if (coarse_best < n_hyp - 1) evaluate(coarse_best + 1);
  const auto best_it = std::max_element(zncc.begin(), zncc.end());
  const int kb = static_cast<int>(best_it - zncc.begin());
  const double rb = *best_it;
  const Eigen::Vector3d d1 = spec_.direction(r1.col, r1.row);
  const double cos_el = std::max(0.1, std::cos(elevation_of(d1)));
  auto point_at = [&](double d) -> Eigen::Vector3d { return f1_ + d / cos_el * d1; };
  if ((kb == 0 || kb == n_hyp - 1) && rb > -1.5) {
    at_end = true;  // the true depth is probably beyond this end: the caller may search there
    out.point_m = point_at(hyp_depth(kb));
    return out;
  }
  if (rb < config_.min_zncc) return out;  // weak
  const double za = zncc[static_cast<std::size_t>(kb - 1)], zc = zncc[static_cast<std::size_t>(kb + 1)];
  if (za < -1.5 || zc < -1.5) return out;
  const double curvature = za - 2 * rb + zc;
  const double frac = curvature < 0 ? std::clamp(0.5 * (za - zc) / curvature, -0.5, 0.5) : 0.0;
  const double depth1 = hyp_depth(kb + frac);

  // The point on the centroid ray of 1-omni at that depth, and its σ from the correlation.
  auto depth2 = [&](double d) { const Eigen::Vector3d p = point_at(d); return std::hypot(p.x(), p.y()); };
  out.point_m = point_at(depth1);
  out.depth_m = depth2(depth1);
  out.zncc = rb;
  out.samples = used[static_cast<std::size_t>(kb)];
  // σ_θ3 from the correlation; ∂θ3/∂D and ∂depth/∂D by central differences on the centroid ray.
  double var_t = 0.0, mean_t = 0.0;
  for (const auto& s : samples) mean_t += s.t;
  mean_t /= static_cast<double>(samples.size());
  for (const auto& s : samples) var_t += (s.t - mean_t) * (s.t - mean_t);
  var_t /= static_cast<double>(samples.size());
  const double noise_var = var_t * (1.0 - std::min(rb, 0.999)) / std::max(rb, 0.05);
  const double sigma_theta = std::sqrt(2.0 * noise_var / std::max(grad2, 1e-9));
  const Eigen::Vector3d v1 = r_.transpose() * d1;
  const double th1 = std::acos(std::clamp(v1.z(), -1.0, 1.0));
  const double h = 1e-4 * depth1;
  const double dth3_dd = (theta3(std::sin(th1), std::cos(th1), (depth1 + h) / cos_el) -
                          theta3(std::sin(th1), std::cos(th1), (depth1 - h) / cos_el)) / (2 * h);
  const double ddepth_dd = (depth2(depth1 + h) - depth2(depth1 - h)) / (2 * h);
  if (std::fabs(dth3_dd) < 1e-12 || !std::isfinite(out.depth_m)) return out;
  out.sigma_depth_m = std::fabs(ddepth_dd / dth3_dd) * sigma_theta;
  out.valid = std::isfinite(out.sigma_depth_m);
  return out;
}

ElevationExtent region_elevation_extent(const cv::Mat& mask, const cv::Mat& valid, const Region& r,
                                        const PanoramaSpec& spec) {
  ElevationExtent e;
  if (mask.type() != CV_8UC1 || mask.cols != spec.width_px || mask.rows != spec.height_px) return e;
  const Component comp = region_component(mask, r, 0);
  if (comp.mask.empty()) return e;
  auto [row_min, row_max] = component_rows(comp);
  if (row_min < 0) return e;
  row_min += comp.y0, row_max += comp.y0;
  e.top_seen = row_min > 0;
  e.bottom_seen = row_max < spec.height_px - 1;
  if (!valid.empty()) {
    // Cut by the mirror ring: an invalid pixel just beyond the edge in one of the region's columns.
    for (int j = 0; j < comp.mask.cols; ++j) {
      const int col = ((comp.x0 + j) % spec.width_px + spec.width_px) % spec.width_px;
      bool any = false;
      for (int i = 0; i < comp.mask.rows && !any; ++i) any = comp.mask.at<std::uint8_t>(i, j) != 0;
      if (!any) continue;
      if (e.top_seen && !valid.at<std::uint8_t>(row_min - 1, col)) e.top_seen = false;
      if (e.bottom_seen && !valid.at<std::uint8_t>(row_max + 1, col)) e.bottom_seen = false;
    }
  }
  e.top_rad = spec.row_to_elevation(row_min - 0.5);
  e.bottom_rad = spec.row_to_elevation(row_max + 0.5);
  return e;
}

Region region_bottom_band(const cv::Mat& mask, const cv::Mat& valid, const Region& r, const PanoramaSpec& spec,
                          int skip_rows, int rows, cv::Mat& band) {
  Region out;
  band = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  if (mask.type() != CV_8UC1 || mask.cols != spec.width_px || mask.rows != spec.height_px || rows <= 0) return out;
  const Component comp = region_component(mask, r, 0);
  if (comp.mask.empty()) return out;
  const int row_max = component_rows(comp).second;
  if (row_max < 0) return out;
  const int first = comp.y0 + row_max + skip_rows + 1, last = std::min(spec.height_px - 1, first + rows - 1);
  int col_lo = -1, col_hi = -1;
  double sum_col = 0.0, sum_row = 0.0, n = 0.0;
  for (int j = 0; j < comp.mask.cols; ++j) {
    bool at_bottom = false;
    for (int i = std::max(0, row_max - 2); i <= row_max && !at_bottom; ++i) at_bottom = comp.mask.at<std::uint8_t>(i, j) != 0;
    if (!at_bottom) continue;
    const int col = ((comp.x0 + j) % spec.width_px + spec.width_px) % spec.width_px;
    for (int row = first; row <= last; ++row) {
      if (mask.at<std::uint8_t>(row, col) || (!valid.empty() && !valid.at<std::uint8_t>(row, col))) continue;
      band.at<std::uint8_t>(row, col) = 255;
      if (col_lo < 0) col_lo = comp.x0 + j;
      col_hi = comp.x0 + j;
      sum_col += comp.x0 + j, sum_row += row, n += 1.0;
    }
  }
  if (n == 0.0) return out;
  out.area_px = n;
  out.bbox = cv::Rect(((col_lo % spec.width_px) + spec.width_px) % spec.width_px, first, col_hi - col_lo + 1, last - first + 1);
  out.col = std::fmod(sum_col / n + spec.width_px, static_cast<double>(spec.width_px));
  out.row = sum_row / n;
  out.azimuth_rad = spec.col_to_azimuth(out.col);
  out.elevation_rad = spec.row_to_elevation(out.row);
  return out;
}

Region region_end_band(const cv::Mat& mask, const Region& r, const PanoramaSpec& spec, bool top, double share,
                       cv::Mat& band) {
  Region out;
  band = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  if (mask.type() != CV_8UC1 || mask.cols != spec.width_px || mask.rows != spec.height_px) return out;
  const Component comp = region_component(mask, r, 0);
  if (comp.mask.empty()) return out;
  const auto [row_min, row_max] = component_rows(comp);
  if (row_min < 0) return out;
  const int rows = std::max(2, static_cast<int>(std::lround(share * (row_max - row_min + 1))));
  const int first = top ? row_min : std::max(row_min, row_max - rows + 1);
  const int last = top ? std::min(row_max, row_min + rows - 1) : row_max;
  int col_lo = -1, col_hi = -1;
  double sum_col = 0.0, sum_row = 0.0, n = 0.0;
  for (int i = first; i <= last; ++i)
    for (int j = 0; j < comp.mask.cols; ++j) {
      if (!comp.mask.at<std::uint8_t>(i, j)) continue;
      const int col = ((comp.x0 + j) % spec.width_px + spec.width_px) % spec.width_px;
      band.at<std::uint8_t>(comp.y0 + i, col) = 255;
      if (col_lo < 0 || comp.x0 + j < col_lo) col_lo = comp.x0 + j;
      col_hi = std::max(col_hi, comp.x0 + j);
      sum_col += comp.x0 + j, sum_row += comp.y0 + i, n += 1.0;
    }
  if (n == 0.0) return out;
  out.area_px = n;
  out.bbox = cv::Rect(((col_lo % spec.width_px) + spec.width_px) % spec.width_px, comp.y0 + first, col_hi - col_lo + 1,
                      last - first + 1);
  out.col = std::fmod(sum_col / n + spec.width_px, static_cast<double>(spec.width_px));
  out.row = sum_row / n;
  out.azimuth_rad = spec.col_to_azimuth(out.col);
  out.elevation_rad = spec.row_to_elevation(out.row);
  return out;
}

int region_top_continued_row(const cv::Mat& mask, const cv::Mat& pano_bgr, const Region& r, const PanoramaSpec& spec,
                             int max_rows) {
  if (mask.type() != CV_8UC1 || mask.cols != spec.width_px || mask.rows != spec.height_px || pano_bgr.type() != CV_8UC3 ||
      pano_bgr.size() != mask.size())
    return -1;
  const Component comp = region_component(mask, r, 0);
  if (comp.mask.empty()) return -1;
  const int row_min = component_rows(comp).first;
  if (row_min < 0) return -1;
  // The columns of the region's top row, and its colour there (its top two rows, frame t).
  const int w = spec.width_px;
  int j_lo = -1, j_hi = -1;
  for (int j = 0; j < comp.mask.cols; ++j)
    if (comp.mask.at<std::uint8_t>(row_min, j)) {
      if (j_lo < 0) j_lo = j;
      j_hi = j;
    }
  auto pixel = [&](int row, int j) { return cv::Vec3d(pano_bgr.at<cv::Vec3b>(row, ((comp.x0 + j) % w + w) % w)); };
  cv::Vec3d top(0, 0, 0);
  double n = 0.0;
  for (int i = row_min; i <= std::min(comp.mask.rows - 1, row_min + 1); ++i)
    for (int j = 0; j < comp.mask.cols; ++j)
      if (comp.mask.at<std::uint8_t>(i, j)) top += pixel(comp.y0 + i, j), n += 1.0;
  top /= n;
  // Row by row upward: the row's pixels in those columns continue the object while their mean
  // colour is nearer the region's than that of the pixels just beside them (2 columns each side),
  // i.e. the object goes on above, unflagged, rather than the background.
  int rows = 0;
  for (int row = comp.y0 + row_min - 1; row >= 0 && rows < max_rows; --row, ++rows) {
    cv::Vec3d in(0, 0, 0), side(0, 0, 0);
    for (int j = j_lo; j <= j_hi; ++j) in += pixel(row, j);
    in /= static_cast<double>(j_hi - j_lo + 1);
    for (int k = 1; k <= 2; ++k) side += pixel(row, j_lo - k) + pixel(row, j_hi + k);
    side /= 4.0;
    if (!(cv::norm(in - top) < cv::norm(in - side))) break;
  }
  return comp.y0 + row_min - rows;
}

double region_median_width_rad(const cv::Mat& mask, const Region& r, const PanoramaSpec& spec) {
  if (mask.type() != CV_8UC1 || mask.cols != spec.width_px || mask.rows != spec.height_px) return 0.0;
  const Component comp = region_component(mask, r, 0);
  if (comp.mask.empty()) return 0.0;
  std::vector<int> widths;
  for (int i = 0; i < comp.mask.rows; ++i) {
    const int n = cv::countNonZero(comp.mask.row(i));
    if (n > 0) widths.push_back(n);
  }
  if (widths.empty()) return 0.0;
  std::nth_element(widths.begin(), widths.begin() + static_cast<std::ptrdiff_t>(widths.size() / 2), widths.end());
  return widths[widths.size() / 2] * spec.azimuth_step_rad();
}

}  // namespace panohead::perception
