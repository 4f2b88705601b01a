#include "panohead/perception/motion2d.hpp"
#include "panohead/perception/stack_carry.hpp"

#include "dot_products.hpp"
#include "wrap_ops.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace panohead::perception {
namespace {

constexpr int kMaxRow = 8192;  // longest image row (stack buffer of the normal-equation sums)

// Warp maps for the affine part at one level: map(p) = p + u(p).
void affine_maps(const AffineIllum& m, cv::Size size, double cx, double cy, cv::Mat& mapx, cv::Mat& mapy) {
  mapx.create(size, CV_32FC1);
  mapy.create(size, CV_32FC1);
  for (int y = 0; y < size.height; ++y) {
    auto* mx = mapx.ptr<float>(y);
    auto* my = mapy.ptr<float>(y);
    const double dy = y - cy;
    const double bx = m.a[0] + m.a[2] * dy, by = m.a[3] + m.a[5] * dy;
    for (int x = 0; x < size.width; ++x) {
      const double dx = x - cx;
      mx[x] = static_cast<float>(x + bx + m.a[1] * dx);
      my[x] = static_cast<float>(y + by + m.a[4] * dx);
    }
  }
}

// Inside-image test of the warped location (the sample is interpolated from 2×2 neighbours).
inline bool inside(float mx, float my, int w, int h, bool wrap_x) {
  if (!(my >= 0.f && my <= static_cast<float>(h - 1))) return false;
  return wrap_x || (mx >= 0.f && mx <= static_cast<float>(w - 1));
}

double robust_sigma(const cv::Mat& r, const cv::Mat& usable, double floor_sigma, std::vector<float>& scratch) {
  scratch.clear();
  for (int y = 0; y < r.rows; y += 2) {
    const auto* rp = r.ptr<float>(y);
    const auto* up = usable.ptr<std::uint8_t>(y);
    for (int x = y & 1; x < r.cols; x += 2)
      if (up[x]) scratch.push_back(std::fabs(rp[x]));
  }
  if (scratch.size() < 16) return floor_sigma;
  auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(scratch.size() / 2);
  std::nth_element(scratch.begin(), mid, scratch.end());
  return std::max(floor_sigma, 1.4826 * static_cast<double>(*mid));
}

cv::Mat downsample_mask(const cv::Mat& m) {
  // A coarse pixel is valid only if its whole 2×2 footprint (and neighbour blur) is: erode then halve.
  cv::Mat e, out;
  cv::erode(m, e, cv::Mat(), cv::Point(-1, -1), 1);
  cv::resize(e, out, cv::Size((m.cols + 1) / 2, (m.rows + 1) / 2), 0, 0, cv::INTER_NEAREST);
  return out;
}

}  // namespace

void compensated_residual(const cv::Mat& prev, const cv::Mat& cur, const cv::Mat& valid, const AffineIllum& model,
                          bool wrap_x, cv::Mat& residual, cv::Mat& residual_valid) {
  CV_Assert(prev.type() == CV_32FC1 && cur.type() == CV_32FC1 && valid.type() == CV_8UC1);
  CV_Assert(prev.size() == cur.size() && valid.size() == cur.size());
  const double cx = (cur.cols - 1) / 2.0, cy = (cur.rows - 1) / 2.0;
  cv::Mat mapx, mapy, warped;
  affine_maps(model, cur.size(), cx, cy, mapx, mapy);
  cv::remap(prev, warped, mapx, mapy, cv::INTER_LINEAR, wrap_x ? cv::BORDER_WRAP : cv::BORDER_REPLICATE);
  residual.create(cur.size(), CV_32FC1);
  residual_valid.create(cur.size(), CV_8UC1);
  const auto g = static_cast<float>(1.0 + model.gain), o = static_cast<float>(model.offset);
  for (int y = 0; y < cur.rows; ++y) {
    const auto* c = cur.ptr<float>(y);
    const auto* w = warped.ptr<float>(y);
    const auto* v = valid.ptr<std::uint8_t>(y);
    const auto* mx = mapx.ptr<float>(y);
    const auto* my = mapy.ptr<float>(y);
    auto* r = residual.ptr<float>(y);
    auto* rv = residual_valid.ptr<std::uint8_t>(y);
    for (int x = 0; x < cur.cols; ++x) {
      const bool ok = v[x] && inside(mx[x], my[x], cur.cols, cur.rows, wrap_x);
      rv[x] = ok ? 255 : 0;
      r[x] = ok ? c[x] - g * w[x] - o : 0.f;
    }
  }
}

Motion2dResult estimate_dominant_motion(const cv::Mat& prev, const cv::Mat& cur, const cv::Mat& valid,
                                        const Motion2dConfig& config, const AffineIllum& initial) {
  CV_Assert(prev.type() == CV_32FC1 && cur.type() == CV_32FC1 && valid.type() == CV_8UC1);
  CV_Assert(prev.size() == cur.size() && valid.size() == cur.size());
  const int levels = std::max(1, config.levels);
  std::vector<cv::Mat> pp, pc, pv;
  pp.push_back(prev);
  pc.push_back(cur);
  for (int l = 1; l < levels; ++l) {
    pp.push_back(wrap_pyr_down(pp.back(), config.wrap_x));
    pc.push_back(wrap_pyr_down(pc.back(), config.wrap_x));
  }
  pv.push_back(valid);
  for (int l = 1; l < levels; ++l) pv.push_back(downsample_mask(pv.back()));

  const double cx0 = (cur.cols - 1) / 2.0, cy0 = (cur.rows - 1) / 2.0;
  AffineIllum m = initial;
  // Translation is in pixels of the level; linear terms are scale-free.
  const double top_scale = std::ldexp(1.0, -(levels - 1));
  m.a[0] *= top_scale;
  m.a[3] *= top_scale;

  Motion2dResult result;
  std::vector<float> scratch;
  cv::Mat mapx, mapy, gx, gy, residual, usable, map_xy, map_frac, all_inside;
  std::array<cv::Mat, 3> sampled;  // P, gx, gy at the warped positions
  cv::Mat &warped = sampled[0], &wgx = sampled[1], &wgy = sampled[2];
  std::array<std::vector<float>, 8> jac;
  std::vector<float> wts, res;
  if (cur.cols > kMaxRow) throw std::invalid_argument("estimate_dominant_motion: rows longer than " + std::to_string(kMaxRow) + " px");
  for (int l = levels - 1; l >= 0; --l) {
    const cv::Mat& P = pp[static_cast<std::size_t>(l)];
    const cv::Mat& C = pc[static_cast<std::size_t>(l)];
    const cv::Mat& V = pv[static_cast<std::size_t>(l)];
    const double scale = std::ldexp(1.0, -l);
    const double cx = cx0 * scale, cy = cy0 * scale;
    const double s = std::max(P.cols, P.rows) / 2.0;  // coordinate normalisation for conditioning
    const int border = config.wrap_x ? cv::BORDER_WRAP : cv::BORDER_REPLICATE;
    const int iters = l == 0 ? config.finest_iterations : config.iterations;
    if (iters > 0) {  // (no gradients for a level that is not iterated)
      wrap_sobel(P, gx, 1, 0, config.wrap_x);
      wrap_sobel(P, gy, 0, 1, config.wrap_x);
      all_inside.create(C.size(), CV_8UC1);
      all_inside.setTo(1);
    }
    const int stride = l == 0 ? 2 : 1;  // the finest level has pixels to spare: sample a quincunx half
    // The normalised column of each pixel, as the Jacobian below takes it (one division per column
    // of the level, not per pixel and iteration).
    std::vector<float> dxn_of(static_cast<std::size_t>(C.cols));
    for (int x = 0; x < C.cols; ++x) dxn_of[static_cast<std::size_t>(x)] = static_cast<float>((x - cx) / s);
    for (int it = 0; it < iters; ++it) {
      affine_maps(m, C.size(), cx, cy, mapx, mapy);
      if (config.wrap_x) {
        // The three warps in one pass, the map decoded once: cv::remap's samples bit for bit (×1 + 0
        // changes at most a zero's sign, which no sum or product below sees).
        cv::convertMaps(mapx, mapy, map_xy, map_frac, CV_16SC2, false);
        const std::array<cv::Mat, 3> sources = {P, gx, gy};
        carry_stack_frames(sources, sampled, {}, {}, map_xy, map_frac, cv::Mat(), all_inside, 1.f, 0.f);
      } else {
        cv::remap(P, warped, mapx, mapy, cv::INTER_LINEAR, border);
        cv::remap(gx, wgx, mapx, mapy, cv::INTER_LINEAR, border);
        cv::remap(gy, wgy, mapx, mapy, cv::INTER_LINEAR, border);
      }
      residual.create(C.size(), CV_32FC1);
      usable.create(C.size(), CV_8UC1);
      const auto g1 = static_cast<float>(1.0 + m.gain), off = static_cast<float>(m.offset);
      for (int y = 0; y < C.rows; ++y) {
        const auto* c = C.ptr<float>(y);
        const auto* w = warped.ptr<float>(y);
        const auto* v = V.ptr<std::uint8_t>(y);
        const auto* mx = mapx.ptr<float>(y);
        const auto* my = mapy.ptr<float>(y);
        auto* r = residual.ptr<float>(y);
        auto* u = usable.ptr<std::uint8_t>(y);
        for (int x = 0; x < C.cols; ++x) {
          const bool ok = v[x] && inside(mx[x], my[x], C.cols, C.rows, config.wrap_x);
          u[x] = ok ? 1 : 0;
          r[x] = ok ? c[x] - g1 * w[x] - off : 0.f;
        }
      }
      const double sigma = robust_sigma(residual, usable, config.min_sigma, scratch);
      const double cut = config.tukey_c * sigma;
      const double inv_cut2 = 1.0 / (cut * cut);
      // Normal equations A·d = b of the weighted Gauss–Newton step, J = ∂r/∂(a0..a5, gain, offset)
      // (signs folded into b). Row by row: the weighted Jacobian columns go into float arrays, then
      // the 36 entries of A's upper triangle and the 8 of b are row dot products (vectorised), summed
      // over rows in double.
      Eigen::Matrix<double, 8, 8> A = Eigen::Matrix<double, 8, 8>::Zero();
      Eigen::Matrix<double, 8, 1> b = Eigen::Matrix<double, 8, 1>::Zero();
      std::size_t n_used = 0, n_inlier = 0;
      for (auto& col : jac) col.resize(static_cast<std::size_t>(C.cols));
      wts.resize(static_cast<std::size_t>(C.cols));
      res.resize(static_cast<std::size_t>(C.cols));
      for (int y = 0; y < C.rows; ++y) {
        const auto* r = residual.ptr<float>(y);
        const auto* u = usable.ptr<std::uint8_t>(y);
        const auto* w = warped.ptr<float>(y);
        const auto* ggx = wgx.ptr<float>(y);
        const auto* ggy = wgy.ptr<float>(y);
        const auto dyn = static_cast<float>((y - cy) / s);
        std::size_t k = 0;
        for (int x = (stride == 2 ? (y & 1) : 0); x < C.cols; x += stride) {
          if (!u[x]) continue;
          ++n_used;
          const double rr = r[x];
          const double q = rr * rr * inv_cut2;
          if (q >= 1.0) continue;
          ++n_inlier;
          const float dxn = dxn_of[static_cast<std::size_t>(x)];
          const float fx = g1 * ggx[x], fy = g1 * ggy[x];
          jac[0][k] = fx;
          jac[1][k] = fx * dxn;
          jac[2][k] = fx * dyn;
          jac[3][k] = fy;
          jac[4][k] = fy * dxn;
          jac[5][k] = fy * dyn;
          jac[6][k] = w[x];
          jac[7][k] = 1.f;
          wts[k] = static_cast<float>((1.0 - q) * (1.0 - q));
          res[k] = r[x];
          ++k;
        }
        if (k == 0) continue;
        // Column a of A's lower triangle and b[a] are the 9 − a dot products of the weighted
        // column a with the residual and columns a..7, computed four at a time in one pass.
        for (int a = 0; a < 8; ++a) {
          const float* ja = jac[static_cast<std::size_t>(a)].data();
          float wa[kMaxRow];
          for (std::size_t t = 0; t < k; ++t) wa[t] = wts[t] * ja[t];
          std::array<const float*, 9> with{};
          with[0] = res.data();
          for (int c = a; c < 8; ++c) with[static_cast<std::size_t>(c - a + 1)] = jac[static_cast<std::size_t>(c)].data();
          const int count = 9 - a;
          float sums[9];
          int q = 0;
          for (; q + 4 <= count; q += 4)
            dots<4>(wa, {with[static_cast<std::size_t>(q)], with[static_cast<std::size_t>(q + 1)], with[static_cast<std::size_t>(q + 2)],
                         with[static_cast<std::size_t>(q + 3)]}, k, sums + q);
          for (; q < count; ++q) dots<1>(wa, {with[static_cast<std::size_t>(q)]}, k, sums + q);
          b[a] += sums[0];
          for (int c = a; c < 8; ++c) A(c, a) += sums[c - a + 1];
        }
      }
      if (n_inlier < 64) {
        result.ok = false;
        result.model = m;
        return result;
      }
      A = A.selfadjointView<Eigen::Lower>();
      // Small Tikhonov term keeps textureless directions (e.g. a blank wall) from blowing up.
      const double trace = A.trace() / 8.0;
      A.diagonal().array() += 1e-9 * trace + 1e-12;
      const Eigen::Matrix<double, 8, 1> d = A.ldlt().solve(b);
      if (!d.allFinite()) {
        result.ok = false;
        result.model = m;
        return result;
      }
      m.a[0] += d[0];
      m.a[1] += d[1] / s;
      m.a[2] += d[2] / s;
      m.a[3] += d[3];
      m.a[4] += d[4] / s;
      m.a[5] += d[5] / s;
      m.gain += d[6];
      m.offset += d[7];
      result.sigma = sigma;
      result.inlier_ratio = static_cast<double>(n_inlier) / static_cast<double>(std::max<std::size_t>(1, n_used));
    }
    if (l > 0) {
      m.a[0] *= 2.0;
      m.a[3] *= 2.0;
    }
  }
  result.model = m;
  result.ok = true;
  return result;
}

}  // namespace panohead::perception
