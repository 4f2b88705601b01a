#pragma once
// The perception pipeline of SPEC §3 (paper Table II, improved), one frame pair at a time:
//   1. both omni frames → low-res panoramas (pyrDown + one precomputed remap), in parallel;
//   2. ego-motion-compensated motion segmentation per camera (segmentation.hpp), in parallel;
//   3. region features (area, centroid (α, ε), RGB mean/variance, motion);
//   4. 1-omni ↔ 3-omni matching: the two centroid rays must meet (the rig's epipolar constraint,
//      checked by the geometry library's triangulation) and the features must agree;
//   5. depth with σ by triangulation through the geometry library, plus corrected Eq. 14 through
//      the 1-desired rectification where it is defined (not in the epipole bands);
//   6. tracking and attention (tracker.hpp, attention.hpp).
// Angles out are seen from F2 in the rig frame (docs/frames.md). Time is passed in (image stamps).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "panohead/geometry/rig.hpp"
#include "panohead/geometry/stereo.hpp"
#include "panohead/perception/attention.hpp"
#include "panohead/perception/ego_motion.hpp"
#include "panohead/perception/panorama.hpp"
#include "panohead/perception/segmentation.hpp"
#include "panohead/perception/stereo_refine.hpp"
#include "panohead/perception/tracker.hpp"

namespace panohead::config { class Section; }

namespace panohead::perception {

struct MatchConfig {
  double max_gap_rad = 0.035;   // centroid rays must pass within this angle (seen from the nearer viewpoint)
  double color_weight = 1.0;    // weight of the RGB-mean distance (in pooled standard deviations)
  double area_weight = 0.5;     // weight of |log(solid angle 1 / solid angle 3)|
  double max_cost = 6.0;        // pairs costlier than this are not matched
  double min_depth_m = 0.2;     // nearer than this is not a plausible object
  double max_depth_m = 10.0;
};

// A track seen whole remembers its object's height; later, seen with both edges but shorter than
// (1 − height_share) × that height while its top is within top_tolerance_m of where it was, its bottom
// is taken as hidden (furniture in front: the edge seen is the occluder's) and its centre is its top
// minus half the remembered height (height_share 0: off).
struct HiddenBottomRule {
  double height_share = 0.25;
  double top_tolerance_m = 0.1;
};

struct PipelineConfig {
  int panorama_width_px = 720;          // columns over 360°
  double panorama_step_deg = 0.5;       // elevation step (rows) — square pixels with 720 columns
  int panorama_level = 2;               // pyrDown steps before unwarping
  SegmentationConfig segmentation;
  MatchConfig match;
  TrackerConfig tracker;
  AttentionConfig attention;
  double sigma_px = 0.5;                // pixel noise for depth uncertainty (1σ)
  RefineConfig refine;                  // full-resolution ZNCC depth inside each matched ROI
  int refine_max_objects = 4;           // only the nearest this many objects per frame (time bound)
  // The correlation measures the visible surface; an object's centre lies behind it. For a round
  // object (cylinder: the mean depth of its visible surface is π/4 of the radius in front of the
  // axis) the centre is this factor × half the region's width behind the surface (0: report the surface).
  double surface_to_centre = 0.785;
  // Which point of an object is reported: its regions' centroid rays, or the centre of its vertical
  // (base-frame z) 3-D extent (top and bottom edges of both regions at the object's depth; where the
  // field of view cuts the bottom, the top minus half the height its track had when seen whole, else
  // the middle of the top and the floor (floor_z_m); else the centroid) — a person's silhouette
  // centroid lies 2–6° above its centre (perfect masks, 1.7–3 m).
  enum class Direction { kCentroid, kExtentCentre } direction = Direction::kExtentCentre;
  // Height of the floor in the neck base frame (installation; nothing: not known). With extent_centre,
  // an object whose top is seen but whose bottom the field of view cuts in every camera is taken to
  // stand on it: centre = middle of its top and the floor (unless its track remembers its height).
  // Default: the default robot, neck pivot 1.25 m above the floor (hil/scenarios/_room.yaml, docs/render.md).
  std::optional<double> floor_z_m = -1.25;
  HiddenBottomRule hidden_bottom;
  // Bottom hidden by something in front, seen in this frame (extent_centre, needs floor_z_m and the
  // full-res step): when the bottom edge is more than 0.1 m above the floor (at the floor it is the
  // object's own contact), the band of 8 panorama rows just below 1-omni's region (2 rows left out:
  // the mover's own unflagged margin) is correlated like an ROI; a depth below (1 − this) × the
  // object's depth means the region's bottom edge is the top contour of something in front (a crate,
  // a sofa, a ball before a person's feet), not the object's: its extent is neither measured nor
  // remembered, and its centre is the middle of its top and the floor (or its top − half its
  // remembered height). Below an arm or a ball in the air the band is what is behind it. 0: off.
  double occluder_depth_share = 0.12;
  // Extent above the floor (extent_centre, full-res step): when its 1-omni region's bottom quarter does
  // not correlate (no ZNCC peak) while its top quarter does, that quarter is taken for the place the
  // object just left, fused below it (an arm raised off the rest place the background holds, hil.eval
  // case 3), not its surface: both regions' bottoms are put at their bottom quarter's top, and no
  // occluder is looked for below. false: the whole extent is measured.
  bool cut_uncorrelated_bottom = true;
  // Extent above the floor (extent_centre): each region's top is continued upward by at most this many
  // panorama rows over frame t's pixels that look like the region's top, not like what is beside them
  // (region_top_continued_row): the end of an object that barely moves (an arm's shoulder end) is in
  // the stored frames too and is not flagged. 0: off.
  int top_continuation_rows = 6;
  // The continued tops of the two cameras, put at the object's distance, agree in height within one
  // panorama row's height there (the top is one edge both see): the lower one is continued further,
  // within top_continuation_rows (agreeing_tops). false: each camera's continuation as found.
  bool top_continuation_agree = true;
  // Extent above the floor, not occluded: the two cameras' bottoms, put at the object's distance, agree
  // in height within one panorama row's height there; the lower one is raised to the higher
  // (agreeing_bottoms: a region's bottom fails low, with the place the object left fused below it).
  // false: each camera's bottom as found.
  bool bottom_agree = true;
  // Extent above the floor tilted in depth (its ends correlated at depths differing by more than
  // tan 15° of its height): its centre is put at the mean of its ends' depths (the region's depth plus
  // the mean of the two offsets), not at the whole region's correlated depth. false: the region's depth.
  bool centre_between_ends = true;
  bool parallel = true;                 // both cameras on two threads
  // Which segmentation feeds matching: ours, or OpenCV MOG2 on the same panoramas (the baseline).
  enum class Segmenter { kEgoMotion, kMog2 } segmenter = Segmenter::kEgoMotion;
};

// Reads the perception keys of config/vision_pc.yaml (section by section, each key with its range).
PipelineConfig read_pipeline_config(const config::Section& root);

struct StereoObject {
  double azimuth_rad = 0.0, elevation_rad = 0.0;  // from F2
  double depth_m = 0.0, sigma_depth_m = 0.0;      // triangulated
  std::optional<double> depth_eq14_m;             // via 1-desired, when defined
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  // the reported point (rig frame)
  std::optional<double> top_z_m;                  // base-axes z (about the rig origin) of its top edge, when seen
  std::optional<double> height_m;                 // its vertical extent, when both edges are seen
  bool stands = false;                            // both edges seen, the bottom one at the floor (or no floor known)
  bool refined = false;                           // depth from the full-resolution correlation
  double zncc = 0.0;                              // its correlation peak (0 when not refined)
  double motion_score = 0.0;                      // mean normalised residual of the two regions
  Region r1, r3;
};

struct StageTimes {
  double unwarp_ms = 0, ego_ms = 0, dominant_ms = 0, residual_ms = 0, regions_ms = 0;  // per camera, summed
  double segment_wall_ms = 0;  // wall time of steps 1–3 for both cameras (parallel)
  double match_ms = 0, refine_ms = 0, track_ms = 0, total_ms = 0;
};

struct FrameResult {
  std::int64_t stamp_ns = 0;
  std::vector<StereoObject> detections;  // this frame's matched movers
  std::vector<Track> tracks;             // live tracks (seen now, coasting, or static)
  std::optional<int> target;             // attention: a track id, or nothing (hold)
  AttentionDecision decision;
  std::array<std::vector<Region>, 2> regions;       // per camera (1-omni, 3-omni)
  bool have_pose = false;
  StageTimes times;
};

// (α, ε, depth) of o.point_m seen from F2.
void set_direction_from_point(StereoObject& o, const Eigen::Vector3d& f2);

// The two cameras' tops of one object (elevations, rad; rows_grown: the rows each was continued by,
// PipelineConfig::top_continuation_agree): while their heights (height_m(camera, elevation), the
// edge put at the object's distance) differ by more than tolerance_m, the lower one is raised by
// one row of row_rad, up to max_rows continued rows in all. Returns the tops.
std::array<double, 2> agreeing_tops(std::array<double, 2> top_rad, std::array<int, 2> rows_grown, int max_rows,
                                    double row_rad, double tolerance_m,
                                    const std::function<double(std::size_t, double)>& height_m);

// The two cameras' bottoms of one object (elevations, rad; PipelineConfig::bottom_agree): while their
// heights (height_m(camera, elevation), the edge put at the object's distance) differ by more than
// tolerance_m, the lower one is raised by one row of row_rad, never to its camera's top (top_rad).
// Returns the bottoms.
std::array<double, 2> agreeing_bottoms(std::array<double, 2> bottom_rad, std::array<double, 2> top_rad, double row_rad,
                                       double tolerance_m, const std::function<double(std::size_t, double)>& height_m);

// What a track remembers of its object from the last frame it was seen whole (both edges): its
// vertical extent and the height of its top (base frame z about the neck pivot).
struct RememberedExtent {
  double height_m = 0.0, top_z_m = 0.0;
};

// An object whose bottom the field of view cuts (a near person's feet) but whose top is seen, or whose
// bottom is hidden (HiddenBottomRule): its centre is its top minus half the height its track had when
// last seen whole (memory: track id → extent, updated from the detections seen whole, pruned to the
// live tracks). Applied to the frame's detections and output tracks; the tracker itself keeps the
// uncorrected direction. rig_origin_z_m: the rig origin's base-frame z (R_BH·t_HR), as top_z_m is
// about the rig origin.
void apply_remembered_heights(std::unordered_map<int, RememberedExtent>& memory, FrameResult& res,
                              const Eigen::Matrix3d& r_base_rig, double rig_origin_z_m, const Eigen::Vector3d& f2,
                              const HiddenBottomRule& hidden);

class Pipeline {
 public:
  Pipeline(const geometry::Rig& rig, const PipelineConfig& config);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Processes one frame pair (BGR, the rig's image size) at stamp_ns; `joints` is the head pose at
  // that time (nothing: unknown — the segmentation then relies on the image-based fit alone).
  FrameResult process(const cv::Mat& bgr1, const cv::Mat& bgr3, std::int64_t stamp_ns,
                      const std::optional<JointSample>& joints);

  const PanoramaSpec& panorama() const { return spec_; }
  const geometry::StereoRig& stereo() const { return stereo_; }
  const cv::Mat& last_mask(int camera) const;
  const cv::Mat& last_panorama(int camera) const { return pano_[static_cast<std::size_t>(camera)]; }
  // Matches regions of the two cameras (public for tests).
  std::vector<StereoObject> match(const std::vector<Region>& r1, const std::vector<Region>& r3) const;
  // Full-resolution depth and the reported direction of matched objects (masks: the two cameras'
  // panorama moving masks of this frame; r_base_rig: the rig's orientation in the base frame, whose
  // z is vertical; public for tests).
  void refine(std::vector<StereoObject>& objects, const cv::Mat& bgr1, const cv::Mat& bgr3,
              const cv::Mat& mask1, const cv::Mat& mask3, const Eigen::Matrix3d& r_base_rig) const;

 private:
  // The band correlation of PipelineConfig::occluder_depth_share for object o (its point at its depth).
  bool bottom_hidden_by_occluder(const StereoObject& o, const cv::Mat& bgr1, const cv::Mat& bgr3, const cv::Mat& mask1) const;
  // 1-omni's region's top and bottom quarters (region_end_band) and their correlated depths; the
  // bottom is correlated only when the top is valid (else its depth stays invalid).
  struct EndBands {
    Region band[2];        // top, bottom
    RefinedDepth depth[2];
  };
  EndBands correlate_end_bands(const StereoObject& o, const cv::Mat& bgr1, const cv::Mat& bgr3, const cv::Mat& mask1) const;
  // For an extent whose ends may lie at different depths: each edge's horizontal distance minus the
  // whole region's correlated one (top, bottom), or nothing when the object is not tilted in depth.
  std::optional<std::pair<double, double>> end_depth_offsets(const EndBands& ends, const ElevationExtent& e1,
                                                             double surface_depth_m, double height_m) const;
  // PipelineConfig::cut_uncorrelated_bottom: the bottom edges' elevations (1-omni, 3-omni) without
  // the regions' bottom quarters and 1-omni's first row cut off, or nothing when the bottom quarter
  // correlates.
  struct BottomCut {
    double bottom1_rad, bottom3_rad;
    int first_row1;
  };
  std::optional<BottomCut> uncorrelated_bottom_cut(const StereoObject& o, const EndBands& ends, const cv::Mat& mask3) const;
  PipelineConfig config_;
  geometry::Rig rig_;
  geometry::StereoRig stereo_;
  Eigen::Matrix3d r_hr_;
  PanoramaSpec spec_;
  std::array<PanoramaMap, 2> maps_;
  std::array<std::unique_ptr<MotionSegmenter>, 2> seg_;
  std::array<std::unique_ptr<Mog2Segmenter>, 2> mog2_;
  std::array<cv::Mat, 2> pano_;
  StereoRefiner refiner_;
  Tracker tracker_;
  std::unordered_map<int, RememberedExtent> extents_;  // track id → its extent when last seen whole
  AttentionState attention_;
};

}  // namespace panohead::perception
