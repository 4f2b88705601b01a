#include "panohead/perception/panorama.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2: the x86-64 baseline, no -march needed
#endif
#include <numbers>
#include <utility>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace panohead::perception {

double PanoramaSpec::azimuth_step_rad() const { return 2.0 * std::numbers::pi / width_px; }
double PanoramaSpec::elevation_step_rad() const { return (elevation_max_rad - elevation_min_rad) / height_px; }
double PanoramaSpec::col_to_azimuth(double col) const { return -std::numbers::pi + (col + 0.5) * azimuth_step_rad(); }
double PanoramaSpec::row_to_elevation(double row) const { return elevation_max_rad - (row + 0.5) * elevation_step_rad(); }
double PanoramaSpec::azimuth_to_col(double azimuth_rad) const {
  double c = (azimuth_rad + std::numbers::pi) / azimuth_step_rad() - 0.5;
  c = std::fmod(c + 0.5, static_cast<double>(width_px));
  if (c < 0) c += width_px;
  return c - 0.5;
}
double PanoramaSpec::elevation_to_row(double elevation_rad) const {
  return (elevation_max_rad - elevation_rad) / elevation_step_rad() - 0.5;
}
Eigen::Vector3d PanoramaSpec::direction(double col, double row) const {
  const double a = col_to_azimuth(col), e = row_to_elevation(row);
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

PanoramaMap build_panorama_map(const PanoramaSpec& spec, const RayToPixel& ray_to_pixel, cv::Size full_size) {
  PanoramaMap m;
  m.spec = spec;
  cv::Mat mapx(spec.height_px, spec.width_px, CV_32FC1), mapy(spec.height_px, spec.width_px, CV_32FC1);
  m.valid = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  m.full_size = full_size;
  m.block_xy = cv::Mat(spec.height_px, spec.width_px, CV_32SC2, cv::Scalar(-1, -1));
  const int block = 1 << spec.level;
  // pyrDown keeps pixel centres at even source pixels: x_level = x_full / 2^level.
  const double s = std::ldexp(1.0, -spec.level);
  const double w_l = std::ceil(full_size.width * s), h_l = std::ceil(full_size.height * s);
  for (int i = 0; i < spec.height_px; ++i) {
    for (int j = 0; j < spec.width_px; ++j) {
      const auto px = ray_to_pixel(spec.direction(j, i));
      float u = -10.f, v = -10.f;
      if (px) {
        const double ul = (*px)[0] * s, vl = (*px)[1] * s;
        if (ul >= 0 && vl >= 0 && ul <= w_l - 1 && vl <= h_l - 1) {
          u = static_cast<float>(ul);
          v = static_cast<float>(vl);
          m.valid.at<std::uint8_t>(i, j) = 255;
          // Block of `block` pixels whose centre x0 + (block − 1)/2 is within ½ px of the ray's pixel.
          const int x0 = static_cast<int>(std::lround((*px)[0] - 0.5 * (block - 1)));
          const int y0 = static_cast<int>(std::lround((*px)[1] - 0.5 * (block - 1)));
          if (x0 >= 0 && y0 >= 0 && x0 + block <= full_size.width && y0 + block <= full_size.height)
            m.block_xy.at<cv::Vec2i>(i, j) = {x0, y0};
          else
            m.valid.at<std::uint8_t>(i, j) = 0;  // the block would leave the image: unseen either way
        }
      }
      mapx.at<float>(i, j) = u;
      mapy.at<float>(i, j) = v;
    }
  }
  cv::convertMaps(mapx, mapy, m.map1, m.map2, CV_16SC2);
  for (int i = 0; i < spec.height_px; ++i)
    for (int j = 0; j < spec.width_px; ++j)
      if (m.block_xy.at<cv::Vec2i>(i, j)[0] >= 0) m.block_order.push_back(i * spec.width_px + j);
  const auto key = [&](std::int32_t k) {
    const cv::Vec2i xy = m.block_xy.at<cv::Vec2i>(k / spec.width_px, k % spec.width_px);
    return static_cast<std::int64_t>(xy[1]) * full_size.width + xy[0];
  };
  std::sort(m.block_order.begin(), m.block_order.end(), [&](std::int32_t a, std::int32_t b) { return key(a) < key(b); });
  m.block_xy_in_order.reserve(m.block_order.size());
  for (const std::int32_t k : m.block_order) m.block_xy_in_order.push_back(m.block_xy.at<cv::Vec2i>(k / spec.width_px, k % spec.width_px));
  return m;
}

namespace {

template <int kChannels, int kLevel>
void block_average(const cv::Mat& src, const PanoramaMap& map, cv::Mat& panorama) {
  constexpr int kBlock = 1 << kLevel, kShift = 2 * kLevel, kRound = 1 << (kShift - 1);
  panorama.create(map.spec.height_px, map.spec.width_px, CV_MAKETYPE(CV_8U, kChannels));
  panorama.setTo(cv::Scalar::all(0));  // unseen pixels
  const std::size_t step = src.step[0];
  const cv::Vec2i* xy = map.block_xy_in_order.data();
  auto* out = panorama.ptr<std::uint8_t>(0);
  const auto block_start = [&](std::size_t b) {
    return src.ptr<std::uint8_t>(xy[b][1]) + static_cast<std::size_t>(xy[b][0]) * kChannels;
  };
  // The blocks are in frame order, but the frame (15 MB) is not in cache and each block starts
  // kBlock rows at once: the loop waited on those loads most of its time (perf). Fetch the rows of
  // the block kPrefetchAhead places ahead while this one is summed.
  constexpr std::size_t kPrefetchAhead = 16;
  const std::size_t n_blocks = map.block_order.size();
  for (std::size_t b = 0; b < n_blocks; ++b) {
    if (b + kPrefetchAhead < n_blocks) {
      const std::uint8_t* ahead = block_start(b + kPrefetchAhead);
      for (int r = 0; r < kBlock; ++r) __builtin_prefetch(ahead + static_cast<std::size_t>(r) * step);
    }
    const std::int32_t k = map.block_order[b];
    const std::uint8_t* p = block_start(b);
    std::uint8_t* o = out + static_cast<std::size_t>(k) * kChannels;
#if defined(__SSE2__)
    if constexpr (kChannels == 3 && kLevel == 2) {
      // The configured case (BGR, 4×4 blocks) in SSE2: each block row's 12 bytes as one 16-byte
      // load (unless the last row's would read past the frame), widened to 16-bit sums of the 4
      // rows, then the three channels' lanes added together: exact integer sums, so the same bytes
      // as the scalar loop below (perf: that loop's 48 byte loads and adds were most of the unwarp).
      if (p + 3 * step + 16 <= src.dataend) {
        const __m128i zero = _mm_setzero_si128();
        __m128i lo = zero, hi = zero;  // 16-bit sums of bytes 0..7 and 8..15 over the 4 rows
        for (int r = 0; r < 4; ++r) {
          const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + static_cast<std::size_t>(r) * step));
          lo = _mm_add_epi16(lo, _mm_unpacklo_epi8(v, zero));
          hi = _mm_add_epi16(hi, _mm_unpackhi_epi8(v, zero));
        }
        // lo = B0 G0 R0 B1 G1 R1 B2 G2, hi = R2 B3 G3 R3 (+ 4 bytes past the block, never added).
        const __m128i v = _mm_add_epi16(lo, _mm_slli_si128(hi, 4));          // lanes 2..5 += R2 B3 G3 R3
        const __m128i w = _mm_add_epi16(v, _mm_srli_si128(v, 6));            // lanes 0..2 += lanes 3..5
        const __m128i bgr = _mm_add_epi16(w, _mm_srli_si128(lo, 12));        // lanes 0, 1 += B2, G2
        const __m128i avg = _mm_srli_epi16(_mm_add_epi16(bgr, _mm_set1_epi16(kRound)), kShift);
        const auto bg = static_cast<std::uint32_t>(_mm_cvtsi128_si32(avg));
        o[0] = static_cast<std::uint8_t>(bg), o[1] = static_cast<std::uint8_t>(bg >> 16);
        o[2] = static_cast<std::uint8_t>(_mm_extract_epi16(avg, 2));
        continue;
      }
    }
#endif
    int sum[kChannels] = {};
    for (int r = 0; r < kBlock; ++r, p += step)
      for (int q = 0; q < kBlock * kChannels; ++q) sum[q % kChannels] += p[q];
    for (int c = 0; c < kChannels; ++c) o[c] = static_cast<std::uint8_t>((sum[c] + kRound) >> kShift);
  }
}

template <int kChannels>
bool block_average_at_level(const cv::Mat& src, const PanoramaMap& map, cv::Mat& panorama) {
  switch (map.spec.level) {
    case 1: block_average<kChannels, 1>(src, map, panorama); return true;
    case 2: block_average<kChannels, 2>(src, map, panorama); return true;
    case 3: block_average<kChannels, 3>(src, map, panorama); return true;
    case 4: block_average<kChannels, 4>(src, map, panorama); return true;
    default: return false;
  }
}

}  // namespace

void unwarp(const cv::Mat& omni_full, const PanoramaMap& map, cv::Mat& panorama) {
  if (map.spec.level >= 1 && omni_full.size() == map.full_size && map.block_xy_in_order.size() == map.block_order.size() &&
      !map.block_xy.empty()) {
    if (omni_full.type() == CV_8UC3 && block_average_at_level<3>(omni_full, map, panorama)) return;
    if (omni_full.type() == CV_8UC1 && block_average_at_level<1>(omni_full, map, panorama)) return;
  }
  cv::Mat reduced = omni_full, tmp;
  for (int l = 0; l < map.spec.level; ++l) {
    cv::pyrDown(reduced, tmp);
    reduced = tmp;
  }
  cv::remap(reduced, panorama, map.map1, map.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

void ego_warp_maps(const PanoramaSpec& spec, const Eigen::Matrix3d& r_rel, cv::Mat& mapx, cv::Mat& mapy) {
  mapx.create(spec.height_px, spec.width_px, CV_32FC1);
  mapy.create(spec.height_px, spec.width_px, CV_32FC1);
  // A rotation about z (a pure yaw, or nothing) is a horizontal shift of the panorama.
  if (std::fabs(r_rel(2, 2) - 1.0) < 1e-12) {
    const double shift = std::atan2(r_rel(1, 0), r_rel(0, 0)) / spec.azimuth_step_rad();
    for (int i = 0; i < spec.height_px; ++i) {
      auto* mx = mapx.ptr<float>(i);
      auto* my = mapy.ptr<float>(i);
      for (int j = 0; j < spec.width_px; ++j) {
        mx[j] = static_cast<float>(j + shift);
        my[j] = static_cast<float>(i);
      }
    }
    return;
  }
  // The map of a small rotation is smooth: compute it exactly on a grid every kStep pixels (as a
  // displacement, so the 360° wrap does not break the interpolation) and interpolate bilinearly
  // (error ≈ |∂²map|·kStep²/8, below 0.01 px for the few degrees between two frames; 2 trig calls
  // per pixel cost ≈ 5 ms per camera at 720×154).
  constexpr int kStep = 8;
  const int gw = (spec.width_px + kStep - 1) / kStep + 1, gh = (spec.height_px + kStep - 2) / kStep + 1;
  std::vector<double> gx(static_cast<std::size_t>(gw * gh)), gy(gx.size());
  const double w = spec.width_px;
  // direction(j, i) is cos e·cos a, cos e·sin a, sin e: a depends on the grid column only and e on
  // the grid row only, so their sines and cosines are taken once per column and per row (the same
  // values, the same products) instead of at every grid point.
  std::vector<double> cos_a(static_cast<std::size_t>(gw)), sin_a(cos_a.size()), cos_e(static_cast<std::size_t>(gh)),
      sin_e(cos_e.size());
  for (int gj = 0; gj < gw; ++gj) {
    const double a = spec.col_to_azimuth(gj * kStep);
    cos_a[static_cast<std::size_t>(gj)] = std::cos(a), sin_a[static_cast<std::size_t>(gj)] = std::sin(a);
  }
  for (int gi = 0; gi < gh; ++gi) {
    const double e = spec.row_to_elevation(std::min(gi * kStep, spec.height_px - 1));
    cos_e[static_cast<std::size_t>(gi)] = std::cos(e), sin_e[static_cast<std::size_t>(gi)] = std::sin(e);
  }
  for (int gi = 0; gi < gh; ++gi) {
    const int i = std::min(gi * kStep, spec.height_px - 1);
    const double ce = cos_e[static_cast<std::size_t>(gi)], se = sin_e[static_cast<std::size_t>(gi)];
    for (int gj = 0; gj < gw; ++gj) {
      const int j = gj * kStep;
      const Eigen::Vector3d d = r_rel * Eigen::Vector3d(ce * cos_a[static_cast<std::size_t>(gj)], ce * sin_a[static_cast<std::size_t>(gj)], se);
      const double col = spec.azimuth_to_col(std::atan2(d.y(), d.x()));
      const double row = spec.elevation_to_row(std::atan2(d.z(), std::hypot(d.x(), d.y())));
      gx[static_cast<std::size_t>(gi * gw + gj)] = std::remainder(col - j, w);
      gy[static_cast<std::size_t>(gi * gw + gj)] = row - i;
    }
  }
  // Bilinear interpolation, separated without changing a rounding: the horizontal step of grid row
  // gi, g(gi, gj)·(1 − fx) + g(gi, gj + 1)·fx, is the same for every pixel row of the cell band, so
  // it is computed once per grid row (two rows kept: the band's top and bottom), then each pixel is
  // top·(1 − fy) + bottom·fy as before (both loops vectorise).
  const int width = spec.width_px;
  std::array<double, kStep> frac_x{};
  for (int m = 0; m < kStep; ++m) frac_x[static_cast<std::size_t>(m)] = static_cast<double>(m) / kStep;
  std::vector<double> rows_x(2 * static_cast<std::size_t>(width)), rows_y(rows_x.size());
  const auto horizontal = [&](const std::vector<double>& g, int gi, double* out) {
    const double* grow = g.data() + static_cast<std::size_t>(gi * gw);
    for (int j0 = 0, gj = 0; j0 < width; j0 += kStep, ++gj) {
      const double left = grow[gj], right = grow[gj + 1];
      const int n = std::min(kStep, width - j0);
      for (int m = 0; m < n; ++m) {
        const double fx = frac_x[static_cast<std::size_t>(m)];
        out[j0 + m] = left * (1 - fx) + right * fx;
      }
    }
  };
  int band = -1;  // grid row whose horizontal step is in the first half of rows_x / rows_y
  for (int i = 0; i < spec.height_px; ++i) {
    auto* mx = mapx.ptr<float>(i);
    auto* my = mapy.ptr<float>(i);
    const int gi = std::min(i / kStep, gh - 2);
    const int i0 = gi * kStep, i1 = std::min((gi + 1) * kStep, spec.height_px - 1);
    const double fy = i1 > i0 ? static_cast<double>(i - i0) / (i1 - i0) : 0.0;
    if (gi != band) {
      for (auto [g, rows] : {std::pair{&gx, &rows_x}, std::pair{&gy, &rows_y}}) {
        horizontal(*g, gi, rows->data());
        horizontal(*g, gi + 1, rows->data() + width);
      }
      band = gi;
    }
    const double *top_x = rows_x.data(), *bottom_x = top_x + width, *top_y = rows_y.data(), *bottom_y = top_y + width;
    for (int j = 0; j < width; ++j) {
      mx[j] = static_cast<float>(j + (top_x[j] * (1 - fy) + bottom_x[j] * fy));
      my[j] = static_cast<float>(i + (top_y[j] * (1 - fy) + bottom_y[j] * fy));
    }
  }
}

}  // namespace panohead::perception
