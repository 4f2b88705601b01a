#pragma once
// Motion segmentation of one omni camera under head ego-motion (SPEC §3.2), in its low-res panorama.
//
// Per frame t:
//   1. predict the static world's motion t−1 → t from the head rotation (R_rel, ego_motion.hpp);
//   2. fit the residual dominant motion + illumination on top of it (motion2d.hpp);
//   3. carry a stack of the last N frames into frame t's coordinates and photometry with that
//      composed motion (one remap per stored frame per step), so the stack always shows the static
//      world as frame t sees it;
//   4. background = per-pixel median of the stack, over the samples that were not moving when stored
//      (selective update: no "ghost" where an object was, unlike frame differencing); where fewer than
//      min_history such samples remain (an object that stopped), all samples are used, so a stopped
//      object joins the background after ≈ N/2 frames — unless the pixel's last still value (the held
//      background) is at most held_background_frames old: then that is used, so a wide or slow mover
//      (a person pacing near the head, at its turning point) does not put itself into the background;
//   5. normalised residual n = |cur − bg| / √(σ² + (δ·|∇I|)²) (misregistration of δ px leaves ≈ δ·|∇I|),
//      moving where n > threshold; morphology, connected components (the 360° seam is joined).
//   6. ghosts (an object that was background and left): its outline (the edges across it,
//      across_outline) is in the background, not in frame t — removed, and absorbed into the
//      background once static (unchanged since t−1: a mover whose own copy the background holds a
//      few pixels behind can pass the outline test); a part of a ghost region that differs from
//      t−1, t−2 and the background, seeded where t−1 differed from the background too, is a mover
//      over its own stored copy and stays (ghost_moving_now);
//   7. illumination, not motion: a flagged pixel whose 5×5 neighbourhood keeps its texture
//      (normalised cross-correlation with the background ≥ shadow_ncc) while its brightness changed
//      by a factor in [1/shadow_ratio_max, shadow_ratio_max] is a shadow or a local lighting change;
//   8. lighting events: when the robust σ of frame − background jumps by more than
//      illumination_event_ratio from one frame to the next, most of the panorama changed at once
//      (a lamp switched on: no mover covers half the view), so the background no longer describes
//      the scene and no region is reported for that frame (the stack is updated as usual).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <deque>
#include <utility>
#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>
#include <vector>

#include "panohead/perception/motion2d.hpp"
#include "panohead/perception/panorama.hpp"
#include "panohead/perception/stack_carry.hpp"

namespace panohead::perception {

struct SegmentationConfig {
  Motion2dConfig motion{.levels = 3, .iterations = 4, .finest_iterations = 0, .tukey_c = 4.685,
                        .min_sigma = 1.0, .wrap_x = true};
  double threshold = 4.0;         // normalised residual threshold (robust standard deviations)
  double misregistration_px = 0.5;  // δ above: alignment tolerance, panorama pixels
  int history_frames = 8;         // N above: stored past frames (background median), [3, 15]
  int min_history = 3;            // no decision before this many past frames are stored
  int close_px = 5;               // closing kernel (merges fragments of one object), pixels, odd
  int open_px = 3;                // opening kernel (removes specks), pixels, odd
  int min_area_px = 30;           // smallest region kept, panorama pixels
  // Smallest region kept as the other camera's partner of a region of ≥ min_area_px (the pair
  // must pass the stereo match): a thin mover can lose most of its pixels in one view only (a
  // still copy of it stored there, its edges against a different wall). ≤ min_area_px; equal: off.
  int min_partner_area_px = 15;
  int valid_erode_px = 2;         // margin kept from the mirror ring's edges, pixels
  int vertical_close_px = 19;     // extra vertical closing (joins a person's torso and legs), pixels
  int moving_dilate_px = 2;       // moving mask dilation before it is excluded from the background
  double shadow_ncc = 0.85;       // texture kept above this NCC → illumination change (0 disables)
  double shadow_ratio_max = 3.0;  // brightness ratio range of an illumination change
  double ghost_edge_ratio = 1.2;  // region outline stronger in the background than now → ghost (0 disables)
  int parallax_px = 2;            // a flagged 3×3 patch matching the background within ±this shift is static (0 disables)
  int illumination_window_px = 16;     // window of the local gain/offset illumination fit (laid every half), px (≤ 1 disables)
  double illumination_fit_sigma = 2.0; // window rms residual (robust σ units) up to which light explains a change
  double illumination_region_share = 0.6;  // a region light explains this much of is dropped whole
  double static_change_share = 0.05;  // a region with fewer pixels changed since t−1 is static: absorbed (0 disables)
  double stopped_mover_change_share = 0.02;  // the same for a region half in t−1's output (a mover there): static below this
  bool bootstrap = true;              // decide from the third frame on, labelling the first two by three-frame differencing
  bool bootstrap_difference_mask = true;  // the bootstrap frame's output also where it differs from both stored frames (not stored)
  bool bootstrap_second_frame = true;  // with bootstrap: the second frame's output where it differs from the first (not stored)
  bool relabel_by_differencing = true;  // stored t−1 also marked moving where it differs from t−2 and t (a missed mover)
  int held_background_frames = 24;    // fewer than min_history still samples: the last still value up to this old, frames (0 disables)
  double illumination_event_ratio = 3.0;  // residual σ above this × the previous frame's: lighting event, no regions (0 disables)
  // While the stack and the held background hold no carried frame (no carry for more than
  // max(history_frames, held_background_frames) frames: a still head), nothing was interpolated:
  // δ = 0, no parallax test, and light must keep the texture in place — at the pixels whose
  // background is the median of still samples (not a fallback: held value, median of all samples;
  // see docs/perception.md).
  bool exact_when_still = true;
  // A ghost region's part where frame t differs from t−1, t−2 and the background is moving now
  // when a piece of it (≥ min_area_px) also had t−1 differ from the background (not the frame an
  // object leaves): it returns to the mask (a mover swinging back over its own stored copy).
  bool ghost_moving_now = true;
  // A ghost region that changed since t−1 holds a mover over its own stored copy if frame t has,
  // inside it, at least ghost_new_edge_px pixels whose edge (per axis) exceeds this × both the
  // background's and t−1's nearby (3×3): its part near them returns to the mask (0 disables).
  double ghost_new_edge_ratio = 2.0;
  int ghost_new_edge_px = 5;
  int ghost_new_edge_extent_px = 10;  // ... spread over at least this (bounding box's longer side)
  int ghost_new_edge_reach_px = 2;  // the mover kept: the region's pixels this close to a new edge
};

struct Region {
  double azimuth_rad = 0.0;     // centroid, from the camera's viewpoint (rig axes)
  double elevation_rad = 0.0;
  double col = 0.0, row = 0.0;  // centroid in panorama pixels
  double area_px = 0.0;         // panorama pixels
  double solid_angle_sr = 0.0;
  cv::Rect bbox;                // panorama pixels (may extend past the seam: x + width > W)
  double motion = 0.0;          // mean normalised residual inside the region (dimensionless, ≥ 0)
  cv::Vec3d rgb_mean{};         // 0..255, R, G, B
  cv::Vec3d rgb_var{};          // variance per channel, (0..255)²
};

struct SegmentationStats {
  double ego_ms = 0.0, dominant_ms = 0.0, residual_ms = 0.0, regions_ms = 0.0;
  Motion2dResult dominant;      // the t−1 → t fit
  bool have_prediction = false; // a joint state was available for the ego-motion prediction
  double noise_sigma = 0.0;     // robust σ of frame − background (grey levels; 0: no decision this frame)
  bool illumination_event = false;  // the σ jumped (illumination_event_ratio): no regions reported
};

// Connected regions of a binary panorama mask (CV_8UC1) with their features; `score` (CV_32FC1,
// may be empty) gives each region's motion value. The 360° seam is joined.
std::vector<Region> extract_regions(const cv::Mat& mask, const cv::Mat& score, const cv::Mat& bgr,
                                    const PanoramaSpec& spec, int min_area_px);

// Comparators (i < j: min to i, max to j) of a sorting network for n values (Batcher's odd–even
// merge sort): the background median sorts every pixel's samples with the same branch-free sequence.
std::vector<std::pair<int, int>> batcher_network(int n);

// ∂x I, ∂y I and |∇I| (3×3 Sobel / 8, 360° wrap) of a CV_32FC1 panorama with unseen (NaN)
// pixels as 0: the outline strengths of the ghost tests; finite everywhere.
struct EdgeImages {
  cv::Mat dx, dy, magnitude;  // CV_32FC1, grey levels per pixel
};
EdgeImages edge_images(const cv::Mat& img);
// The same on rows [rows.first, rows.second) only (the rows a mask's pixels hold), 0 elsewhere.
EdgeImages edge_images(const cv::Mat& img, std::pair<int, int> rows);

// Strength of the edge across a region's outline at its pixel (row, col), for the ghost tests,
// with n the outline's normal, the 3×3 Sobel of `region` (CV_8UC1; rows beyond the panorama count
// as inside, columns wrap), and |∇I| where n = 0 (a part one pixel wide). An object's border lies
// along its outline; a texture's edges that run across it add nothing.
//   axes:       (|∂x I|·|n_x| + |∂y I|·|n_y|) / |n| — a horizontal stripe at a vertical stretch of
//               the outline adds nothing;
//   projection: |∇I·n| / |n| — nor does an edge running across a diagonal stretch (axes counts it).
struct OutlineEdge {
  float axes = 0.f, projection = 0.f;
};
OutlineEdge across_outline(const EdgeImages& e, const cv::Mat& region, int row, int col);
// The same in frame t and in the background, the normal computed once.
std::pair<OutlineEdge, OutlineEdge> across_outline(const EdgeImages& cur, const EdgeImages& bg, const cv::Mat& region,
                                                   int row, int col);

// Morphological clean-up with horizontal wrap (close then open).
void clean_mask(cv::Mat& mask, int close_px, int open_px);
// cv::dilate(src, dst, kernel) of a CV_8UC1 mask (default border), computed only on the rows near
// its set pixels; dst may be src.
void dilate_near_set(const cv::Mat& src, cv::Mat& dst, const cv::Mat& kernel);

class MotionSegmenter {
 public:
  MotionSegmenter(PanoramaSpec spec, cv::Mat valid, SegmentationConfig config);
  // Feeds panorama t (CV_8UC3, BGR) with the rig orientation in the base frame at its time
  // (R_BR = R_BH · R_HR; pass `known_pose` false when no joint state was available: then only the
  // image-based dominant motion is compensated). Returns the regions moving at t (none for the
  // first two frames; the third is decided by the bootstrap, with `bootstrap`, else none until
  // `min_history` frames were seen).
  std::vector<Region> process(const cv::Mat& pano_bgr, const Eigen::Matrix3d& r_base_rig, bool known_pose,
                              SegmentationStats* stats = nullptr);
  const cv::Mat& last_mask() const { return mask_; }
  const cv::Mat& last_score() const { return score_; }
  void reset();

 private:
  void suppress_illumination(const cv::Mat& cur, const cv::Mat& background, cv::Mat& mask) const;
  // Robust σ of frame t − stored t−1, and the pixels of `mid` that differ from both `a` and `b` by
  // the residual test's rule with it (three-frame differencing; cleaned, and dilated like a decision
  // unless `dilate` is false).
  double difference_sigma(const cv::Mat& cur);
  cv::Mat differs_from_both(const cv::Mat& mid, const cv::Mat& a, const cv::Mat& b, double sigma_d, bool dilate = true) const;
  // The bootstrap frame's output mask (bootstrap_difference_mask): its residual mask before the
  // ghost and static tests, joined to where frame 2 differs from both stored frames, then tested.
  cv::Mat bootstrap_output(const cv::Mat& cur, const cv::Mat& background, const cv::Mat& residual_mask, cv::Mat& changed,
                           double noise_sigma, double sigma_d, const cv::Mat& movers_at_last) const;
  // The second frame's output mask (bootstrap_second_frame): where it differs from frame 0, less
  // the regions whose outline frame 0 holds (the places a mover left).
  cv::Mat second_frame_output(const cv::Mat& cur, double sigma_d) const;
  // The output mask's cleaning: opening/closing, then the vertical closing (a walker's torso and feet).
  void close_output_mask(cv::Mat& mask) const;
  void relabel_missed_movers(const cv::Mat& cur, double sigma_d);
  // `changed`: changed_since_last()'s mask of frame t (the tests below all use the same rule).
  cv::Mat changed_since_last(const cv::Mat& cur, double sigma) const;
  cv::Mat remove_fused_ghosts(const cv::Mat& changed, const EdgeImages& cur_edge, const EdgeImages& bg_edge,
                              cv::Mat& mask) const;
  cv::Mat remove_static_regions(const cv::Mat& changed, cv::Mat& mask, const cv::Mat& movers_at_last = cv::Mat()) const;
  cv::Mat rescue_movers_from_ghosts(const cv::Mat& changed, const EdgeImages& cur_edge, const EdgeImages& bg_edge,
                                    cv::Mat& ghosts, cv::Mat& mask) const;
  cv::Mat rescue_moving_now_from_ghosts(const cv::Mat& cur, const cv::Mat& background, const cv::Mat& changed,
                                        double sigma_d, cv::Mat& ghosts, cv::Mat& mask) const;
  void suppress_misregistration(const cv::Mat& cur, const cv::Mat& background, double sigma, cv::Mat& mask) const;
  void suppress_local_illumination(const cv::Mat& cur, const cv::Mat& background, double sigma, cv::Mat& mask) const;
  cv::Mat remove_ghosts(const EdgeImages& cur_edge, const EdgeImages& bg_edge, cv::Mat& mask) const;
  void keep_ghosts_with_new_edges(const cv::Mat& changed, const EdgeImages& cur_edge, const EdgeImages& bg_edge,
                                  double sigma, cv::Mat& ghosts, cv::Mat& mask) const;
  void label_first_frames(const cv::Mat& cur, double sigma_d);

  PanoramaSpec spec_;
  cv::Mat valid_;
  SegmentationConfig config_;
  struct Past {
    cv::Mat gray;    // CV_32FC1, NaN = unseen, in the last frame's coordinates and photometry
    cv::Mat moving;  // CV_8UC1, the (dilated) moving mask it had: not background there
  };
  std::deque<Past> stack_;
  cv::Mat held_, held_age_;    // last value seen while not moving (CV_32FC1, NaN = none), its age in frames (CV_8UC1, saturating)
  cv::Mat last_gray_;          // frame t−1 as seen (NaN outside the mirror)
  Eigen::Matrix3d last_pose_ = Eigen::Matrix3d::Identity();
  bool last_known_ = false;
  double last_noise_sigma_ = 0.0;  // σ of the last decided frame (0: none yet)
  int frames_since_carry_ = kNeverCarried;  // frames since the stack was last carried (saturating)
  cv::Mat exact_px_;  // CV_8UC1, this frame's pixels decided exactly (exact_ and a still-sample median)
  bool exact_ = false;  // exact_when_still applies to this frame's decision
  static constexpr int kNeverCarried = 1 << 20;
  double misregistration_px() const { return exact_ ? 0.0 : config_.misregistration_px; }
  AffineIllum seed_{};
  cv::Mat mask_, score_, gradient_noise_;
  std::vector<std::pair<int, int>> sorting_network_;
  std::vector<float> median_still_, median_all_;  // per-row scratch of the background median
  std::vector<int> median_n_still_, median_n_all_;
  std::vector<float> sigma_samples_;  // the robust σ's samples (residual, three-frame difference), reused
  std::vector<cv::Mat> carry_gray_, carry_mask_;  // the stack's previous buffers, reused by the next carry
  cv::Mat everywhere_;  // CV_8UC1, all set: a carry that samples every pixel, as cv::remap does
};

// OpenCV MOG2 on the same panoramas, with the same clean-up and region extraction: the baseline.
class Mog2Segmenter {
 public:
  Mog2Segmenter(PanoramaSpec spec, cv::Mat valid, const SegmentationConfig& config);
  std::vector<Region> process(const cv::Mat& pano_bgr);
  const cv::Mat& last_mask() const { return mask_; }

 private:
  PanoramaSpec spec_;
  cv::Mat valid_, mask_;
  SegmentationConfig config_;
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog2_;
  int frames_ = 0;
};

}  // namespace panohead::perception
