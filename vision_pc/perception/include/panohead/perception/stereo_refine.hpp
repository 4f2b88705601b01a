#pragma once
// Full-resolution depth of one matched ROI (SPEC §3.5): the low-res panoramas (0.5°/px) give each
// region's centroid, whose triangulation is only as good as the two silhouettes agree. Here the
// region of 1-omni is resampled from the FULL-resolution omni images, only inside the ROI, on a
// longitude–latitude grid about the true baseline F1 → F3 (the epipolar planes are the grid's
// columns: a point keeps its longitude φ and moves along θ, the angle from the baseline), and
// matched against 3-omni by zero-mean normalised cross-correlation (ZNCC) over depth hypotheses:
//
//   hypothesis D (horizontal distance from the 1-omni axis — a vertical surface, like a person):
//   each template sample (φ, θ1) with elevation ε1 is the point X = F1 + D/cos ε1 · d1, seen from
//   F3 at θ3 = atan2(ρ sin θ1, ρ cos θ1 − B), ρ = D/cos ε1, B = |F3 − F1|; 3-omni is sampled there
//   (linear along its column). The best of `hypotheses` (uniform in 1/D over ±search_rel) is refined
//   by a parabola through the ZNCC of its neighbours. A peak at an end of the range (the centroid
//   triangulation was far off) starts a new search about that end, twice at most.
//
// Uncertainty from the correlation: with signal variance σ_t² (template) and ZNCC ρ, the noise
// variance is σ_n² = σ_t²·(1 − ρ)/ρ, and the disparity variance along θ is 2σ_n²/Σ(∂t/∂θ)²
// (the Cramér–Rao bound of SSD matching); σ_depth = |∂depth/∂θ3|·σ_θ.
//
// Only ROI-sized work at full resolution: at most `max_samples` template samples per region (the
// step grows for large regions), one cv::remap per camera of that size, no full-frame operation.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "panohead/geometry/stereo.hpp"
#include "panohead/perception/panorama.hpp"
#include "panohead/perception/segmentation.hpp"

namespace panohead::perception {

struct RefineConfig {
  bool enabled = true;
  double step_rad = 0.125 * 3.14159265358979323846 / 180.0;  // sample step at full resolution (≈ 1 px)
  int max_samples = 3000;      // template samples per region (the step grows beyond this)
  double search_rel = 0.35;    // depth hypotheses span D0·[1 − search_rel, 1 + search_rel]
  int hypotheses = 41;         // number of depth hypotheses (odd), uniform in inverse depth
  double min_zncc = 0.6;       // a peak below this is no match (the centroid depth is kept)
  int mask_dilate_px = 1;      // panorama pixels added around the region: its outline carries texture
};

struct RefinedDepth {
  bool valid = false;
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  // on the region's centroid ray from F1, rig frame
  double depth_m = 0.0, sigma_depth_m = 0.0;          // horizontal distance from the z axis (F2)
  double zncc = 0.0;
  int samples = 0;                                    // template samples used
};

class StereoRefiner {
 public:
  StereoRefiner(const geometry::StereoRig& stereo, const PanoramaSpec& spec, const RefineConfig& config);

  // bgr1, bgr3: the full-resolution frames (CV_8UC3); mask1: 1-omni's panorama moving mask (CV_8UC1,
  // spec-sized); r1: the 1-omni region; initial_m: the centroid triangulation (rig frame) that
  // centres the search. Invalid (never NaN) when the ROI leaves the images, the texture is flat,
  // the peak is weak or at the end of the search range.
  RefinedDepth refine(const cv::Mat& bgr1, const cv::Mat& bgr3, const cv::Mat& mask1, const Region& r1,
                      const Eigen::Vector3d& initial_m) const;

  const Eigen::Matrix3d& baseline_frame() const { return r_; }  // (e1 e2 e3), e3 = (F3 − F1)/B

 private:
  RefinedDepth refine_once(const cv::Mat& bgr1, const cv::Mat& bgr3, const cv::Mat& mask1, const Region& r1,
                           const Eigen::Vector3d& initial_m, bool& at_end) const;
  geometry::StereoRig stereo_;
  PanoramaSpec spec_;
  RefineConfig config_;
  Eigen::Vector3d f1_, f3_;
  double baseline_m_ = 0.0;
  Eigen::Matrix3d r_;
};

// Vertical extent of a region in its panorama: elevations of the top and bottom edges of the
// largest connected component inside r.bbox (the region itself). An edge is not "seen" when it
// touches the panorama's first/last row or the mirror's invalid area (`valid`, may be empty): there
// the field of view cuts the object and the edge is not the object's.
struct ElevationExtent {
  double top_rad = 0.0, bottom_rad = 0.0;
  bool top_seen = false, bottom_seen = false;
};
ElevationExtent region_elevation_extent(const cv::Mat& mask, const cv::Mat& valid, const Region& r,
                                        const PanoramaSpec& spec);

// The band of panorama pixels just below a region's bottom edge (largest component inside r.bbox):
// in each column whose lowest region pixel is within 2 rows of the bottom row, the rows
// bottom + skip_rows + 1 … bottom + skip_rows + rows, where seen (`valid`, may be empty) and not
// flagged in `mask` (another mover). Written into `band` (CV_8UC1, panorama-sized, 255 on the band);
// the returned Region has the band's bbox and centroid (area 0 when there is none).
Region region_bottom_band(const cv::Mat& mask, const cv::Mat& valid, const Region& r, const PanoramaSpec& spec,
                          int skip_rows, int rows, cv::Mat& band);

// The region's (largest component inside r.bbox) own pixels in its first (`top`) or last `share` of
// rows (at least 2 rows): the part of it nearest its top or bottom edge. Written into `band` (CV_8UC1,
// panorama-sized, 255 on the band); the returned Region has the band's bbox and centroid (area 0 when
// the region is empty).
Region region_end_band(const cv::Mat& mask, const Region& r, const PanoramaSpec& spec, bool top, double share,
                       cv::Mat& band);

// The region's (largest component inside r.bbox) top row, continued upward in frame t's panorama
// (pano_bgr, CV_8UC3, spec-sized) by at most max_rows: while the mean colour of a row's pixels in the
// top row's columns is nearer the region's top two rows' mean colour than the mean of the 2 pixels
// beside them on each side. The part of an object that did not move (the shoulder end of a swinging
// arm) differs from nothing stored and is not flagged. −1 when the region is empty.
int region_top_continued_row(const cv::Mat& mask, const cv::Mat& pano_bgr, const Region& r, const PanoramaSpec& spec,
                             int max_rows);

// Median over the rows of the region (largest component inside r.bbox) of its angular width, rad of
// azimuth: the width of a person's body without the swing of arms or legs. 0 when empty.
double region_median_width_rad(const cv::Mat& mask, const Region& r, const PanoramaSpec& spec);

}  // namespace panohead::perception
