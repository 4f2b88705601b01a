#include "panohead/perception/segmentation.hpp"

#include "order_stats.hpp"
#include "wrap_ops.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <chrono>
#include <limits>
#include <cmath>
#include <numeric>
#include <optional>
#include <opencv2/imgproc.hpp>

namespace panohead::perception {
namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

// Robust noise σ from absolute differences (1.4826 × their median: the MAD of zero-mean Gaussian
// noise), at least floor_sigma; with 16 samples or fewer, floor_sigma. Reorders abs_values.
double mad_sigma(std::vector<float>& abs_values, double floor_sigma) {
  if (abs_values.size() <= 16) return floor_sigma;
  return std::max(floor_sigma, 1.4826 * static_cast<double>(kth_smallest_nonnegative(abs_values, abs_values.size() / 2)));
}

int find_root(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}

// Per label of `labels` (n labels, 0 outside `rows`) over the pixels where `select` is set (empty: every labelled
// pixel): area, and on the outline of `region` (a 4-neighbour outside it; columns wrap) the pixel
// count and the summed edge across it (across_outline's projection) of frame t and of the
// background — the split tests' cue.
struct OutlineSums {
  std::vector<int> area, outline;
  std::vector<double> edge_cur, edge_bg;
};

OutlineSums outline_sums(const cv::Mat& labels, int n, std::pair<int, int> rows, const cv::Mat& select,
                         const cv::Mat& region, const EdgeImages& cur_edge, const EdgeImages& bg_edge) {
  const auto size = static_cast<std::size_t>(n);
  OutlineSums s{std::vector<int>(size, 0), std::vector<int>(size, 0), std::vector<double>(size, 0.0),
                std::vector<double>(size, 0.0)};
  const int w = labels.cols, h = labels.rows;
  for (int i = rows.first; i < rows.second; ++i) {
    const int* l = labels.ptr<int>(i);
    const auto* sel = select.empty() ? nullptr : select.ptr<std::uint8_t>(i);
    for (int j = 0; j < w; ++j) {
      if (!l[j] || (sel && !sel[j])) continue;
      const auto k = static_cast<std::size_t>(l[j]);
      ++s.area[k];
      const bool edge = (i > 0 && !region.at<std::uint8_t>(i - 1, j)) || (i + 1 < h && !region.at<std::uint8_t>(i + 1, j)) ||
                        !region.at<std::uint8_t>(i, j > 0 ? j - 1 : w - 1) || !region.at<std::uint8_t>(i, j + 1 < w ? j + 1 : 0);
      if (!edge) continue;
      ++s.outline[k];
      const auto [c, b] = across_outline(cur_edge, bg_edge, region, i, j);
      s.edge_cur[k] += c.projection;
      s.edge_bg[k] += b.projection;
    }
  }
  return s;
}

// Whether any of the n bytes is set (an OR over the row: vectorised, no early exit).
[[gnu::noinline]] bool any_set(const std::uint8_t* __restrict p, int n) {
  std::uint8_t any = 0;
  for (int j = 0; j < n; ++j) any |= p[j];
  return any != 0;
}

// First and one past the last row of a CV_8UC1 mask holding a set pixel (equal: none).
std::pair<int, int> set_rows(const cv::Mat& mask) {
  int first = mask.rows, last = -1;
  for (int i = 0; i < mask.rows; ++i)
    if (any_set(mask.ptr<std::uint8_t>(i), mask.cols)) first = std::min(first, i), last = i;
  return last < 0 ? std::pair{0, 0} : std::pair{first, last + 1};
}

// cv::connectedComponents(mask, labels, 8, CV_32S) on `rows` only, the rows that hold mask's set
// pixels (set_rows): the same components, labels 0 outside them; returns the label count.
int label_rows(const cv::Mat& mask, cv::Mat& labels, std::pair<int, int> rows) {
  labels.create(mask.size(), CV_32S);
  labels.rowRange(0, rows.first).setTo(0);
  labels.rowRange(rows.second, mask.rows).setTo(0);
  if (rows.first == rows.second) return 1;
  cv::Mat band = labels.rowRange(rows.first, rows.second);
  return cv::connectedComponents(mask.rowRange(rows.first, rows.second), band, 8, CV_32S);
}

// moving[j] = 255 where the region mask is set and the stored sample equals frame t within lim
// (NaN: not); branch-free on restrict pointers, so GCC vectorises it.
[[gnu::noinline]] void mark_copies(const float* __restrict cur, const float* __restrict stored, const std::uint8_t* __restrict region,
                                   std::uint8_t* __restrict moving, int n, float lim) {
  for (int j = 0; j < n; ++j) {
    const bool copy = (region[j] != 0) & (std::fabs(stored[j] - cur[j]) <= lim);
    moving[j] = copy ? 255 : moving[j];
  }
}

// The per-pixel tests below on restrict pointers (the uint8 output may otherwise alias the float
// inputs, and GCC then keeps the loops scalar): vectorised, the same operations per pixel.

// o[j] = 255 where x differs from both y and z: (x − y)², (x − z)² > thr2·(s2 + delta2·g2) (NaN: not).
[[gnu::noinline]] void differs_row(const float* __restrict x, const float* __restrict y, const float* __restrict z,
                                   const float* __restrict g2, std::uint8_t* __restrict o, int n, float thr2, float s2,
                                   float delta2) {
  for (int j = 0; j < n; ++j) {
    const float lim = thr2 * (s2 + delta2 * g2[j]);
    const float dy = x[j] - y[j], dz = x[j] - z[j];
    o[j] = (dy * dy > lim) & (dz * dz > lim) ? 255 : 0;
  }
}

// ch[j] = 0 where (c − p)² ≤ thr2·(sigma2 + delta2·g2), else 255 (NaN: changed).
[[gnu::noinline]] void changed_row(const float* __restrict c, const float* __restrict p, const float* __restrict g2,
                                   std::uint8_t* __restrict ch, int n, float thr2, float sigma2, float delta2) {
  for (int j = 0; j < n; ++j) {
    const float d = c[j] - p[j];
    ch[j] = d * d <= thr2 * (sigma2 + delta2 * g2[j]) ? 0 : 255;
  }
}

// Where usable and valid: sc = |r| / √(sigma2 + δ²·g2) (δ² = 0 where exact), m = 255 if sc > thr;
// elsewhere 0 (the score of an unused pixel is computed and dropped).
[[gnu::noinline]] void score_row(const float* __restrict r, const float* __restrict g2, const std::uint8_t* __restrict u,
                                 const std::uint8_t* __restrict v, const std::uint8_t* __restrict exact,
                                 float* __restrict sc, std::uint8_t* __restrict m, int n, float sigma2, float delta2,
                                 float thr) {
  for (int j = 0; j < n; ++j) {
    const bool use = (u[j] != 0) & (v[j] != 0);
    const float s = std::fabs(r[j]) / std::sqrt(sigma2 + (exact[j] ? 0.f : delta2) * g2[j]);
    sc[j] = use ? s : 0.f;
    m[j] = use & (s > thr) ? 255 : 0;
  }
}

// s = g where seen (in set), else NaN.
[[gnu::noinline]] void seen_row(const float* __restrict g, const std::uint8_t* __restrict in, float* __restrict s, int n) {
  for (int j = 0; j < n; ++j) {
    const float x = g[j];  // read unconditionally: a select, not a branch
    s[j] = in[j] ? x : std::numeric_limits<float>::quiet_NaN();
  }
}

// f = p with NaN (unseen) as 0, v = 255 where seen.
[[gnu::noinline]] void split_seen_row(const float* __restrict p, float* __restrict f, std::uint8_t* __restrict v, int n) {
  for (int j = 0; j < n; ++j) {
    const bool seen = p[j] == p[j];  // NaN ≠ NaN
    f[j] = seen ? p[j] : 0.f;
    v[j] = seen ? 255 : 0;
  }
}

// Whether a map's source row y falls inside [0, last] (NaN: not): in = 1 / 0, or v cleared where not.
[[gnu::noinline]] void row_inside(const float* __restrict y, std::uint8_t* __restrict in, int n, float last) {
  for (int j = 0; j < n; ++j) in[j] = (y[j] >= 0.f) & (y[j] <= last);
}
[[gnu::noinline]] void clear_outside_rows(const float* __restrict y, std::uint8_t* __restrict v, int n, float last) {
  for (int j = 0; j < n; ++j) v[j] = (y[j] >= 0.f) & (y[j] <= last) ? v[j] : 0;
}

struct Accum {
  double n = 0, sum_cos = 0, sum_sin = 0, sum_row = 0, solid = 0, score = 0;
  cv::Vec3d sum_bgr{}, sum_bgr2{};
  int min_x = 1 << 30, max_x = -1, min_y = 1 << 30, max_y = -1;
  bool seam = false;
};

}  // namespace

std::vector<std::pair<int, int>> batcher_network(int n) {
  // Batcher's odd–even merge sort on the next power of two; comparators that touch a padding slot
  // (≥ n, holding +∞) never swap and are dropped.
  std::vector<std::pair<int, int>> out;
  int size = 1;
  while (size < n) size <<= 1;
  for (int p = 1; p < size; p <<= 1)
    for (int k = p; k >= 1; k >>= 1)
      for (int j = k % p; j + k < size; j += 2 * k)
        for (int i = 0; i < std::min(k, size - j - k); ++i)
          if ((i + j) / (2 * p) == (i + j + k) / (2 * p) && i + j + k < n) out.emplace_back(i + j, i + j + k);
  return out;
}

void clean_mask(cv::Mat& mask, int close_px, int open_px) {
  // Only rows within close_px + open_px + 2 of a set pixel can change or reach one (the closing and
  // the opening each reach half their kernel, twice): farther rows stay 0, so the band of the rows
  // that hold the mask gives the whole panorama's result (most rows hold none).
  const auto [first, end] = set_rows(mask);
  if (first == end) return;
  const int margin = close_px + open_px + 2;
  cv::Mat band = mask.rowRange(std::max(0, first - margin), std::min(mask.rows, end + margin));
  const int pad = std::max(close_px, open_px) + 1;
  cv::Mat padded;
  cv::copyMakeBorder(band, padded, pad, pad, 0, 0, cv::BORDER_CONSTANT | cv::BORDER_ISOLATED, 0);
  cv::copyMakeBorder(padded, padded, 0, 0, pad, pad, cv::BORDER_WRAP);
  if (close_px > 1)
    cv::morphologyEx(padded, padded, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {close_px, close_px}));
  if (open_px > 1)
    cv::morphologyEx(padded, padded, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {open_px, open_px}));
  padded(cv::Rect(pad, pad, band.cols, band.rows)).copyTo(band);
}

void dilate_near_set(const cv::Mat& src, cv::Mat& dst, const cv::Mat& kernel) {
  CV_Assert(src.type() == CV_8UC1);
  const auto [first, end] = set_rows(src);
  if (dst.data != src.data) {
    dst.create(src.size(), CV_8UC1);
    dst.setTo(0);
  }
  if (first == end) return;
  // Rows farther than the kernel's height from a set pixel stay 0; the band's views read the rows
  // around it as cv::dilate's border (they hold 0 in src, as its constant border would).
  const int y0 = std::max(0, first - kernel.rows), y1 = std::min(src.rows, end + kernel.rows);
  cv::Mat out = dst.rowRange(y0, y1);
  cv::dilate(src.rowRange(y0, y1), out, kernel);
}

std::vector<Region> extract_regions(const cv::Mat& mask, const cv::Mat& score, const cv::Mat& bgr,
                                    const PanoramaSpec& spec, int min_area_px) {
  CV_Assert(mask.type() == CV_8UC1 && bgr.type() == CV_8UC3 && bgr.size() == mask.size());
  cv::Mat labels;
  const auto rows = set_rows(mask);
  const int n = label_rows(mask, labels, rows);
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  const int w = mask.cols;
  std::vector<char> on_seam(static_cast<std::size_t>(n), 0);
  for (int i = rows.first; i < rows.second; ++i) {
    const int l = labels.at<int>(i, 0);
    if (l == 0) continue;
    for (int di = -1; di <= 1; ++di) {
      const int ii = i + di;
      if (ii < 0 || ii >= mask.rows) continue;
      const int r = labels.at<int>(ii, w - 1);
      if (r == 0) continue;
      const int a = find_root(parent, l), b = find_root(parent, r);
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
      on_seam[static_cast<std::size_t>(l)] = on_seam[static_cast<std::size_t>(r)] = 1;
    }
  }
  std::vector<Accum> acc(static_cast<std::size_t>(n));
  const double da = spec.azimuth_step_rad(), de = spec.elevation_step_rad();
  // The columns' azimuth cosines and sines once (the same values), not per region pixel.
  std::vector<double> cos_az(static_cast<std::size_t>(w)), sin_az(cos_az.size());
  for (int j = 0; j < w; ++j) {
    const double az = spec.col_to_azimuth(j);
    cos_az[static_cast<std::size_t>(j)] = std::cos(az);
    sin_az[static_cast<std::size_t>(j)] = std::sin(az);
  }
  for (int i = rows.first; i < rows.second; ++i) {
    const int* lp = labels.ptr<int>(i);
    const auto* px = bgr.ptr<cv::Vec3b>(i);
    const float* sp = score.empty() ? nullptr : score.ptr<float>(i);
    const double e = spec.row_to_elevation(i);
    const double cos_e = std::cos(e);
    for (int j = 0; j < w; ++j) {
      if (lp[j] == 0) continue;
      const int root = find_root(parent, lp[j]);
      Accum& a = acc[static_cast<std::size_t>(root)];
      if (on_seam[static_cast<std::size_t>(lp[j])]) a.seam = true;
      a.n += 1;
      a.sum_cos += cos_az[static_cast<std::size_t>(j)];
      a.sum_sin += sin_az[static_cast<std::size_t>(j)];
      a.sum_row += i;
      a.solid += da * de * cos_e;
      if (sp) a.score += sp[j];
      const cv::Vec3d c(px[j][0], px[j][1], px[j][2]);
      a.sum_bgr += c;
      a.sum_bgr2 += c.mul(c);
      // Regions across the seam get columns unwrapped to the right of it for their bounding box.
      a.min_y = std::min(a.min_y, i);
      a.max_y = std::max(a.max_y, i);
    }
  }
  // Second pass: bounding boxes (need the seam flag of the merged region first).
  for (int i = rows.first; i < rows.second; ++i) {
    const int* lp = labels.ptr<int>(i);
    for (int j = 0; j < w; ++j) {
      if (lp[j] == 0) continue;
      Accum& a = acc[static_cast<std::size_t>(find_root(parent, lp[j]))];
      const int x = (a.seam && j < w / 2) ? j + w : j;
      a.min_x = std::min(a.min_x, x);
      a.max_x = std::max(a.max_x, x);
    }
  }
  std::vector<Region> out;
  for (int l = 1; l < n; ++l) {
    const Accum& a = acc[static_cast<std::size_t>(l)];
    if (a.n < std::max(1, min_area_px)) continue;
    Region r;
    r.azimuth_rad = std::atan2(a.sum_sin, a.sum_cos);
    r.row = a.sum_row / a.n;
    r.col = spec.azimuth_to_col(r.azimuth_rad);
    r.elevation_rad = spec.row_to_elevation(r.row);
    r.area_px = a.n;
    r.solid_angle_sr = a.solid;
    r.bbox = cv::Rect(a.min_x, a.min_y, a.max_x - a.min_x + 1, a.max_y - a.min_y + 1);
    r.motion = a.score / a.n;
    const cv::Vec3d mean = a.sum_bgr / a.n;
    const cv::Vec3d var = a.sum_bgr2 / a.n - mean.mul(mean);
    r.rgb_mean = cv::Vec3d(mean[2], mean[1], mean[0]);
    r.rgb_var = cv::Vec3d(std::max(0.0, var[2]), std::max(0.0, var[1]), std::max(0.0, var[0]));
    out.push_back(r);
  }
  return out;
}

MotionSegmenter::MotionSegmenter(PanoramaSpec spec, cv::Mat valid, SegmentationConfig config)
    : spec_(spec), valid_(std::move(valid)), config_(config) {
  CV_Assert(valid_.type() == CV_8UC1 && valid_.rows == spec_.height_px && valid_.cols == spec_.width_px);
  config_.motion.wrap_x = true;
  config_.history_frames = std::clamp(config_.history_frames, 1, 15);
  config_.min_history = std::clamp(config_.min_history, 1, config_.history_frames);
  sorting_network_ = batcher_network(config_.history_frames);
  everywhere_ = cv::Mat(valid_.size(), CV_8UC1, cv::Scalar(1));
}

void MotionSegmenter::reset() {
  stack_.clear();
  held_.release();
  held_age_.release();
  last_gray_.release();
  last_noise_sigma_ = 0.0;
  frames_since_carry_ = kNeverCarried;
  exact_ = false;
  seed_ = {};
}

namespace {
constexpr float kUnseen = std::numeric_limits<float>::quiet_NaN();
}  // namespace

EdgeImages edge_images(const cv::Mat& img) { return edge_images(img, {0, img.rows}); }

EdgeImages edge_images(const cv::Mat& img, std::pair<int, int> rows) {
  // cv::patchNaNs, not setTo(0, z != z): OpenCV's compare never matches NaN, so that mask was
  // empty and a NaN's Sobel poisoned every outline sum it touched (the region was never a ghost).
  // wrap_sobel's padded copy made once for both gradients (and patched there, not in a clone), of
  // `rows` and the row on either side (the 3×3 Sobel's reach; replicated at the panorama's edges).
  EdgeImages e;
  e.dx = cv::Mat::zeros(img.size(), CV_32FC1);
  e.dy = cv::Mat::zeros(img.size(), CV_32FC1);
  e.magnitude = cv::Mat::zeros(img.size(), CV_32FC1);
  if (rows.first >= rows.second) return e;
  constexpr int kPad = 2;
  const int r0 = std::max(0, rows.first - 1), r1 = std::min(img.rows, rows.second + 1);
  cv::Mat padded, gx, gy;
  cv::copyMakeBorder(img.rowRange(r0, r1), padded, 0, 0, kPad, kPad, cv::BORDER_WRAP | cv::BORDER_ISOLATED);
  cv::patchNaNs(padded, 0.0);
  cv::Sobel(padded, gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(padded, gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  const cv::Rect inner(kPad, rows.first - r0, img.cols, rows.second - rows.first);
  cv::Mat dx = e.dx.rowRange(rows.first, rows.second), dy = e.dy.rowRange(rows.first, rows.second);
  cv::Mat magnitude = e.magnitude.rowRange(rows.first, rows.second);
  gx(inner).copyTo(dx);
  gy(inner).copyTo(dy);
  cv::magnitude(dx, dy, magnitude);
  return e;
}

namespace {
// Projects the edge at (row, col) on the outline's normal (nx, ny), |n| = n (0: no normal).
OutlineEdge project_edge(const EdgeImages& e, float nx, float ny, float n, int row, int col) {
  if (n == 0.f) {
    const float m = e.magnitude.at<float>(row, col);
    return {m, m};
  }
  const float gx = e.dx.at<float>(row, col), gy = e.dy.at<float>(row, col);
  return {(std::fabs(gx) * std::fabs(nx) + std::fabs(gy) * std::fabs(ny)) / n, std::fabs(gx * nx + gy * ny) / n};
}
}  // namespace

std::pair<OutlineEdge, OutlineEdge> across_outline(const EdgeImages& cur, const EdgeImages& bg, const cv::Mat& region,
                                                   int row, int col) {
  const int w = region.cols, h = region.rows;
  const auto in = [&](int i, int j) -> float {
    return i < 0 || i >= h || region.at<std::uint8_t>(i, (j + w) % w) ? 1.f : 0.f;
  };
  const int i = row, j = col;
  const float nx = (in(i - 1, j + 1) + 2 * in(i, j + 1) + in(i + 1, j + 1)) - (in(i - 1, j - 1) + 2 * in(i, j - 1) + in(i + 1, j - 1));
  const float ny = (in(i + 1, j - 1) + 2 * in(i + 1, j) + in(i + 1, j + 1)) - (in(i - 1, j - 1) + 2 * in(i - 1, j) + in(i - 1, j + 1));
  const float n = std::sqrt(nx * nx + ny * ny);
  return {project_edge(cur, nx, ny, n, row, col), project_edge(bg, nx, ny, n, row, col)};
}

OutlineEdge across_outline(const EdgeImages& e, const cv::Mat& region, int row, int col) {
  return across_outline(e, e, region, row, col).first;
}

std::vector<Region> MotionSegmenter::process(const cv::Mat& pano_bgr, const Eigen::Matrix3d& r_base_rig, bool known_pose,
                                             SegmentationStats* stats) {
  CV_Assert(pano_bgr.type() == CV_8UC3 && pano_bgr.rows == spec_.height_px && pano_bgr.cols == spec_.width_px);
  auto t0 = std::chrono::steady_clock::now();
  cv::Mat gray8, gray;
  cv::cvtColor(pano_bgr, gray8, cv::COLOR_BGR2GRAY);
  gray8.convertTo(gray, CV_32F);
  wrap_gradient_energy(gray, gradient_noise_);  // |∇I|², for the misregistration term
  cv::Mat seen_gray(gray.size(), CV_32FC1);
  for (int i = 0; i < gray.rows; ++i) seen_row(gray.ptr<float>(i), valid_.ptr<std::uint8_t>(i), seen_gray.ptr<float>(i), gray.cols);

  std::vector<Region> regions;
  if (last_gray_.empty()) {
    mask_ = cv::Mat::zeros(gray.size(), CV_8UC1);
    score_ = cv::Mat::zeros(gray.size(), CV_32FC1);
    stack_.push_front({seen_gray, cv::Mat::zeros(gray.size(), CV_8UC1)});
    held_ = seen_gray.clone();
    held_age_ = cv::Mat::zeros(gray.size(), CV_8UC1);
    last_gray_ = seen_gray;
    last_pose_ = r_base_rig;
    last_known_ = known_pose;
    return regions;
  }

  cv::Mat output_at_last = mask_;  // frame t−1's output (its movers), carried into frame t below
  // 1. Ego-motion prediction t−1 → t: d_prev = R_BR(prev)ᵀ · R_BR(cur) · d_cur for a static direction.
  cv::Mat ex, ey;
  const bool predict = known_pose && last_known_;
  if (stats) stats->have_prediction = predict;
  ego_warp_maps(spec_, predict ? Eigen::Matrix3d(last_pose_.transpose() * r_base_rig) : Eigen::Matrix3d::Identity(), ex, ey);
  cv::Mat prev_filled(last_gray_.size(), CV_32FC1), prev_valid(last_gray_.size(), CV_8UC1);
  for (int i = 0; i < last_gray_.rows; ++i)
    split_seen_row(last_gray_.ptr<float>(i), prev_filled.ptr<float>(i), prev_valid.ptr<std::uint8_t>(i), last_gray_.cols);
  // cv::remap(INTER_LINEAR) of the image and cv::remap(INTER_NEAREST) of its mask, both
  // BORDER_WRAP (rows wrap too: the mask is cleared where the map leaves the rows, below, but the
  // fit's pyramid still reads those samples), in one pass with the map decoded once.
  cv::Mat warped, warped_valid, ego_xy, ego_frac, ego_near, ego_no_frac;
  cv::convertMaps(ex, ey, ego_xy, ego_frac, CV_16SC2, false);
  cv::convertMaps(ex, ey, ego_near, ego_no_frac, CV_16SC2, true);
  carry_stack_frames({&prev_filled, 1}, {&warped, 1}, {&prev_valid, 1}, {&warped_valid, 1}, ego_xy, ego_frac, ego_near,
                     everywhere_, 1.f, 0.f);
  {
    const auto last = static_cast<float>(ey.rows - 1);
    for (int i = 0; i < ey.rows; ++i) clear_outside_rows(ey.ptr<float>(i), warped_valid.ptr<std::uint8_t>(i), ey.cols, last);
  }
  cv::Mat joint;
  cv::bitwise_and(valid_, warped_valid, joint);
  if (config_.valid_erode_px > 0)
    cv::erode(joint, joint, cv::getStructuringElement(cv::MORPH_RECT, {2 * config_.valid_erode_px + 1, 2 * config_.valid_erode_px + 1}));
  if (stats) stats->ego_ms += elapsed_ms(t0);

  // 2. Residual dominant motion and illumination on top of the prediction.
  t0 = std::chrono::steady_clock::now();
  Motion2dResult fit = estimate_dominant_motion(warped, gray, joint, config_.motion, seed_);
  if (!fit.ok) {
    // Too little texture to fit (e.g. a dark frame): compensate only the prediction rather than guess.
    fit.model = AffineIllum{};
    fit.sigma = config_.motion.min_sigma;
  }
  seed_ = fit.model;
  if (stats) {
    stats->dominant_ms += elapsed_ms(t0);
    stats->dominant = fit;
  }

  // 3. Carry the stack into frame t: total map M(p) ≈ E(p) + u(p) (E is locally a near-translation, so
  //    the composition error is (J_E − I)·u, hundredths of a pixel), then the photometric change.
  t0 = std::chrono::steady_clock::now();
  const double cx = (gray.cols - 1) / 2.0, cy = (gray.rows - 1) / 2.0;
  for (int i = 0; i < ex.rows; ++i) {
    float* mx = ex.ptr<float>(i);
    float* my = ey.ptr<float>(i);
    for (int j = 0; j < ex.cols; ++j) {
      const auto f = fit.model.flow(j, i, cx, cy);
      mx[j] += static_cast<float>(f.x);
      my[j] += static_cast<float>(f.y);
    }
  }
  // A carry below kNoMotionPx everywhere (a still head: the fit measures only noise) leaves the
  // stack where it is, rather than blurring it with one more interpolation per frame.
  constexpr double kNoMotionPx = 0.05;
  double max_flow_px = 0.0;
  for (int i = 0; i < ex.rows; i += std::max(1, ex.rows - 1))
    for (int j = 0; j < ex.cols; j += std::max(1, ex.cols - 1))
      max_flow_px = std::max({max_flow_px, std::fabs(static_cast<double>(ex.at<float>(i, j)) - j),
                                std::fabs(static_cast<double>(ey.at<float>(i, j)) - i)});
  // The corners bound an affine flow; a prediction's map is checked everywhere.
  bool still = max_flow_px <= kNoMotionPx;
  if (still && predict) {
    for (int i = 0; i < ex.rows && still; ++i) {
      const float* mx = ex.ptr<float>(i);
      const float* my = ey.ptr<float>(i);
      for (int j = 0; j < ex.cols; ++j)
        if (std::fabs(mx[j] - static_cast<float>(j)) > kNoMotionPx || std::fabs(my[j] - static_cast<float>(i)) > kNoMotionPx) {
          still = false;
          break;
        }
    }
  }
  const auto g1 = static_cast<float>(1.0 + fit.model.gain), off = static_cast<float>(fit.model.offset);
  const bool same_light = std::fabs(g1 - 1.f) < 1e-3f && std::fabs(off) < 0.1f;
  cv::Mat inside_rows;  // where the map's row falls inside the panorama (columns wrap, rows do not)
  if (!still) {
    inside_rows.create(ey.size(), CV_8UC1);
    const auto last = static_cast<float>(ey.rows - 1);
    for (int i = 0; i < ey.rows; ++i) row_inside(ey.ptr<float>(i), inside_rows.ptr<std::uint8_t>(i), ey.cols, last);
  }
  // cv::remap converts float maps to its fixed-point form on every call; converting once for the
  // whole stack (same rounding, so the same samples) saves that per entry.
  cv::Mat lin_xy, lin_frac, near_xy, no_frac;
  if (!still) {  // the stack holds at least frame t−1 here
    cv::convertMaps(ex, ey, lin_xy, lin_frac, CV_16SC2, false);
    cv::convertMaps(ex, ey, near_xy, no_frac, CV_16SC2, true);
    // The whole stack and the held background (the last value seen at each pixel while not moving,
    // and its age in frames: same map, same photometry) in one pass (each pixel's taps decoded
    // once), into the buffers they held before the last carry (the stack's front is last_gray_: its
    // buffer is not written).
    const std::size_t n = stack_.size();
    std::array<cv::Mat, 16> gray_src, mask_src;  // history_frames ≤ 15, + the held background
    CV_Assert(n + 1 <= gray_src.size());
    if (carry_gray_.size() < n + 1) carry_gray_.resize(n + 1), carry_mask_.resize(n + 1);
    for (std::size_t k = 0; k < n; ++k) gray_src[k] = stack_[k].gray, mask_src[k] = stack_[k].moving;
    gray_src[n] = held_, mask_src[n] = held_age_;
    carry_stack_frames({gray_src.data(), n + 1}, {carry_gray_.data(), n + 1}, {mask_src.data(), n + 1},
                       {carry_mask_.data(), n + 1}, lin_xy, lin_frac, near_xy, inside_rows, g1, off);
    for (std::size_t k = 0; k < n; ++k) std::swap(stack_[k].gray, carry_gray_[k]), std::swap(stack_[k].moving, carry_mask_[k]);
    std::swap(held_, carry_gray_[n]), std::swap(held_age_, carry_mask_[n]);
  }
  cv::Mat moved;
  for (auto& entry : stack_) {
    if (!still || same_light) continue;  // carried above, or nothing changed
    moved = entry.gray;
    entry.gray.create(moved.size(), CV_32FC1);
    for (int i = 0; i < moved.rows; ++i) {
      const float* src = moved.ptr<float>(i);
      float* dst = entry.gray.ptr<float>(i);
      for (int j = 0; j < moved.cols; ++j) dst[j] = g1 * src[j] + off;
    }
  }
  if (!still) {  // t−1's output moves with the stack too (a region half in it was a mover then)
    cv::Mat carried_output;
    cv::remap(output_at_last, carried_output, near_xy, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_WRAP);
    output_at_last = carried_output;
  } else if (!same_light) {
    held_ = held_ * g1 + off;
  }

  // Bootstrap at the third frame: the two stored frames were taken before any decision, so their
  // moving masks are empty and a mover seen in them would enter the first medians (a ghost that
  // trails it). Three-frame differencing labels all three: a pixel of frame k moves if it differs
  // from both other frames. The stored frames get those masks (dilated, as a decision's would be),
  // and frame t is decided against the still samples of the two, by the tests below.
  const bool bootstrap = config_.bootstrap && stack_.size() == 2 && config_.min_history > 2;
  // Exactly registered: no stored sample (stack, held background) was carried, so the alignment
  // tolerance δ and the parallax test model an error that is not there; they hid a thin mover over
  // its own stored copy (case 3's arm: its edges are most of its pixels). Not at the bootstrap,
  // whose two-sample decision relies on δ (with δ = 0 case 2's frame 2 had no decision on its
  // persons, whose samples then entered the held background as still).
  frames_since_carry_ = still ? std::min(frames_since_carry_ + 1, kNeverCarried) : 0;
  const bool still_head = frames_since_carry_ > std::max(config_.history_frames, config_.held_background_frames);
  exact_ = config_.exact_when_still && !bootstrap && still_head;
  // The robust σ of frame t − stored t−1 for the three-frame tests below, computed once per frame
  // and only when one of them runs (stored t−1 does not change until the frame is stored).
  std::optional<double> sigma_d_once;
  const auto sigma_d = [&] {
    if (!sigma_d_once) sigma_d_once = difference_sigma(seen_gray);
    return *sigma_d_once;
  };
  if (bootstrap) label_first_frames(seen_gray, sigma_d());
  else if (config_.relabel_by_differencing && stack_.size() >= 2) relabel_missed_movers(seen_gray, sigma_d());

  // 4. Background median (selective) and normalised residual.
  cv::Mat residual_mask;  // the bootstrap frame's residual mask before the ghost and static tests
  score_ = cv::Mat::zeros(gray.size(), CV_32FC1);
  mask_ = cv::Mat::zeros(gray.size(), CV_8UC1);
  cv::Mat background(gray.size(), CV_32FC1, cv::Scalar(kUnseen));
  double noise_sigma = config_.motion.min_sigma;  // robust σ of cur − background (grey levels)
  bool illumination_event = false;
  const bool decided = static_cast<int>(stack_.size()) >= config_.min_history || bootstrap;
  exact_px_.create(gray.size(), CV_8UC1);
  exact_px_.setTo(0);
  if (decided) {
    cv::Mat residual(gray.size(), CV_32FC1, cv::Scalar(0)), usable(gray.size(), CV_8UC1, cv::Scalar(0));
    // Per-pixel medians of ≤ 15 samples, a row at a time: the still samples (and, where fewer than
    // min_history are still, all samples) go into per-slot rows with +∞ for the missing ones, a
    // Batcher sorting network orders every column at once (branch-free min/max over the row,
    // vectorised), and each pixel reads its median at its own sample count.
    // The network is built for history_frames slots: slots past the stack's current size hold +∞.
    const std::size_t slots = static_cast<std::size_t>(config_.history_frames), w = static_cast<std::size_t>(gray.cols);
    constexpr float kInf = std::numeric_limits<float>::infinity();
    median_still_.resize(slots * w);
    median_all_.resize(slots * w);
    median_n_still_.resize(w);
    median_n_all_.resize(w);
    const int need = bootstrap ? 1 : config_.min_history;
    const int held_max = config_.held_background_frames;
    int* const n_all = median_n_all_.data();
    int* const n_still = median_n_still_.data();
    for (int i = 0; i < gray.rows; ++i) {
      std::fill(median_n_still_.begin(), median_n_still_.end(), 0);
      std::fill(median_n_all_.begin(), median_n_all_.end(), 0);
      // The network moved values into every slot on the previous row: reset the unused ones.
      std::fill(median_still_.begin() + static_cast<std::ptrdiff_t>(stack_.size() * w), median_still_.end(), kInf);
      for (std::size_t k = 0; k < stack_.size(); ++k) {
        const float* v = stack_[k].gray.ptr<float>(i);
        const std::uint8_t* moving = stack_[k].moving.ptr<std::uint8_t>(i);
        float* still_row = median_still_.data() + k * w;
        // Branch-free loops through local pointers: GCC vectorises these, not a fused one. The
        // all-samples rows are filled below, only if a pixel of the row reads them.
        for (std::size_t j = 0; j < w; ++j) {
          const float x = v[j];
          n_all[j] += x == x ? 1 : 0;  // NaN = unseen
        }
        for (std::size_t j = 0; j < w; ++j) {
          const float x = v[j];
          const std::int32_t mv = moving[j];
          const bool sample_still = x == x && mv == 0;
          still_row[j] = sample_still ? x : kInf;
          n_still[j] += sample_still ? 1 : 0;
        }
      }
      const float* c = seen_gray.ptr<float>(i);
      // Sort a buffer only if some pixel of the row reads it (mostly only the still one does; a
      // pixel with too few still samples reads the held background while it is young enough).
      const float* hp = held_.ptr<float>(i);
      const std::uint8_t* ha = held_age_.ptr<std::uint8_t>(i);
      const auto held_usable = [&](std::size_t j) { return held_max > 0 && hp[j] == hp[j] && ha[j] <= held_max; };
      bool read_still = false, read_all = false;
      for (std::size_t j = 0; j < w; ++j) {
        if (!(c[j] == c[j])) continue;
        if (median_n_still_[j] >= need) read_still = true;
        else if (median_n_all_[j] >= need && !bootstrap && !held_usable(j)) read_all = true;
      }
      if (read_all) {
        std::fill(median_all_.begin() + static_cast<std::ptrdiff_t>(stack_.size() * w), median_all_.end(), kInf);
        for (std::size_t k = 0; k < stack_.size(); ++k) {
          const float* v = stack_[k].gray.ptr<float>(i);
          float* all_row = median_all_.data() + k * w;
          for (std::size_t j = 0; j < w; ++j) {
            const float x = v[j];
            all_row[j] = x == x ? x : kInf;
          }
        }
      }
      for (float* buf : {read_still ? median_still_.data() : nullptr, read_all ? median_all_.data() : nullptr}) {
        if (!buf) continue;
        for (const auto& [a, b] : sorting_network_) {
          float* ra = buf + static_cast<std::size_t>(a) * w;
          float* rb = buf + static_cast<std::size_t>(b) * w;
          for (std::size_t j = 0; j < w; ++j) {
            const float lo = std::min(ra[j], rb[j]), hi = std::max(ra[j], rb[j]);
            ra[j] = lo;
            rb[j] = hi;
          }
        }
      }
      float* r = residual.ptr<float>(i);
      float* bg = background.ptr<float>(i);
      auto* u = usable.ptr<std::uint8_t>(i);
      auto* exact_row = exact_px_.ptr<std::uint8_t>(i);
      for (std::size_t j = 0; j < w; ++j) {
        if (!(c[j] == c[j])) continue;
        const bool use_still = median_n_still_[j] >= need;
        const int n = use_still ? median_n_still_[j] : median_n_all_[j];
        if (n < need || (bootstrap && !use_still)) continue;  // bootstrap: moving in both stored frames
        // Too few still samples (a wide or slow mover covered the pixel in most stored frames, or
        // an object stopped there): the value last seen there while still, if it is at most
        // held_background_frames old; only after that the median of all samples (which learns a
        // stopped object, and an object that is wider than its motion over N frames, too).
        if (!use_still && held_usable(j)) {
          bg[j] = hp[j];
          r[j] = c[j] - hp[j];
          u[j] = 1;
          continue;
        }
        // Exact only against confirmed still samples: the fallbacks stand in for a pixel a mover
        // covered and may hold its copy (a mover missed at the bootstrap, in the held value), whose
        // edge δ = 0 flags past, so the ghost tests no longer recognise it (docs/perception.md, c3on).
        exact_row[j] = exact_ && use_still ? 255 : 0;
        const float* sorted = (use_still ? median_still_.data() : median_all_.data()) + j;
        const auto at = [&](int k) { return sorted[static_cast<std::size_t>(k) * w]; };
        const float med = n % 2 ? at(n / 2) : 0.5f * (at(n / 2 - 1) + at(n / 2));
        bg[j] = med;
        r[j] = c[j] - med;
        u[j] = 1;
      }
    }
    std::vector<float>& scratch = sigma_samples_;
    scratch.clear();
    for (int i = 0; i < gray.rows; i += 2) {
      const float* r = residual.ptr<float>(i);
      const auto* u = usable.ptr<std::uint8_t>(i);
      for (int j = 0; j < gray.cols; j += 2)
        if (u[j]) scratch.push_back(std::fabs(r[j]));
    }
    double& sigma = noise_sigma;
    sigma = mad_sigma(scratch, sigma);
    const auto sigma2 = static_cast<float>(sigma * sigma);
    const auto delta2 = static_cast<float>(config_.misregistration_px * config_.misregistration_px);
    const auto thr = static_cast<float>(config_.threshold);
    for (int i = 0; i < gray.rows; ++i)
      score_row(residual.ptr<float>(i), gradient_noise_.ptr<float>(i), usable.ptr<std::uint8_t>(i), joint.ptr<std::uint8_t>(i),
                exact_px_.ptr<std::uint8_t>(i), score_.ptr<float>(i), mask_.ptr<std::uint8_t>(i), gray.cols, sigma2, delta2, thr);
    // Lighting event: the median |frame − background| is taken over the whole panorama, so a
    // mover covering a share q < ½ of it can raise σ only to the 0.5/(1 − q) quantile of the
    // static pixels' residual — 2× at q ≈ 0.4 for Gaussian noise. A jump beyond
    // illumination_event_ratio means most of the view changed at once (a lamp switched on or
    // off), which the global gain/offset of the fit did not capture: a background of the old light
    // is no reference for motion in that frame (lighting_change frame 28: the head under the lamp,
    // lit from a new direction, no gain/offset/slope window fits it). No region is reported; the
    // next frames are decided as usual (what stays changed is static by then).
    const bool event = config_.illumination_event_ratio > 0 && last_noise_sigma_ > 0 &&
                       sigma > config_.illumination_event_ratio * last_noise_sigma_;
    last_noise_sigma_ = sigma;
    illumination_event = event;
    if (config_.parallax_px > 0) suppress_misregistration(seen_gray, background, sigma, mask_);
    if (config_.shadow_ncc > 0) suppress_illumination(seen_gray, background, mask_);
    if (config_.illumination_window_px > 1) suppress_local_illumination(seen_gray, background, sigma, mask_);
    if (bootstrap && config_.bootstrap_difference_mask) residual_mask = mask_.clone();
  }
  cv::Mat ghosts, fused_ghosts;
  EdgeImages cur_edge, bg_edge;
  // The ghost, split and static tests below take their regions (subsets of this mask) from it.
  cv::Mat changed;
  if (!stack_.empty() && cv::countNonZero(mask_) > 0) changed = changed_since_last(seen_gray, noise_sigma);
  if (config_.ghost_edge_ratio > 0 && cv::countNonZero(mask_) > 0) {
    clean_mask(mask_, config_.close_px, config_.open_px);
    // The ghost tests read the edges at pixels of this mask and, for the new-edge test's 3×3
    // maximum, the row on either side.
    const auto [first, end] = set_rows(mask_);
    const std::pair rows{std::max(0, first - 1), std::min(mask_.rows, end + 1)};
    cur_edge = edge_images(seen_gray, rows);
    bg_edge = edge_images(background, rows);
    ghosts = remove_ghosts(cur_edge, bg_edge, mask_);
  }
  if (config_.ghost_edge_ratio > 0 && !stack_.empty() && cv::countNonZero(mask_) > 0) {
    if (cur_edge.magnitude.empty()) {
      cur_edge = edge_images(seen_gray);
      bg_edge = edge_images(background);
    }
    fused_ghosts = remove_fused_ghosts(changed, cur_edge, bg_edge, mask_);
  }
  // A mover fused to a ghost larger than itself (its own copy, which the first frames stored as
  // still, a few pixels behind) makes the whole region fail the outline test: split such a region
  // like a fused ghost and keep what has its outline in frame t (stored like fused ghosts: the
  // parts split off are not absorbed). Not at the bootstrap frame: its background has holes where
  // both stored frames were moving, whose borders are strong outlines in it (unseen = 0).
  if (config_.ghost_edge_ratio > 0 && config_.static_change_share > 0 && !bootstrap && !ghosts.empty() &&
      !stack_.empty() && cv::countNonZero(ghosts) > 0) {
    cv::Mat parts = rescue_movers_from_ghosts(changed, cur_edge, bg_edge, ghosts, mask_);
    if (!parts.empty()) {
      if (fused_ghosts.empty()) fused_ghosts = parts;
      else cv::bitwise_or(fused_ghosts, parts, fused_ghosts);
    }
  }
  // A ghost is the place an object left: once it left, frame t there equals t−1 (static), and at
  // the frame it leaves t−1 still equals the background (the object). A part that differs from
  // t−1, t−2 and the background while t−1 differed from the background too is moving now: an arm
  // swinging back over its own stored copy (hil.eval case 3), whose region the outline test drops.
  if (config_.ghost_moving_now && !bootstrap && !ghosts.empty() && !changed.empty() && stack_.size() >= 2 &&
      cv::countNonZero(ghosts) > 0) {
    cv::Mat parts = rescue_moving_now_from_ghosts(seen_gray, background, changed, sigma_d(), ghosts, mask_);
    if (!parts.empty()) {
      if (fused_ghosts.empty()) fused_ghosts = parts;
      else cv::bitwise_or(fused_ghosts, parts, fused_ghosts);
    }
  }
  // A changed ghost whose inside holds edges that neither the background nor t−1 has there is a
  // mover over its own stored copy (case 3's arm swinging back: its sides lie on the copy's, but its
  // end and shading edges at t are new); the place an object left shows what was behind it (a
  // texture there is new too: its horizontal stripes are excused, not every texture; c3inner).
  if (config_.ghost_new_edge_ratio > 0 && config_.ghost_edge_ratio > 0 && config_.static_change_share > 0 &&
      !bootstrap && !ghosts.empty() && !stack_.empty() && cv::countNonZero(ghosts) > 0)
    keep_ghosts_with_new_edges(changed, cur_edge, bg_edge, noise_sigma, ghosts, mask_);
  if (!ghosts.empty()) dilate_near_set(ghosts, ghosts, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  // Static regions leave the output but stay out of the background (they are stored as moving):
  // a mover that only paused (an oscillation's turning point) must not be learnt, and one that
  // stopped is learnt by the median's fallback in ≈ N/2 frames, silently.
  cv::Mat stopped;
  if (config_.static_change_share > 0 && !stack_.empty() && cv::countNonZero(mask_) > 0)
    stopped = remove_static_regions(changed, mask_, output_at_last);
  if (stats) stats->residual_ms += elapsed_ms(t0);

  t0 = std::chrono::steady_clock::now();
  close_output_mask(mask_);
  cv::Mat output_mask;  // frames 1 and 2's output where it differs from mask_ (which is stored)
  if (!illumination_event && bootstrap && config_.bootstrap_difference_mask && decided) {
    output_mask = bootstrap_output(seen_gray, background, residual_mask, changed, noise_sigma, sigma_d(), output_at_last);
    regions = extract_regions(output_mask, score_, pano_bgr, spec_, config_.min_area_px);
  } else if (!illumination_event && config_.bootstrap && config_.bootstrap_second_frame && stack_.size() == 1) {
    output_mask = second_frame_output(seen_gray, sigma_d());
    regions = extract_regions(output_mask, score_, pano_bgr, spec_, config_.min_area_px);
  } else if (!illumination_event) {
    // Regions down to min_partner_area_px: the pipeline keeps those below min_area_px only as the
    // stereo partner of a region of at least min_area_px in the other camera. Only on a head still
    // as long as exact mode asks (a thin mover's still copy stored in one view): under a moving head
    // the carry's small residues pair up (hil.eval at 640×480, head_moves_static_scene: 8.3 → 36.1 FP
    // frames/100). Not in the first frames, whose differencing labels split a mover into pieces
    // (near_static_far_mover frame 2: the far walker's head, 26 px, paired with its 37 px piece).
    const int min_area_px =
        bootstrap || !still_head ? config_.min_area_px : std::min(config_.min_area_px, config_.min_partner_area_px);
    regions = extract_regions(mask_, score_, pano_bgr, spec_, min_area_px);
  }
  if (stats) {
    stats->noise_sigma = decided ? noise_sigma : 0.0;
    stats->illumination_event = illumination_event;
  }
  // The frame joins the stack with its moving pixels marked (dilated: object borders are blurred).
  cv::Mat stored_mask;
  if (config_.moving_dilate_px > 0) {
    const int k = 2 * config_.moving_dilate_px + 1;
    dilate_near_set(mask_, stored_mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
  } else {
    stored_mask = mask_.clone();
  }
  // A lighting event reports nothing: the output mask (debug images, the annotated video, the next
  // frame's "was a mover at t−1") says so too; the stack still marks what was flagged.
  if (illumination_event) mask_.setTo(0);
  // The first frames' outputs are not stored: the stored frames' labels and frame 2's stored mask
  // stay the bootstrap's decision (storing the difference mask moved later frames: near_static frame 4).
  if (!output_mask.empty()) mask_ = output_mask;
  // A slow mover overlaps its own earlier positions, and stored frames that did not flag all of it
  // (the bootstrap's differencing, or a partial region) hold that part as still: the next medians
  // then pull its region back toward where it was. Inside a region found at t, a stored sample
  // that equals frame t (within threshold·σ) is taken for the mover's copy and relabelled moving,
  // so the background there comes from the other samples (a background sample that matches the
  // mover by chance is lost too; the mover is not detectable against it there anyway).
  {
    const auto lim = static_cast<float>(config_.threshold * noise_sigma);
    for (int i = 0; i < seen_gray.rows; ++i) {
      const std::uint8_t* sm = stored_mask.ptr<std::uint8_t>(i);
      if (!any_set(sm, seen_gray.cols)) continue;  // most rows hold no region
      for (auto& entry : stack_)
        mark_copies(seen_gray.ptr<float>(i), entry.gray.ptr<float>(i), sm, entry.moving.ptr<std::uint8_t>(i), seen_gray.cols, lim);
    }
  }
  if (!stopped.empty()) cv::bitwise_or(stored_mask, stopped, stored_mask);
  // Fused ghosts leave the output but are not absorbed: on a mover whose interior repeats with its
  // motion (a checkered shirt moving by its period, hil.eval case 2) the split can take the mover's
  // interior for the place it left, and absorbing that puts the mover into every stored frame and
  // the held background, a ghost that then trails it. Stored as moving, a true fused ghost is split
  // off again while it lasts and is learnt by the fallbacks (held background, then the median of
  // all samples), as a stopped object is.
  if (!fused_ghosts.empty()) cv::bitwise_or(stored_mask, fused_ghosts, stored_mask);
  // A ghost is absorbed only once it is static (changed since t−1 in fewer than
  // static_change_share of its pixels): a mover whose outline the background also holds (its own
  // copy a few pixels behind, e.g. a striped body moving along its stripes, which its first frames
  // took in) passes the outline test too, and absorbing it writes it into every stored frame — the
  // next frame's background then holds it again, one step behind. A changed ghost leaves the
  // output and is stored as moving; a true one is absorbed the next frame, when it no longer changes.
  if (!ghosts.empty() && config_.static_change_share > 0 && cv::countNonZero(ghosts) > 0) {
    cv::Mat changed_ghosts = ghosts.clone();
    ghosts = remove_static_regions(changed, changed_ghosts);
    cv::bitwise_or(stored_mask, changed_ghosts, stored_mask);
  }
  if (!ghosts.empty() && cv::countNonZero(ghosts) > 0) {
    // Absorb ghosts: where an object left, the background is what the camera sees now.
    for (auto& entry : stack_) {
      seen_gray.copyTo(entry.gray, ghosts);
      entry.moving.setTo(0, ghosts);
    }
  }
  // The held background takes frame t where it is stored as not moving (or is a ghost's place).
  for (int i = 0; i < seen_gray.rows; ++i) {
    const float* c = seen_gray.ptr<float>(i);
    const std::uint8_t* sm = stored_mask.ptr<std::uint8_t>(i);
    const std::uint8_t* gh = ghosts.empty() ? nullptr : ghosts.ptr<std::uint8_t>(i);
    float* hp = held_.ptr<float>(i);
    std::uint8_t* ha = held_age_.ptr<std::uint8_t>(i);
    for (int j = 0; j < seen_gray.cols; ++j) {
      if (c[j] == c[j] && (!sm[j] || (gh && gh[j]))) {
        hp[j] = c[j];
        ha[j] = 0;
      } else if (ha[j] < 255) {
        ++ha[j];
      }
    }
  }
  stack_.push_front({seen_gray, stored_mask});
  while (static_cast<int>(stack_.size()) > config_.history_frames) stack_.pop_back();
  last_gray_ = seen_gray;
  last_pose_ = r_base_rig;
  last_known_ = known_pose;
  if (stats) stats->regions_ms += elapsed_ms(t0);
  return regions;
}

double MotionSegmenter::difference_sigma(const cv::Mat& cur) {
  const cv::Mat& f1 = stack_[0].gray;
  std::vector<float>& diffs = sigma_samples_;
  diffs.clear();
  for (int i = 0; i < cur.rows; i += 2) {
    const float* c = cur.ptr<float>(i);
    const float* p = f1.ptr<float>(i);
    for (int j = 0; j < cur.cols; j += 2) {
      const float d = std::fabs(c[j] - p[j]);
      if (d == d) diffs.push_back(d);
    }
  }
  return mad_sigma(diffs, config_.motion.min_sigma);
}

cv::Mat MotionSegmenter::bootstrap_output(const cv::Mat& cur, const cv::Mat& background, const cv::Mat& residual_mask,
                                          cv::Mat& changed, double noise_sigma, double sigma_d,
                                          const cv::Mat& movers_at_last) const {
  // Frame 2's background has two samples, and where one held a mover the median is half its copy
  // (or there is none): a mover overlapping its first positions is flagged in parts only (case 2's
  // checkered persons, near_static_far_mover's striped walker). Where frame 2 differs from both
  // stored frames (three-frame differencing centred on it, cleaned, not dilated) joins the
  // residual's mask, and the union passes the same ghost and static tests. Their outline test
  // reads the background's holes (no still sample in either stored frame) as frame 2 itself, an
  // edge on neither side: unseen (0) there, the holes' borders made a ghost of case 2's near person.
  cv::Mat out = differs_from_both(cur, stack_[0].gray, stack_[1].gray, sigma_d, false);
  if (!residual_mask.empty()) cv::bitwise_or(out, residual_mask, out);
  if (cv::countNonZero(out) == 0) return out;
  cv::Mat filled = background.clone();
  for (int i = 0; i < filled.rows; ++i) {
    float* bg = filled.ptr<float>(i);
    const float* c = cur.ptr<float>(i);
    for (int j = 0; j < filled.cols; ++j)
      if (!(bg[j] == bg[j])) bg[j] = c[j];  // NaN: no still sample (c may be NaN too: unseen)
  }
  if (changed.empty()) changed = changed_since_last(cur, noise_sigma);
  if (config_.ghost_edge_ratio > 0) {
    const EdgeImages cur_edge = edge_images(cur), bg_edge = edge_images(filled);
    remove_ghosts(cur_edge, bg_edge, out);
    remove_fused_ghosts(changed, cur_edge, bg_edge, out);
  }
  if (config_.static_change_share > 0) remove_static_regions(changed, out, movers_at_last);
  close_output_mask(out);
  return out;
}

cv::Mat MotionSegmenter::second_frame_output(const cv::Mat& cur, double sigma_d) const {
  // One stored frame: where frame 1 differs from frame 0 holds a mover's place now and the place
  // it left (and what the parallax test excuses, as at any frame). A region whose outline is
  // stronger in frame 0 than in frame 1 is the place it left (the ghost test with frame 0 as
  // background); what is left is reported. Measured on hil.eval's 7
  // spools: every second-frame mover found, no false positive (docs/perception.md, branch boot).
  const cv::Mat& f0 = stack_[0].gray;
  cv::Mat out = differs_from_both(cur, f0, f0, sigma_d, false);
  if (cv::countNonZero(out) == 0) return out;
  // Frame 0 stands in for the background in the parallax test (a near static object shifted).
  if (config_.parallax_px > 0) suppress_misregistration(cur, f0, sigma_d, out);
  if (config_.ghost_edge_ratio > 0) remove_ghosts(edge_images(cur), edge_images(f0), out);
  close_output_mask(out);
  return out;
}

void MotionSegmenter::close_output_mask(cv::Mat& mask) const {
  clean_mask(mask, config_.close_px, config_.open_px);
  if (config_.vertical_close_px > 1) {
    // On the rows near the mask only (farther rows stay 0: see clean_mask).
    const auto [first, end] = set_rows(mask);
    const int reach = 2 * config_.vertical_close_px;
    cv::Mat band = mask.rowRange(std::max(0, first - reach), std::min(mask.rows, end + reach));
    if (first < end)
      cv::morphologyEx(band, band, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, {1, config_.vertical_close_px}));
  }
}

cv::Mat MotionSegmenter::differs_from_both(const cv::Mat& mid, const cv::Mat& a, const cv::Mat& b, double sigma_d, bool dilate) const {
  // A pair differs where |x − y| > threshold·√(σ_d² + (δ·|∇I|)²), |∇I| of frame t.
  const auto s2 = static_cast<float>(sigma_d * sigma_d);
  const auto delta2 = static_cast<float>(misregistration_px() * misregistration_px());
  const auto thr2 = static_cast<float>(config_.threshold * config_.threshold);
  cv::Mat m(mid.size(), CV_8UC1);  // every pixel written below
  for (int i = 0; i < mid.rows; ++i)  // NaN (unseen) compares false: not moving
    differs_row(mid.ptr<float>(i), a.ptr<float>(i), b.ptr<float>(i), gradient_noise_.ptr<float>(i), m.ptr<std::uint8_t>(i),
                mid.cols, thr2, s2, delta2);
  clean_mask(m, config_.close_px, config_.open_px);
  if (dilate && config_.moving_dilate_px > 0) {
    const int k = 2 * config_.moving_dilate_px + 1;
    dilate_near_set(m, m, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
  }
  return m;
}

void MotionSegmenter::label_first_frames(const cv::Mat& cur, double sigma_d) {
  // stack_[0] = frame t−1, stack_[1] = frame t−2, both carried into frame t.
  const cv::Mat& f1 = stack_[0].gray;
  const cv::Mat& f0 = stack_[1].gray;
  const cv::Mat m0 = differs_from_both(f0, f1, cur, sigma_d), m1 = differs_from_both(f1, f0, cur, sigma_d);
  cv::bitwise_or(stack_[1].moving, m0, stack_[1].moving);
  cv::bitwise_or(stack_[0].moving, m1, stack_[0].moving);
  // The held background took both frames whole: where t−1 moved it is t−2's value if that was
  // still, else nothing.
  for (int i = 0; i < cur.rows; ++i) {
    const float* a = f0.ptr<float>(i);
    const auto* o0 = m0.ptr<std::uint8_t>(i);
    const auto* o1 = m1.ptr<std::uint8_t>(i);
    float* hp = held_.ptr<float>(i);
    std::uint8_t* ha = held_age_.ptr<std::uint8_t>(i);
    for (int j = 0; j < cur.cols; ++j) {
      if (!o1[j]) continue;
      if (o0[j]) {
        hp[j] = kUnseen;
      } else {
        hp[j] = a[j];
        ha[j] = 1;
      }
    }
  }
}

void MotionSegmenter::relabel_missed_movers(const cv::Mat& cur, double sigma_d) {
  // Stored t−1 (stack_[0]) is marked moving where it differs from both t−2 and t: a mover that its
  // decision missed (an oscillating arm) would otherwise enter the selective median as still, and
  // a background of its copies hides it from then on. Where the held background took that sample
  // it holds no still value now (the one before is overwritten; an older stored sample need not
  // be still either: case 2's first frames hold a far person's copy).
  const cv::Mat m = differs_from_both(stack_[0].gray, stack_[1].gray, cur, sigma_d);
  for (int i = 0; i < cur.rows; ++i) {
    const auto* o = m.ptr<std::uint8_t>(i);
    auto* mv = stack_[0].moving.ptr<std::uint8_t>(i);
    float* hp = held_.ptr<float>(i);
    const std::uint8_t* ha = held_age_.ptr<std::uint8_t>(i);
    for (int j = 0; j < cur.cols; ++j) {
      if (!o[j] || mv[j]) continue;
      mv[j] = 255;
      if (ha[j] == 0) hp[j] = kUnseen;  // held from t−1
    }
  }
}

cv::Mat MotionSegmenter::remove_ghosts(const EdgeImages& cur_edge, const EdgeImages& bg_edge, cv::Mat& mask) const {
  // A real mover has its outline in the current frame; a ghost (where a background object was) has
  // it in the background instead. Compare the edges across each region's boundary (across_outline):
  // the place an arm left on a horizontally striped shirt (hil.eval case 3) has the stripes on its
  // outline in both images and the arm's edges, across its sides, only in the background. A ghost
  // must be one by both measures: the projection also drops a texture's edges that cross a
  // diagonal stretch of the outline, but on a texture whose gradients point every way it keeps
  // ≈ 2/π of them at random, so alone it drops a finely textured mover about as often as not.
  cv::Mat labels;
  const auto rows = set_rows(mask);
  const int n = label_rows(mask, labels, rows);
  cv::Mat inner(mask.size(), CV_8UC1);  // read on `rows` only; the band's view erodes with the rows around it
  if (rows.first < rows.second) {
    cv::Mat inner_rows = inner.rowRange(rows.first, rows.second);
    cv::erode(mask.rowRange(rows.first, rows.second), inner_rows, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  }
  struct Sums {
    double axes = 0.0, projection = 0.0;
  };
  const auto size = static_cast<std::size_t>(n);
  std::vector<Sums> edge_cur(size), edge_bg(size);
  for (int i = rows.first; i < rows.second; ++i) {
    const int* l = labels.ptr<int>(i);
    const auto* in = inner.ptr<std::uint8_t>(i);
    for (int j = 0; j < mask.cols; ++j) {
      if (l[j] == 0 || in[j]) continue;
      // Boundary pixel (an 8-neighbour outside): its 3×3 Sobel spans both sides of the outline.
      const auto k = static_cast<std::size_t>(l[j]);
      const auto [c, b] = across_outline(cur_edge, bg_edge, mask, i, j);
      edge_cur[k].axes += c.axes;
      edge_cur[k].projection += c.projection;
      edge_bg[k].axes += b.axes;
      edge_bg[k].projection += b.projection;
    }
  }
  const double r = config_.ghost_edge_ratio;
  std::vector<char> ghost(size, 0);
  for (std::size_t k = 1; k < size; ++k)
    ghost[k] = edge_bg[k].axes > r * edge_cur[k].axes && edge_bg[k].projection > r * edge_cur[k].projection;
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
  for (int i = rows.first; i < rows.second; ++i) {
    const int* l = labels.ptr<int>(i);
    auto* m = mask.ptr<std::uint8_t>(i);
    auto* o = out.ptr<std::uint8_t>(i);
    for (int j = 0; j < mask.cols; ++j)
      if (l[j] && ghost[static_cast<std::size_t>(l[j])]) {
        m[j] = 0;
        o[j] = 255;
      }
  }
  return out;
}

cv::Mat MotionSegmenter::rescue_movers_from_ghosts(const cv::Mat& changed, const EdgeImages& cur_edge,
                                                   const EdgeImages& bg_edge, cv::Mat& ghosts, cv::Mat& mask) const {
  // A ghost region that changed since t−1 (by the static test's rule) holds more than the place an
  // object left: the place is unchanged once the object is gone. Split it as a fused ghost (its
  // unchanged parts whose stretch of the outline is stronger in the background) and test what is
  // left as a region again: a remainder with its outline in frame t is a mover fused to a ghost
  // larger than itself — e.g. a body striped along its motion whose own copy the first frames
  // stored as still (its unchanged interior is not labelled by the bootstrap's differencing).
  // Such a region's remainder returns to `mask` and leaves `ghosts`; returns the parts split off.
  cv::Mat moved = ghosts.clone();  // the ghost regions that changed since t−1
  remove_static_regions(changed, moved);
  if (cv::countNonZero(moved) == 0) return {};
  cv::Mat remainder = moved.clone();
  const cv::Mat split = remove_fused_ghosts(changed, cur_edge, bg_edge, remainder);
  if (cv::countNonZero(split) == 0) return {};  // nothing split off: the region is the ghost it was judged
  cv::Mat labels;
  const int n = cv::connectedComponents(moved, labels, 8, CV_32S);
  // A mover's interior that its motion leaves unchanged lies, in its row, between its changed
  // trailing and leading edges; the place an object left lies outside them. Split-off pixels
  // between the first and last changed pixel of their region's row go back to the remainder.
  // (Labels do not wrap at the seam: a span never crosses it.)
  {
    std::vector<int> first(static_cast<std::size_t>(n)), last(static_cast<std::size_t>(n));
    for (int i = 0; i < mask.rows; ++i) {
      std::fill(first.begin(), first.end(), mask.cols);
      std::fill(last.begin(), last.end(), -1);
      const int* l = labels.ptr<int>(i);
      const auto* ch = changed.ptr<std::uint8_t>(i);
      for (int j = 0; j < mask.cols; ++j) {
        if (!l[j] || !ch[j]) continue;
        const auto k = static_cast<std::size_t>(l[j]);
        first[k] = std::min(first[k], j);
        last[k] = std::max(last[k], j);
      }
      const auto* sp = split.ptr<std::uint8_t>(i);
      auto* r = remainder.ptr<std::uint8_t>(i);
      for (int j = 0; j < mask.cols; ++j) {
        const auto k = static_cast<std::size_t>(l[j]);
        if (k && sp[j] && j > first[k] && j < last[k]) r[j] = 255;
      }
    }
  }
  // The remainder is judged as the split parts are, by its own stretch of the region's outline
  // (where it faces the parts split off, frame t and the background both hold the mover's copy).
  const OutlineSums sums = outline_sums(labels, n, {0, mask.rows}, remainder, moved, cur_edge, bg_edge);
  std::vector<int> kept = sums.area;
  for (std::size_t k = 1; k < kept.size(); ++k)
    if (kept[k] < config_.min_area_px || sums.outline[k] < 8 || sums.edge_bg[k] > config_.ghost_edge_ratio * sums.edge_cur[k])
      kept[k] = 0;
  cv::Mat parts = cv::Mat::zeros(mask.size(), CV_8UC1);
  for (int i = 0; i < mask.rows; ++i) {
    const int* l = labels.ptr<int>(i);
    const auto* r = remainder.ptr<std::uint8_t>(i);
    auto* m = mask.ptr<std::uint8_t>(i);
    auto* g = ghosts.ptr<std::uint8_t>(i);
    auto* p = parts.ptr<std::uint8_t>(i);
    for (int j = 0; j < mask.cols; ++j) {
      const auto k = static_cast<std::size_t>(l[j]);
      if (!k || !kept[k]) continue;
      g[j] = 0;
      if (r[j]) m[j] = 255;
      else p[j] = 255;
    }
  }
  return parts;
}

cv::Mat MotionSegmenter::rescue_moving_now_from_ghosts(const cv::Mat& cur, const cv::Mat& background,
                                                      const cv::Mat& changed, double sigma_d, cv::Mat& ghosts,
                                                      cv::Mat& mask) const {
  // Three-frame differencing inside the ghost regions' changed pixels: "moving" where frame t
  // differs from t−1, from t−2 and from the background. At the frame an object leaves, its place
  // does too, but there t−1 still showed the object, as the background does: a part of at least
  // min_area_px moving where t−1 also differed from the background (a seed) is a mover. The moving
  // parts a seed touches (its leading edge, over pixels that were background at t−1) return to
  // `mask` and leave `ghosts`; the rest of their regions is returned (stored as moving, not
  // absorbed: a region with a mover in it is no place left).
  cv::Mat candidates;
  cv::bitwise_and(ghosts, changed, candidates);
  if (cv::countNonZero(candidates) < config_.min_area_px) return {};
  const auto s2 = static_cast<float>(sigma_d * sigma_d);
  const auto delta2 = static_cast<float>(misregistration_px() * misregistration_px());
  const auto thr2 = static_cast<float>(config_.threshold * config_.threshold);
  cv::Mat moving = cv::Mat::zeros(cur.size(), CV_8UC1), seed = moving.clone();
  for (int i = 0; i < cur.rows; ++i) {
    const auto* cd = candidates.ptr<std::uint8_t>(i);
    if (!any_set(cd, cur.cols)) continue;
    const float* c = cur.ptr<float>(i);
    const float* a = stack_[0].gray.ptr<float>(i);
    const float* b = stack_[1].gray.ptr<float>(i);
    const float* g = background.ptr<float>(i);
    const float* g2 = gradient_noise_.ptr<float>(i);
    auto* mv = moving.ptr<std::uint8_t>(i);
    auto* sd = seed.ptr<std::uint8_t>(i);
    for (int j = 0; j < cur.cols; ++j) {
      if (!cd[j]) continue;
      const float lim = thr2 * (s2 + delta2 * g2[j]);
      const float da = c[j] - a[j], db = c[j] - b[j], dg = c[j] - g[j], ag = a[j] - g[j];
      const bool now = da * da > lim && db * db > lim && dg * dg > lim;  // NaN (unseen) compares false
      mv[j] = now ? 255 : 0;
      sd[j] = now && ag * ag > lim ? 255 : 0;
    }
  }
  clean_mask(seed, config_.close_px, config_.open_px);
  cv::bitwise_and(seed, ghosts, seed);
  cv::Mat seed_labels, seed_stats, centroids;
  const int n_seed = cv::connectedComponentsWithStats(seed, seed_labels, seed_stats, centroids, 8, CV_32S);
  std::vector<char> big(static_cast<std::size_t>(n_seed), 0);
  bool any = false;
  for (int k = 1; k < n_seed; ++k) {
    big[static_cast<std::size_t>(k)] = seed_stats.at<int>(k, cv::CC_STAT_AREA) >= config_.min_area_px;
    any = any || big[static_cast<std::size_t>(k)];
  }
  if (!any) return {};
  clean_mask(moving, config_.close_px, config_.open_px);
  cv::bitwise_and(moving, ghosts, moving);
  cv::Mat moving_labels, regions;
  const int n_moving = cv::connectedComponents(moving, moving_labels, 8, CV_32S);
  const int n_regions = cv::connectedComponents(ghosts, regions, 8, CV_32S);
  std::vector<char> grown(static_cast<std::size_t>(n_moving), 0), hit(static_cast<std::size_t>(n_regions), 0);
  for (int i = 0; i < cur.rows; ++i) {
    const int* sl = seed_labels.ptr<int>(i);
    const int* ml = moving_labels.ptr<int>(i);
    const int* r = regions.ptr<int>(i);
    for (int j = 0; j < cur.cols; ++j)
      if (big[static_cast<std::size_t>(sl[j])]) {
        grown[static_cast<std::size_t>(ml[j])] = 1;
        hit[static_cast<std::size_t>(r[j])] = 1;
      }
  }
  grown[0] = 0;
  cv::Mat rest = cv::Mat::zeros(cur.size(), CV_8UC1);
  for (int i = 0; i < cur.rows; ++i) {
    const int* sl = seed_labels.ptr<int>(i);
    const int* ml = moving_labels.ptr<int>(i);
    const int* r = regions.ptr<int>(i);
    auto* gh = ghosts.ptr<std::uint8_t>(i);
    auto* mk = mask.ptr<std::uint8_t>(i);
    auto* rs = rest.ptr<std::uint8_t>(i);
    for (int j = 0; j < cur.cols; ++j) {
      if (!hit[static_cast<std::size_t>(r[j])]) continue;
      gh[j] = 0;
      if (big[static_cast<std::size_t>(sl[j])] || grown[static_cast<std::size_t>(ml[j])]) mk[j] = 255;
      else rs[j] = 255;
    }
  }
  return rest;
}

void MotionSegmenter::keep_ghosts_with_new_edges(const cv::Mat& changed, const EdgeImages& cur_edge,
                                                 const EdgeImages& bg_edge, double sigma, cv::Mat& ghosts,
                                                 cv::Mat& mask) const {
  // A new edge: frame t's, per axis, above ghost_new_edge_ratio × the background's and t−1's (their
  // 3×3 maximum excuses a one-pixel shift of an edge both had) and above 2σ (noise on a flat wall).
  // Per axis: an arm's end at t is a horizontal edge where its copy has only vertical sides, which
  // the gradient's magnitude (the sides') would hide.
  cv::Mat moved = ghosts.clone();  // the ghost regions that changed since t−1
  remove_static_regions(changed, moved);
  if (cv::countNonZero(moved) == 0) return;
  // t−1's edges are read at these regions' pixels and the row on either side (the 3×3 maximum).
  const auto rows = set_rows(moved);
  const EdgeImages prev_edge = edge_images(stack_.front().gray, {std::max(0, rows.first - 1), std::min(moved.rows, rows.second + 1)});
  cv::Mat labels;
  const int n = label_rows(moved, labels, rows);
  cv::Mat fresh = cv::Mat::zeros(mask.size(), CV_8UC1);
  const auto floor_mag = static_cast<float>(2.0 * sigma);
  const auto ratio = static_cast<float>(config_.ghost_new_edge_ratio);
  const int w = mask.cols, h = mask.rows;
  bool any = false;
  std::vector<int> first(static_cast<std::size_t>(n)), last(first.size());
  for (int i = 0; i < h; ++i) {
    const int* l = labels.ptr<int>(i);
    const float* cx = cur_edge.dx.ptr<float>(i);
    const float* cy = cur_edge.dy.ptr<float>(i);
    auto* f = fresh.ptr<std::uint8_t>(i);
    std::fill(first.begin(), first.end(), w);
    std::fill(last.begin(), last.end(), -1);
    for (int j = 0; j < w; ++j) {
      if (!l[j]) continue;
      const auto k = static_cast<std::size_t>(l[j]);
      first[k] = std::min(first[k], j);
      last[k] = std::max(last[k], j);
    }
    for (int j = 0; j < w; ++j) {
      if (!l[j]) continue;
      const float gx = std::fabs(cx[j]), gy = std::fabs(cy[j]);
      if (gx <= floor_mag && gy <= floor_mag) continue;
      float old_x = 0.f, old_y = 0.f;
      for (int di = -1; di <= 1; ++di) {
        const int r = std::clamp(i + di, 0, h - 1);
        for (int dj = -1; dj <= 1; ++dj) {
          const int cc = (j + dj + w) % w;
          old_x = std::max({old_x, std::fabs(bg_edge.dx.at<float>(r, cc)), std::fabs(prev_edge.dx.at<float>(r, cc))});
          old_y = std::max({old_y, std::fabs(bg_edge.dy.at<float>(r, cc)), std::fabs(prev_edge.dy.at<float>(r, cc))});
        }
      }
      // A horizontal edge that runs on in frame t past the region's span in the row (2 px past the
      // blur, at least half as strong on both sides) is what was behind the region, revealed: a
      // striped shirt an arm hung over. (A vertical one is not excused: a mover's side runs on
      // along its own unflagged part.)
      const auto k = static_cast<std::size_t>(l[j]);
      const float on_l = std::fabs(cy[(first[k] - 2 + w) % w]), on_r = std::fabs(cy[(last[k] + 2) % w]);
      const bool new_y = gy > floor_mag && gy > ratio * old_y && 2.f * std::min(on_l, on_r) < gy;
      if ((gx > floor_mag && gx > ratio * old_x) || new_y) {
        f[j] = 255;
        any = true;
      }
    }
  }
  if (!any) return;
  // The mover is the part of the region around its new edges: the rest is the copy's revealed place
  // (kept whole, case 3's arm was reported 3.5–4.5° low, its copy's lower end included).
  std::vector<int> fresh_px(static_cast<std::size_t>(n), 0), part_px(fresh_px.size(), 0);
  std::vector<cv::Rect> fresh_box(fresh_px.size());  // (labels do not wrap at the seam)
  cv::Mat near_fresh, padded;
  const int reach = config_.ghost_new_edge_reach_px;
  cv::copyMakeBorder(fresh, padded, 0, 0, reach, reach, cv::BORDER_WRAP);
  cv::dilate(padded, padded, cv::getStructuringElement(cv::MORPH_RECT, {2 * reach + 1, 2 * reach + 1}));
  near_fresh = padded(cv::Rect(reach, 0, w, h));
  for (int i = 0; i < h; ++i) {
    const int* l = labels.ptr<int>(i);
    const auto* f = fresh.ptr<std::uint8_t>(i);
    const auto* nf = near_fresh.ptr<std::uint8_t>(i);
    for (int j = 0; j < w; ++j) {
      if (!l[j]) continue;
      const auto k = static_cast<std::size_t>(l[j]);
      part_px[k] += nf[j] != 0;
      if (!f[j]) continue;
      fresh_box[k] = fresh_px[k]++ ? fresh_box[k] | cv::Rect(j, i, 1, 1) : cv::Rect(j, i, 1, 1);
    }
  }
  std::vector<char> keep(fresh_px.size(), 0);
  any = false;
  for (std::size_t k = 1; k < keep.size(); ++k) {
    keep[k] = part_px[k] >= config_.min_area_px && fresh_px[k] >= config_.ghost_new_edge_px &&
              std::max(fresh_box[k].width, fresh_box[k].height) >= config_.ghost_new_edge_extent_px;
    any = any || keep[k];
  }
  if (!any) return;
  for (int i = 0; i < h; ++i) {
    const int* l = labels.ptr<int>(i);
    const auto* nf = near_fresh.ptr<std::uint8_t>(i);
    auto* m = mask.ptr<std::uint8_t>(i);
    auto* g = ghosts.ptr<std::uint8_t>(i);
    for (int j = 0; j < w; ++j)
      if (l[j] && nf[j] && keep[static_cast<std::size_t>(l[j])]) {
        m[j] = 255;
        g[j] = 0;
      }
  }
}

cv::Mat MotionSegmenter::remove_fused_ghosts(const cv::Mat& changed, const EdgeImages& cur_edge,
                                             const EdgeImages& bg_edge, cv::Mat& mask) const {
  // A ghost joined to the mover that left it (an object that starts moving; a mover the first
  // frames' background still holds) escapes the per-region outline test: the region's outline is
  // half object, half ghost. The ghost part has not changed since t−1 (it shows what the camera
  // saw there already then), so the flagged pixels unchanged since t−1 are split off, and each
  // such part whose own stretch of the region's outline is stronger in the background than in
  // frame t is a ghost. (The unchanged interior of a slow mover is not: its outline — head, feet,
  // the flat sides of a uniform shirt — is in frame t.)
  cv::Mat unchanged;
  cv::bitwise_and(mask, ~changed, unchanged);
  cv::Mat labels;
  const auto rows = set_rows(unchanged);
  const int n = label_rows(unchanged, labels, rows);
  const OutlineSums sums = outline_sums(labels, n, rows, cv::Mat(), mask, cur_edge, bg_edge);
  const int w = mask.cols;
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
  std::vector<char> ghost(sums.area.size(), 0);
  bool any = false;
  for (std::size_t k = 1; k < ghost.size(); ++k) {
    ghost[k] = sums.area[k] >= config_.min_area_px && sums.outline[k] >= 8 &&
               sums.edge_bg[k] > config_.ghost_edge_ratio * sums.edge_cur[k];
    any = any || ghost[k];
  }
  if (!any) return out;
  for (int i = rows.first; i < rows.second; ++i) {
    const int* l = labels.ptr<int>(i);
    auto* m = mask.ptr<std::uint8_t>(i);
    auto* o = out.ptr<std::uint8_t>(i);
    for (int j = 0; j < w; ++j)
      if (l[j] && ghost[static_cast<std::size_t>(l[j])]) {
        m[j] = 0;
        o[j] = 255;
      }
  }
  return out;
}

cv::Mat MotionSegmenter::changed_since_last(const cv::Mat& cur, double sigma) const {
  // Frame t's pixels that changed since t−1 (registered: stack_[0]), by the background test's
  // normalised rule |cur − prev| > threshold·√(σ² + (δ·|∇I|)²); unseen in either (NaN) counts as
  // changed: nothing says the same thing was there. CV_8UC1, 255 = changed.
  const cv::Mat& prev = stack_.front().gray;
  const auto sigma2 = static_cast<float>(sigma * sigma);
  const auto delta2 = static_cast<float>(misregistration_px() * misregistration_px());
  const auto thr2 = static_cast<float>(config_.threshold * config_.threshold);
  cv::Mat changed(cur.size(), CV_8UC1);
  for (int i = 0; i < cur.rows; ++i)
    changed_row(cur.ptr<float>(i), prev.ptr<float>(i), gradient_noise_.ptr<float>(i), changed.ptr<std::uint8_t>(i), cur.cols,
                thr2, sigma2, delta2);
  return changed;
}

cv::Mat MotionSegmenter::remove_static_regions(const cv::Mat& changed, cv::Mat& mask,
                                               const cv::Mat& movers_at_last) const {
  // A region that differs from the background but not from frame t−1 (registered: stack_[0]) is
  // not moving now: an object that stopped (the background takes ≈ N/2 frames to learn it), or the
  // place an object left, already seen as it is now at t−1. Returns those regions' pixels.
  // Its pixels that changed since t−1 (same normalised test as against the background) are fewer
  // than static_change_share; a mover changes along its leading and trailing edges at least.
  // A region at least half in t−1's output (`movers_at_last`, may be empty) was a mover: it is
  // static only below stopped_mover_change_share. At a turning point a mover moves less than the
  // misregistration tolerance lets the change test see (≈ 2 px at an edge): 4–5 % of its pixels
  // changed (hil.eval case 2's far person B and near person, 0.2–0.4° since t−1), while an object
  // that stopped changes in none but noise.
  cv::Mat labels;
  const auto rows = set_rows(mask);
  const int n = label_rows(mask, labels, rows);
  std::vector<int> total(static_cast<std::size_t>(n), 0), n_changed(total.size(), 0), was_moving(total.size(), 0);
  for (int i = rows.first; i < rows.second; ++i) {
    const int* l = labels.ptr<int>(i);
    const auto* ch = changed.ptr<std::uint8_t>(i);
    const std::uint8_t* mv = movers_at_last.empty() ? nullptr : movers_at_last.ptr<std::uint8_t>(i);
    for (int j = 0; j < mask.cols; ++j) {
      if (!l[j]) continue;
      const auto k = static_cast<std::size_t>(l[j]);
      ++total[k];
      if (mv && mv[j]) ++was_moving[k];
      n_changed[k] += ch[j] != 0;
    }
  }
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
  for (int i = rows.first; i < rows.second; ++i) {
    const int* l = labels.ptr<int>(i);
    auto* m = mask.ptr<std::uint8_t>(i);
    auto* o = out.ptr<std::uint8_t>(i);
    for (int j = 0; j < mask.cols; ++j) {
      const auto k = static_cast<std::size_t>(l[j]);
      const double share = 2 * was_moving[k] >= total[k] ? config_.stopped_mover_change_share : config_.static_change_share;
      if (k && n_changed[k] < share * total[k]) {
        m[j] = 0;
        o[j] = 255;
      }
    }
  }
  return out;
}

void MotionSegmenter::suppress_misregistration(const cv::Mat& cur, const cv::Mat& background, double sigma,
                                               cv::Mat& mask) const {
  // Static structure off the dominant motion's surface (parallax of near objects while the head
  // turns: the viewpoints translate about the neck pivot) or a residual misregistration is the
  // background, displaced by a few pixels: a flagged pixel whose 3×3 patch matches the background
  // patch at some shift within ±parallax_px, in half-pixel steps (the background at the three
  // half-pixel phases is interpolated once), to threshold·σ rms, is not moving. A mover's patch
  // matches no nearby background patch: the background never held it.
  const int r = config_.parallax_px, w = mask.cols, h = mask.rows;
  std::array<cv::Mat, 4> phase;  // background sampled at (x + ½·(p & 1), y + ½·(p >> 1))
  phase[0] = background;
  for (int p = 1; p < 4; ++p) phase[static_cast<std::size_t>(p)].create(background.size(), CV_32FC1);
  for (int i = 0; i < h; ++i) {
    const float* b0 = background.ptr<float>(i);
    const float* b1 = i + 1 < h ? background.ptr<float>(i + 1) : nullptr;
    float* px = phase[1].ptr<float>(i);
    float* py = phase[2].ptr<float>(i);
    float* pxy = phase[3].ptr<float>(i);
    for (int j = 0; j < w; ++j) {
      const int jn = j + 1 < w ? j + 1 : 0;
      px[j] = 0.5f * (b0[j] + b0[jn]);
      py[j] = b1 ? 0.5f * (b0[j] + b1[j]) : kUnseen;
      pxy[j] = b1 ? 0.25f * (b0[j] + b0[jn] + b1[j] + b1[jn]) : kUnseen;
    }
  }
  const auto limit = static_cast<float>(9.0 * config_.threshold * config_.threshold * sigma * sigma);
  const auto wrap = [w](int x) { return x < 0 ? x + w : (x >= w ? x - w : x); };
  std::vector<std::uint8_t> clear(static_cast<std::size_t>(w * h), 0);
  for (int i = 1; i + 1 < h; ++i) {
    const auto* m = mask.ptr<std::uint8_t>(i);
    const auto* exact_row = exact_px_.ptr<std::uint8_t>(i);
    for (int j = 0; j < w; ++j) {
      if (!m[j] || exact_row[j]) continue;
      float c[9];
      bool seen = true;
      for (int py = -1; py <= 1; ++py)
        for (int px = -1; px <= 1; ++px) {
          const float v = cur.at<float>(i + py, wrap(j + px));
          seen = seen && v == v;
          c[(py + 1) * 3 + px + 1] = v;
        }
      if (!seen) continue;
      bool matched = false;
      for (std::size_t p = 0; p < phase.size() && !matched; ++p) {
        for (int dy = -r; dy <= r && !matched; ++dy) {
          if (i + dy - 1 < 0 || i + dy + 1 >= h) continue;
          for (int dx = -r; dx <= r && !matched; ++dx) {
            float ssd = 0.f;
            for (int py = -1; py <= 1; ++py) {
              const float* b = phase[p].ptr<float>(i + dy + py);
              for (int px = -1; px <= 1; ++px) {
                const float d = c[(py + 1) * 3 + px + 1] - b[wrap(j + dx + px)];
                ssd += d * d;  // NaN (unseen background) makes the comparison below false
              }
            }
            matched = ssd <= limit;
          }
        }
      }
      if (matched) clear[static_cast<std::size_t>(i * w + j)] = 1;
    }
  }
  for (int i = 0; i < h; ++i) {
    auto* m = mask.ptr<std::uint8_t>(i);
    for (int j = 0; j < w; ++j)
      if (clear[static_cast<std::size_t>(i * w + j)]) m[j] = 0;
  }
}

void MotionSegmenter::suppress_local_illumination(const cv::Mat& cur, const cv::Mat& background, double sigma,
                                                  cv::Mat& mask) const {
  // Local lighting (a lamp switched off, a window dimming) changes smooth surfaces by a gain and an
  // offset that vary slowly across the image — Motion2D's illumination term, but per window of
  // K = illumination_window_px, laid every K/2: least squares cur ≈ g·bg + o + ox·dx + oy·dy
  // (dx, dy from the window centre: light falling off across the window) over the window's seen
  // pixels, g regularised toward 1 where the background is flat. A flagged pixel of the window's
  // central K/2 × K/2 is light, not motion, when the whole window follows that model (rms residual
  // ≤ illumination_fit_sigma·σ) with g in [1/shadow_ratio_max, shadow_ratio_max], and the pixel
  // itself does too. A mover's window holds its outline or its own texture, which no such model of
  // the background explains; only the interior of a uniform object over a uniform wall is lost.
  const int k = config_.illumination_window_px, half = std::max(1, k / 2), w = mask.cols, h = mask.rows;
  const cv::Mat before = mask.clone();
  const auto sigma2 = sigma * sigma;
  const double fit_limit2 = config_.illumination_fit_sigma * config_.illumination_fit_sigma * sigma2;
  const auto delta2 = static_cast<float>(config_.misregistration_px * config_.misregistration_px);
  const auto thr2 = static_cast<float>(config_.threshold * config_.threshold * sigma2);
  const double rmax = config_.shadow_ratio_max;
  const auto wrap = [w](int x) { return ((x % w) + w) % w; };
  const double centre = 0.5 * (k - 1);
  for (int ti = 0; ti * half < h; ++ti) {
    for (int tj = 0; tj * half < w; ++tj) {
      // Pixels served: rows ti·half .. +half−1 (same for columns); window: those ± (k − half)/2.
      const int si = ti * half, sj = tj * half;
      bool any = false;
      for (int i = si; i < std::min(h, si + half) && !any; ++i) any = any_set(mask.ptr<std::uint8_t>(i) + sj, std::min(w, sj + half) - sj);
      if (!any) continue;
      const int y0 = si - (k - half) / 2, x0 = sj - (k - half) / 2;
      Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
      Eigen::Vector4d v = Eigen::Vector4d::Zero();
      double cc = 0.0;
      int n = 0;
      for (int y = std::max(0, y0); y < std::min(h, y0 + k); ++y) {
        const float* cp = cur.ptr<float>(y);
        const float* bp = background.ptr<float>(y);
        for (int x = x0; x < x0 + k; ++x) {
          const int xw = wrap(x);
          const double c = cp[xw], bgv = bp[xw];
          if (!(c == c) || !(bgv == bgv)) continue;
          const Eigen::Vector4d phi(bgv, 1.0, x - x0 - centre, y - y0 - centre);
          m.selfadjointView<Eigen::Lower>().rankUpdate(phi);
          v += c * phi;
          cc += c * c;
          ++n;
        }
      }
      if (n < 0.4 * k * k) continue;
      m = m.selfadjointView<Eigen::Lower>();
      Eigen::Matrix4d mr = m;
      Eigen::Vector4d vr = v;
      mr(0, 0) += n * sigma2;  // prior g = 1 with the weight of the noise: a flat background cannot set g
      vr(0) += n * sigma2;
      const Eigen::Vector4d theta = mr.ldlt().solve(vr);
      if (!theta.allFinite() || !(theta(0) >= 1.0 / rmax && theta(0) <= rmax)) continue;
      const double rms2 = (cc - 2.0 * theta.dot(v) + theta.dot(m * theta)) / n;
      if (rms2 > fit_limit2) continue;
      for (int i = si; i < std::min(h, si + half); ++i) {
        auto* mp = mask.ptr<std::uint8_t>(i);
        const float* cp = cur.ptr<float>(i);
        const float* bp = background.ptr<float>(i);
        const float* g2 = gradient_noise_.ptr<float>(i);
        const auto* exact_row = exact_px_.ptr<std::uint8_t>(i);
        for (int j = sj; j < std::min(w, sj + half); ++j) {
          if (!mp[j]) continue;
          const double pred = theta(0) * bp[j] + theta(1) + theta(2) * (j - x0 - centre) + theta(3) * (i - y0 - centre);
          const auto e = static_cast<float>(cp[j] - pred);
          if (e * e <= thr2 + thr2 / static_cast<float>(sigma2) * (exact_row[j] ? 0.f : delta2) * g2[j]) mp[j] = 0;
        }
      }
    }
  }
  // What light leaves of a lit region is its outline, where the window straddles two surfaces lit
  // differently (a head in front of a wall): a flagged region that light explains mostly
  // (≥ illumination_region_share of its pixels) goes whole.
  cv::Mat labels;
  const auto rows = set_rows(before);
  const int n_labels = label_rows(before, labels, rows);
  std::vector<int> total(static_cast<std::size_t>(n_labels), 0), kept(total.size(), 0);
  for (int i = rows.first; i < rows.second; ++i) {
    const int* l = labels.ptr<int>(i);
    const auto* m = mask.ptr<std::uint8_t>(i);
    for (int j = 0; j < mask.cols; ++j) {
      ++total[static_cast<std::size_t>(l[j])];
      kept[static_cast<std::size_t>(l[j])] += m[j] != 0;
    }
  }
  const double share = config_.illumination_region_share;
  for (int i = rows.first; i < rows.second; ++i) {
    const int* l = labels.ptr<int>(i);
    auto* m = mask.ptr<std::uint8_t>(i);
    for (int j = 0; j < mask.cols; ++j) {
      const auto k_l = static_cast<std::size_t>(l[j]);
      if (m[j] && k_l > 0 && kept[k_l] < (1.0 - share) * total[k_l]) m[j] = 0;
    }
  }
}

namespace {
// Whether a background 5×5 window shifted by one pixel (8 neighbours) correlates with frame t's
// window at (i, j) better than `ncc`, the unshifted one (mean_cur, var_cur: frame t's window).
// Sums as in suppress_illumination (reflect-101 border, unseen samples 0 in both images).
bool texture_moved(const cv::Mat& cur, const cv::Mat& background, int i, int j, float ncc, float mean_cur, float var_cur) {
  constexpr int kRadius = 2;
  constexpr double kScale = 1.0 / ((2 * kRadius + 1) * (2 * kRadius + 1));
  const int w = cur.cols, h = cur.rows;
  const auto reflect = [](int x, int n) { return x < 0 ? -x : (x >= n ? 2 * n - 2 - x : x); };
  for (int sy = -1; sy <= 1; ++sy)
    for (int sx = -1; sx <= 1; ++sx) {
      if (!sx && !sy) continue;
      double sb = 0, sbb = 0, scb = 0;
      for (int dy = -kRadius; dy <= kRadius; ++dy) {
        const float* cy = cur.ptr<float>(reflect(i + dy, h));
        const float* by = background.ptr<float>(reflect(i + dy + sy, h));
        for (int dx = -kRadius; dx <= kRadius; ++dx) {
          float c = cy[reflect(j + dx, w)], b = by[reflect(j + dx + sx, w)];
          if (!(c == c) || !(b == b)) c = b = 0.f;
          sb += b;
          sbb += b * b;
          scb += c * b;
        }
      }
      const auto ab = static_cast<float>(sb * kScale);
      const float vb = static_cast<float>(sbb * kScale) - ab * ab;
      const float cov = static_cast<float>(scb * kScale) - mean_cur * ab;
      if (vb >= 4.f && cov / std::sqrt(var_cur * vb) > ncc) return true;
    }
  return false;
}
}  // namespace

void MotionSegmenter::suppress_illumination(const cv::Mat& cur, const cv::Mat& background, cv::Mat& mask) const {
  // Local zero-mean NCC over 5×5 windows and the local brightness ratio, at the flagged pixels only
  // (a few per cent of the panorama). The window means are what cv::boxFilter gives (reflect-101
  // border, products rounded to float, sums in double, ×1/25 rounded to float): the grey levels
  // and their float products are sums of few significant bits, which double adds exactly in any
  // order, so the per-pixel sum equals the filter's running sum.
  constexpr int kRadius = 2;
  constexpr double kScale = 1.0 / ((2 * kRadius + 1) * (2 * kRadius + 1));
  const int w = mask.cols, h = mask.rows;
  const auto reflect = [](int x, int n) { return x < 0 ? -x : (x >= n ? 2 * n - 2 - x : x); };
  const auto ncc_min = static_cast<float>(config_.shadow_ncc);
  const auto rmax = static_cast<float>(config_.shadow_ratio_max);
  for (int i = 0; i < h; ++i) {
    auto* m = mask.ptr<std::uint8_t>(i);
    const float* ci = cur.ptr<float>(i);
    const float* bi = background.ptr<float>(i);
    for (int j = 0; j < w; ++j) {
      if (!m[j] || !(ci[j] == ci[j]) || !(bi[j] == bi[j])) continue;  // NaN: unseen
      double sc = 0, sb = 0, scc = 0, sbb = 0, scb = 0;
      for (int dy = -kRadius; dy <= kRadius; ++dy) {
        const int y = reflect(i + dy, h);
        const float* cy = cur.ptr<float>(y);
        const float* by = background.ptr<float>(y);
        for (int dx = -kRadius; dx <= kRadius; ++dx) {
          const int x = reflect(j + dx, w);
          float c = cy[x], b = by[x];
          if (!(c == c) || !(b == b)) c = b = 0.f;  // a sample unseen in either image counts as 0 in both
          sc += c;
          sb += b;
          scc += c * c;
          sbb += b * b;
          scb += c * b;
        }
      }
      const auto ac = static_cast<float>(sc * kScale), ab = static_cast<float>(sb * kScale);
      const float vc = static_cast<float>(scc * kScale) - ac * ac, vb = static_cast<float>(sbb * kScale) - ab * ab;
      const float cov = static_cast<float>(scb * kScale) - ac * ab;
      if (vc < 4.f || vb < 4.f || ab < 1.f || ac < 1.f) continue;  // flat patch: texture says nothing
      const float ncc = cov / std::sqrt(vc * vb);
      const float ratio = ac / ab;
      if (!(ncc >= ncc_min && ratio <= rmax && ratio >= 1.f / rmax)) continue;
      // Light keeps the texture in place: exactly registered, a background window shifted by one
      // pixel that correlates better means the texture moved (a mover over its own stored copy).
      if (exact_px_.at<std::uint8_t>(i, j) && texture_moved(cur, background, i, j, ncc, ac, vc)) continue;
      m[j] = 0;
    }
  }
}

Mog2Segmenter::Mog2Segmenter(PanoramaSpec spec, cv::Mat valid, const SegmentationConfig& config)
    : spec_(spec), valid_(std::move(valid)), config_(config), mog2_(cv::createBackgroundSubtractorMOG2(500, 16.0, false)) {}

std::vector<Region> Mog2Segmenter::process(const cv::Mat& pano_bgr) {
  cv::Mat fg;
  mog2_->apply(pano_bgr, fg);
  ++frames_;
  cv::bitwise_and(fg, valid_, mask_);
  cv::threshold(mask_, mask_, 127, 255, cv::THRESH_BINARY);
  if (frames_ < 2) {
    mask_.setTo(0);
    return {};
  }
  clean_mask(mask_, config_.close_px, config_.open_px);
  return extract_regions(mask_, cv::Mat(), pano_bgr, spec_, config_.min_area_px);
}

}  // namespace panohead::perception
