#include "panohead/perception/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <future>
#include <numbers>
#include <stdexcept>

#include "panohead/config.hpp"
#include "panohead/geometry/unwarp.hpp"

namespace panohead::perception {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// A bottom edge within this of the floor is taken for the object's own floor contact (4 panorama
// rows at 3 m, more than the edges' jitter): no occluder test there (it costs a band correlation).
constexpr double kFloorContactM = 0.1;
// An extent above the floor: its top and bottom quarters are correlated separately, and a depth
// difference of more than tan(15°) of its height is taken for a tilt in depth. A person's round head
// is farther than its body's surface (≈ 0.09 m over 1.7 m, 3°), and the correlation's σ (2–4 mm)
// is far below such shape differences, so the gate is on the tilt, not on σ.
constexpr double kEndBandShare = 0.25;
const double kMinTilt = std::tan(15.0 * kDeg);

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

Eigen::Vector3d direction(double azimuth_rad, double elevation_rad) {
  return {std::cos(elevation_rad) * std::cos(azimuth_rad), std::cos(elevation_rad) * std::sin(azimuth_rad),
          std::sin(elevation_rad)};
}

RayToPixel ray_to_pixel(const geometry::OmniCamera& cam) {
  return [cam](const Eigen::Vector3d& d) -> std::optional<Eigen::Vector2d> {
    const auto p = cam.project_direction(d);
    if (!p.valid()) return std::nullopt;
    return p.pixel;
  };
}

}  // namespace

PipelineConfig read_pipeline_config(const config::Section& root) {
  PipelineConfig c;
  const auto pano = root.section("panorama");
  c.panorama_width_px = static_cast<int>(pano.integer("width_px", 90, 4096, c.panorama_width_px));
  c.panorama_step_deg = pano.number("step_deg", 0.05, 5.0, c.panorama_step_deg);
  c.panorama_level = static_cast<int>(pano.integer("level", 0, 4, c.panorama_level));

  const auto seg = root.section("segmentation");
  auto& s = c.segmentation;
  s.threshold = seg.number("threshold", 1.0, 50.0, s.threshold);
  s.misregistration_px = seg.number("misregistration_px", 0.0, 5.0, s.misregistration_px);
  s.history_frames = static_cast<int>(seg.integer("history_frames", 3, 15, s.history_frames));
  s.min_history = static_cast<int>(seg.integer("min_history", 1, 15, s.min_history));
  if (s.min_history > s.history_frames) seg.fail("min_history", "must not exceed history_frames");
  s.close_px = static_cast<int>(seg.integer("close_px", 1, 31, s.close_px));
  s.open_px = static_cast<int>(seg.integer("open_px", 1, 31, s.open_px));
  s.min_area_px = static_cast<int>(seg.integer("min_area_px", 1, 100000, s.min_area_px));
  s.min_partner_area_px = static_cast<int>(seg.integer("min_partner_area_px", 1, 100000, s.min_partner_area_px));
  if (s.min_partner_area_px > s.min_area_px) seg.fail("min_partner_area_px", "must not exceed min_area_px");
  s.valid_erode_px = static_cast<int>(seg.integer("valid_erode_px", 0, 20, s.valid_erode_px));
  s.motion.levels = static_cast<int>(seg.integer("motion_levels", 1, 6, s.motion.levels));
  s.motion.iterations = static_cast<int>(seg.integer("motion_iterations", 1, 20, s.motion.iterations));
  s.motion.finest_iterations = static_cast<int>(seg.integer("motion_finest_iterations", 0, 20, s.motion.finest_iterations));
  s.motion.tukey_c = seg.number("tukey_c", 1.0, 20.0, s.motion.tukey_c);
  s.parallax_px = static_cast<int>(seg.integer("parallax_px", 0, 8, s.parallax_px));
  s.illumination_window_px = static_cast<int>(seg.integer("illumination_window_px", 0, 64, s.illumination_window_px));
  s.illumination_fit_sigma = seg.number("illumination_fit_sigma", 0.5, 10.0, s.illumination_fit_sigma);
  s.illumination_region_share = seg.number("illumination_region_share", 0.05, 1.0, s.illumination_region_share);
  s.static_change_share = seg.number("static_change_share", 0.0, 0.5, s.static_change_share);
  s.stopped_mover_change_share = seg.number("stopped_mover_change_share", 0.0, 0.5, s.stopped_mover_change_share);
  s.held_background_frames = static_cast<int>(seg.integer("held_background_frames", 0, 255, s.held_background_frames));
  s.illumination_event_ratio = seg.number("illumination_event_ratio", 0.0, 100.0, s.illumination_event_ratio);
  if (s.illumination_event_ratio > 0 && s.illumination_event_ratio < 1.5)
    seg.fail("illumination_event_ratio", "must be 0 (off) or at least 1.5 (the frame-to-frame spread of σ)");
  s.bootstrap = seg.boolean("bootstrap", s.bootstrap);
  s.bootstrap_difference_mask = seg.boolean("bootstrap_difference_mask", s.bootstrap_difference_mask);
  s.bootstrap_second_frame = seg.boolean("bootstrap_second_frame", s.bootstrap_second_frame);
  s.relabel_by_differencing = seg.boolean("relabel_by_differencing", s.relabel_by_differencing);
  s.exact_when_still = seg.boolean("exact_when_still", s.exact_when_still);
  s.ghost_moving_now = seg.boolean("ghost_moving_now", s.ghost_moving_now);
  s.ghost_new_edge_ratio = seg.number("ghost_new_edge_ratio", 0.0, 20.0, s.ghost_new_edge_ratio);
  if (s.ghost_new_edge_ratio > 0 && s.ghost_new_edge_ratio < 1.0)
    seg.fail("ghost_new_edge_ratio", "must be 0 (off) or at least 1 (an edge as strong as before is not new)");
  s.ghost_new_edge_px = static_cast<int>(seg.integer("ghost_new_edge_px", 1, 100000, s.ghost_new_edge_px));
  s.ghost_new_edge_extent_px = static_cast<int>(seg.integer("ghost_new_edge_extent_px", 1, 1000, s.ghost_new_edge_extent_px));
  s.ghost_new_edge_reach_px = static_cast<int>(seg.integer("ghost_new_edge_reach_px", 0, 20, s.ghost_new_edge_reach_px));

  const auto m = root.section("matching");
  c.match.max_gap_rad = m.number("max_gap_deg", 0.1, 10.0, c.match.max_gap_rad / kDeg) * kDeg;
  c.match.color_weight = m.number("color_weight", 0.0, 100.0, c.match.color_weight);
  c.match.area_weight = m.number("area_weight", 0.0, 100.0, c.match.area_weight);
  c.match.max_cost = m.number("max_cost", 0.1, 1000.0, c.match.max_cost);
  c.match.min_depth_m = m.number("min_depth_m", 0.05, 100.0, c.match.min_depth_m);
  c.match.max_depth_m = m.number("max_depth_m", 0.1, 1000.0, c.match.max_depth_m);
  if (c.match.max_depth_m <= c.match.min_depth_m) m.fail("max_depth_m", "must exceed min_depth_m");

  const auto t = root.section("tracking");
  c.tracker.gate_rad = t.number("gate_deg", 0.5, 45.0, c.tracker.gate_rad / kDeg) * kDeg;
  c.tracker.depth_gate_rel = t.number("depth_gate_rel", 0.05, 5.0, c.tracker.depth_gate_rel);
  c.tracker.velocity_alpha = t.number("velocity_alpha", 0.01, 1.0, c.tracker.velocity_alpha);
  c.tracker.coast_s = t.number("coast_s", 0.0, 10.0, c.tracker.coast_s);
  c.tracker.static_keep_s = t.number("static_keep_s", 0.0, 600.0, c.tracker.static_keep_s);
  c.tracker.max_speed_rad_s = t.number("max_speed_rad_s", 0.0, 50.0, c.tracker.max_speed_rad_s);
  c.tracker.stop_window_s = t.number("stop_window_s", 0.0, 10.0, c.tracker.stop_window_s);
  c.tracker.stop_angle_rad = t.number("stop_angle_deg", 0.0, 10.0, c.tracker.stop_angle_rad / kDeg) * kDeg;
  c.tracker.stop_depth_rel = t.number("stop_depth_rel", 0.0, 1.0, c.tracker.stop_depth_rel);

  const auto a = root.section("attention");
  auto& at = c.attention;
  at.w_near = a.number("w_near", 0.0, 10.0, at.w_near);
  at.w_motion = a.number("w_motion", 0.0, 10.0, at.w_motion);
  at.near_m = a.number("near_m", 0.0, 100.0, at.near_m);
  at.far_m = a.number("far_m", 0.01, 100.0, at.far_m);
  if (at.far_m <= at.near_m) a.fail("far_m", "must exceed near_m");
  at.motion_ref_rad_s = a.number("motion_ref_rad_s", 0.001, 100.0, at.motion_ref_rad_s);
  at.similar_margin_m = a.number("similar_margin_m", 0.0, 10.0, at.similar_margin_m);
  at.hysteresis_m = a.number("hysteresis_m", 0.0, 10.0, at.hysteresis_m);
  at.dwell_s = a.number("dwell_s", 0.05, 60.0, at.dwell_s);

  const auto st = root.section("stereo");
  c.sigma_px = st.number("sigma_px", 0.01, 10.0, c.sigma_px);
  c.refine.enabled = st.boolean("refine", c.refine.enabled);
  c.surface_to_centre = st.number("surface_to_centre", 0.0, 2.0, c.surface_to_centre);
  c.refine_max_objects = static_cast<int>(st.integer("refine_max_objects", 0, 100, c.refine_max_objects));
  c.refine.step_rad = st.number("refine_step_deg", 0.01, 2.0, c.refine.step_rad / kDeg) * kDeg;
  c.refine.max_samples = static_cast<int>(st.integer("refine_max_samples", 100, 200000, c.refine.max_samples));
  c.refine.search_rel = st.number("refine_search_rel", 0.05, 0.9, c.refine.search_rel);
  c.refine.hypotheses = static_cast<int>(st.integer("refine_hypotheses", 5, 401, c.refine.hypotheses));
  if (c.refine.hypotheses % 2 == 0) st.fail("refine_hypotheses", "must be odd");
  c.refine.min_zncc = st.number("refine_min_zncc", 0.0, 1.0, c.refine.min_zncc);
  c.refine.mask_dilate_px = static_cast<int>(st.integer("refine_mask_dilate_px", 0, 10, c.refine.mask_dilate_px));
  const std::string dir = st.text("direction", std::string("extent_centre"));
  if (dir == "centroid") c.direction = PipelineConfig::Direction::kCentroid;
  else if (dir == "extent_centre") c.direction = PipelineConfig::Direction::kExtentCentre;
  else st.fail("direction", "must be centroid or extent_centre, not '" + dir + "'");
  c.hidden_bottom.height_share = st.number("hidden_bottom_share", 0.0, 0.9, c.hidden_bottom.height_share);
  c.hidden_bottom.top_tolerance_m = st.number("hidden_bottom_top_tolerance_m", 0.0, 1.0, c.hidden_bottom.top_tolerance_m);
  c.occluder_depth_share = st.number("occluder_depth_share", 0.0, 0.9, c.occluder_depth_share);
  c.cut_uncorrelated_bottom = st.boolean("cut_uncorrelated_bottom", c.cut_uncorrelated_bottom);
  c.top_continuation_rows = static_cast<int>(st.integer("top_continuation_rows", 0, 40, c.top_continuation_rows));
  c.top_continuation_agree = st.boolean("top_continuation_agree", c.top_continuation_agree);
  c.bottom_agree = st.boolean("bottom_agree", c.bottom_agree);
  c.centre_between_ends = st.boolean("centre_between_ends", c.centre_between_ends);
  // The floor's height is an installation parameter: base-frame z in m, or "none" (not known: no prior).
  if (st.has("floor_z_m")) {
    const std::string floor = st.text("floor_z_m");
    if (floor == "none") {
      c.floor_z_m.reset();
    } else {
      char* end = nullptr;
      std::strtod(floor.c_str(), &end);
      if (end == floor.c_str() || *end != '\0')
        st.fail("floor_z_m", "must be a number in [-10, 0] (m, base frame) or none, got '" + floor + "'");
      c.floor_z_m = st.number("floor_z_m", -10.0, 0.0);
    }
  }
  c.parallel = root.boolean("parallel_cameras", c.parallel);
  return c;
}

Pipeline::Pipeline(const geometry::Rig& rig, const PipelineConfig& config)
    : config_(config),
      rig_(rig),
      stereo_(rig, [&] {
        geometry::StereoOptions o;
        o.sigma_px = config.sigma_px;
        o.max_gap_rad = config.match.max_gap_rad;
        return o;
      }()),
      r_hr_(rig.mounting.rotation()),
      refiner_(stereo_, PanoramaSpec{}, config.refine),
      tracker_(config.tracker) {
  config_.attention.validate();
  // Elevation range: the mirror's valid ring (both cameras are checked below through their masks).
  const auto ring = geometry::PanoramaSpec::for_mirror(rig.omni1.mirror, config.panorama_width_px, 2,
                                                       geometry::PanoramaProjection::kEquirectangular);
  spec_.width_px = config.panorama_width_px;
  spec_.elevation_min_rad = ring.elevation_min_rad;
  spec_.elevation_max_rad = ring.elevation_max_rad;
  spec_.height_px = std::max(8, static_cast<int>(std::lround((ring.elevation_max_rad - ring.elevation_min_rad) /
                                                             (config.panorama_step_deg * kDeg))));
  spec_.level = config.panorama_level;
  const geometry::OmniCamera cams[2] = {stereo_.camera1(), stereo_.camera3()};
  const geometry::Intrinsics* k[2] = {&rig.omni1.intrinsics, &rig.omni3.intrinsics};
  refiner_ = StereoRefiner(stereo_, spec_, config_.refine);
  for (std::size_t i = 0; i < 2; ++i) {
    maps_[i] = build_panorama_map(spec_, ray_to_pixel(cams[i]), cv::Size(k[i]->width_px, k[i]->height_px));
    if (cv::countNonZero(maps_[i].valid) == 0) throw std::invalid_argument("camera sees no valid panorama pixel");
    if (config_.segmenter == PipelineConfig::Segmenter::kMog2)
      mog2_[i] = std::make_unique<Mog2Segmenter>(spec_, maps_[i].valid, config_.segmentation);
    else
      seg_[i] = std::make_unique<MotionSegmenter>(spec_, maps_[i].valid, config_.segmentation);
  }
}

Pipeline::~Pipeline() = default;

const cv::Mat& Pipeline::last_mask(int camera) const {
  const auto i = static_cast<std::size_t>(camera);
  return seg_[i] ? seg_[i]->last_mask() : mog2_[i]->last_mask();
}

namespace {
// A region below min_area_px stays in the frame's lists only as a detection's partner.
void drop_unpaired_small_regions(FrameResult& res, int min_area_px) {
  for (std::size_t c = 0; c < 2; ++c) {
    auto& regions = res.regions[c];
    std::erase_if(regions, [&](const Region& r) {
      if (r.area_px >= min_area_px) return false;
      return std::none_of(res.detections.begin(), res.detections.end(), [&](const StereoObject& o) {
        const Region& p = c == 0 ? o.r1 : o.r3;
        return p.bbox == r.bbox && p.area_px == r.area_px;
      });
    });
  }
}
}  // namespace

std::vector<StereoObject> Pipeline::match(const std::vector<Region>& r1, const std::vector<Region>& r3) const {
  struct Cand {
    double cost;
    std::size_t i, j;
  };
  std::vector<Cand> cands;
  const Eigen::Vector3d f3 = rig_.f3();
  const double min_area_px = config_.segmentation.min_area_px;
  for (std::size_t i = 0; i < r1.size(); ++i) {
    for (std::size_t j = 0; j < r3.size(); ++j) {
      // A region below min_area_px is only a partner (min_partner_area_px): one pair member must be a region.
      if (r1[i].area_px < min_area_px && r3[j].area_px < min_area_px) continue;
      const auto tri = stereo_.triangulate_rays(direction(r1[i].azimuth_rad, r1[i].elevation_rad),
                                                direction(r3[j].azimuth_rad, r3[j].elevation_rad));
      if (!tri.valid()) continue;  // rays miss each other (epipolar constraint) or point behind a camera
      if (tri.depth_m < config_.match.min_depth_m || tri.depth_m > config_.match.max_depth_m) continue;
      const double gap_rad = tri.gap_m / std::max(1e-6, (tri.point_m - f3).norm());
      double color2 = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double pooled = 0.5 * (r1[i].rgb_var[c] + r3[j].rgb_var[c]) + 25.0;  // + 5 DN noise floor
        const double d = r1[i].rgb_mean[c] - r3[j].rgb_mean[c];
        color2 += d * d / pooled / 3.0;
      }
      const double area = std::log(std::max(1e-9, r1[i].solid_angle_sr) / std::max(1e-9, r3[j].solid_angle_sr));
      const double g = gap_rad / config_.match.max_gap_rad;
      const double cost = g * g + config_.match.color_weight * color2 + config_.match.area_weight * area * area;
      if (cost <= config_.match.max_cost) cands.push_back({cost, i, j});
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.cost < b.cost; });
  std::vector<char> used1(r1.size(), 0), used3(r3.size(), 0);
  std::vector<StereoObject> out;
  for (const auto& c : cands) {
    if (used1[c.i] || used3[c.j]) continue;
    used1[c.i] = used3[c.j] = 1;
    const Eigen::Vector3d d1 = direction(r1[c.i].azimuth_rad, r1[c.i].elevation_rad);
    const Eigen::Vector3d d3 = direction(r3[c.j].azimuth_rad, r3[c.j].elevation_rad);
    StereoObject o;
    o.r1 = r1[c.i];
    o.r3 = r3[c.j];
    o.motion_score = 0.5 * (r1[c.i].motion + r3[c.j].motion);
    const auto p1 = stereo_.camera1().project_direction(d1), p3 = stereo_.camera3().project_direction(d3);
    geometry::Triangulation tri;
    if (p1.valid() && p3.valid()) tri = stereo_.triangulate(p1.pixel, p3.pixel);
    if (!tri.valid()) {
      tri = stereo_.triangulate_rays(d1, d3);  // no pixel Jacobian here: σ stays 0 (reported as such)
      if (!tri.valid()) continue;
    }
    o.azimuth_rad = tri.azimuth_rad;
    o.elevation_rad = tri.elevation_rad;
    o.depth_m = tri.depth_m;
    o.sigma_depth_m = tri.sigma_depth_m;
    o.point_m = tri.point_m;
    if (p1.valid() && p3.valid()) {
      const auto rect = stereo_.rectify_1desired(p1.pixel, p3.pixel);
      if (rect.valid()) o.depth_eq14_m = rect.depth_eq14_m;
    }
    out.push_back(o);
  }
  return out;
}

void set_direction_from_point(StereoObject& o, const Eigen::Vector3d& f2) {
  const Eigen::Vector3d v = o.point_m - f2;
  o.depth_m = std::hypot(v.x(), v.y());
  o.azimuth_rad = std::atan2(v.y(), v.x());
  o.elevation_rad = std::atan2(v.z(), o.depth_m);
}

void apply_remembered_heights(std::unordered_map<int, RememberedExtent>& memory, FrameResult& res,
                              const Eigen::Matrix3d& r_base_rig, double rig_origin_z_m, const Eigen::Vector3d& f2,
                              const HiddenBottomRule& hidden) {
  for (auto& t : res.tracks) {
    if (t.observation < 0 || static_cast<std::size_t>(t.observation) >= res.detections.size()) continue;
    auto& d = res.detections[static_cast<std::size_t>(t.observation)];
    const auto h = memory.find(t.id);
    if (d.height_m) {
      // Both edges seen. Shorter than remembered with its top where it was: the bottom edge is that
      // of something in front (furniture), not the object's; else this is the extent to remember.
      // Only an extent that stood on the floor is remembered: one whose bottom edge was above it
      // (an arm, hil.eval case 3) changes its height as it moves (swung toward the cameras, an arm
      // is shorter with its top, the shoulder, in place), which says nothing about an occluder.
      const bool bottom_hidden = h != memory.end() && d.top_z_m && hidden.height_share > 0.0 &&
                                 *d.height_m < (1.0 - hidden.height_share) * h->second.height_m &&
                                 std::fabs(*d.top_z_m + rig_origin_z_m - h->second.top_z_m) <= hidden.top_tolerance_m;
      if (!bottom_hidden) {
        if (d.stands) memory[t.id] = {*d.height_m, d.top_z_m.value_or(0.0) + rig_origin_z_m};
        else memory.erase(t.id);
        continue;
      }
    }
    if (!d.top_z_m || h == memory.end()) continue;
    Eigen::Vector3d x_b = r_base_rig * d.point_m;
    x_b.z() = *d.top_z_m - 0.5 * h->second.height_m;
    d.point_m = r_base_rig.transpose() * x_b;
    set_direction_from_point(d, f2);
    t.azimuth_rad = d.azimuth_rad, t.elevation_rad = d.elevation_rad, t.depth_m = d.depth_m;
  }
  std::erase_if(memory, [&](const auto& kv) {
    return std::none_of(res.tracks.begin(), res.tracks.end(), [&](const Track& t) { return t.id == kv.first; });
  });
}

std::array<double, 2> agreeing_tops(std::array<double, 2> top_rad, std::array<int, 2> rows_grown, int max_rows,
                                    double row_rad, double tolerance_m,
                                    const std::function<double(std::size_t, double)>& height_m) {
  for (;;) {
    const double dz_m = height_m(0, top_rad[0]) - height_m(1, top_rad[1]);
    const std::size_t lower = dz_m > 0.0 ? 1 : 0;
    if (std::fabs(dz_m) <= tolerance_m || rows_grown[lower] >= max_rows) return top_rad;
    top_rad[lower] += row_rad;
    ++rows_grown[lower];
  }
}

std::array<double, 2> agreeing_bottoms(std::array<double, 2> bottom_rad, std::array<double, 2> top_rad, double row_rad,
                                       double tolerance_m, const std::function<double(std::size_t, double)>& height_m) {
  for (;;) {
    const double dz_m = height_m(0, bottom_rad[0]) - height_m(1, bottom_rad[1]);
    const std::size_t lower = dz_m > 0.0 ? 1 : 0;
    if (std::fabs(dz_m) <= tolerance_m || bottom_rad[lower] + row_rad >= top_rad[lower]) return bottom_rad;
    bottom_rad[lower] += row_rad;
  }
}

bool Pipeline::bottom_hidden_by_occluder(const StereoObject& o, const cv::Mat& bgr1, const cv::Mat& bgr3,
                                         const cv::Mat& mask1) const {
  if (!(config_.occluder_depth_share > 0.0) || !config_.refine.enabled) return false;
  // The band below the region: 2 rows skipped (the mover's unflagged margin), 8 rows (4°) correlated.
  cv::Mat band;
  const Region b = region_bottom_band(mask1, maps_[0].valid, o.r1, spec_, 2, 8, band);
  if (b.area_px <= 0) return false;
  const Eigen::Vector3d f1 = rig_.f1(), f2 = rig_.f2(), ray = direction(b.azimuth_rad, b.elevation_rad);
  const double horizontal = std::hypot(ray.x(), ray.y());
  if (!(horizontal > 1e-6)) return false;
  // Search about the object's own depth (horizontal distance from F1) along the band's ray.
  const double d1 = std::hypot(o.point_m.x() - f1.x(), o.point_m.y() - f1.y());
  const RefinedDepth r = refiner_.refine(bgr1, bgr3, band, b, f1 + ray * (d1 / horizontal));
  return r.valid && r.depth_m < (1.0 - config_.occluder_depth_share) * std::hypot(o.point_m.x() - f2.x(), o.point_m.y() - f2.y());
}

Pipeline::EndBands Pipeline::correlate_end_bands(const StereoObject& o, const cv::Mat& bgr1, const cv::Mat& bgr3,
                                                const cv::Mat& mask1) const {
  // The region's top and bottom quarters correlated like an ROI (the same refiner, started at the
  // object's point); the bottom only when the top correlates (no rule uses it otherwise).
  EndBands e;
  for (int k = 0; k < 2; ++k) {
    cv::Mat band;
    e.band[k] = region_end_band(mask1, o.r1, spec_, k == 0, kEndBandShare, band);
    if (e.band[k].area_px <= 0) break;
    e.depth[k] = refiner_.refine(bgr1, bgr3, band, e.band[k], o.point_m);
    if (!e.depth[k].valid) break;
  }
  return e;
}

std::optional<std::pair<double, double>> Pipeline::end_depth_offsets(const EndBands& ends, const ElevationExtent& e1,
                                                                   double surface_depth_m, double height_m) const {
  // The ends' depths, relative to the whole region's, extrapolated linearly in elevation from the
  // bands' centroids to the edges.
  if (!ends.depth[0].valid || !ends.depth[1].valid) return std::nullopt;
  const RefinedDepth* end = ends.depth;
  const double el[2] = {ends.band[0].elevation_rad, ends.band[1].elevation_rad};
  // Only a bottom nearer than the top: a bottom farther than the rest can be hidden behind the body
  // the object hangs from, or be the background revealed where it just was and fused below it (case 3,
  // the arm swung back: its bottom quarter correlates 0.28 m behind the region), and then neither the
  // edge nor the band's depth is the object's end.
  const double diff_m = end[0].depth_m - end[1].depth_m;
  if (!(el[0] - el[1] > 1e-6) || diff_m <= kMinTilt * height_m) return std::nullopt;
  // A straight object's mean depth lies between its ends'; where it does not, one of the three
  // correlations is wrong (case 2: the whole region at 1.7 m, both ends at 3.1–3.2 m): no correction.
  if (surface_depth_m < std::min(end[0].depth_m, end[1].depth_m) || surface_depth_m > std::max(end[0].depth_m, end[1].depth_m))
    return std::nullopt;
  const double per_rad = diff_m / (el[0] - el[1]);
  return std::pair<double, double>{end[0].depth_m - surface_depth_m + per_rad * (e1.top_rad - el[0]),
                                   end[1].depth_m - surface_depth_m + per_rad * (e1.bottom_rad - el[1])};
}

std::optional<Pipeline::BottomCut> Pipeline::uncorrelated_bottom_cut(const StereoObject& o, const EndBands& ends,
                                                                    const cv::Mat& mask3) const {
  if (!ends.depth[0].valid || ends.band[1].area_px <= 0 || ends.depth[1].valid) return std::nullopt;
  // 3-omni's region is cut by the same share of its rows (its own bottom quarter).
  cv::Mat band;
  const Region bottom3 = region_end_band(mask3, o.r3, spec_, false, kEndBandShare, band);
  if (bottom3.area_px <= 0) return std::nullopt;
  return BottomCut{spec_.row_to_elevation(ends.band[1].bbox.y - 0.5), spec_.row_to_elevation(bottom3.bbox.y - 0.5),
                   ends.band[1].bbox.y};
}

void Pipeline::refine(std::vector<StereoObject>& objects, const cv::Mat& bgr1, const cv::Mat& bgr3,
                      const cv::Mat& mask1, const cv::Mat& mask3, const Eigen::Matrix3d& r_base_rig) const {
  // The time of the full-res step grows with the number of objects (a segmentation that fails, e.g.
  // MOG2 under ego-motion, gives dozens): only the `max_objects` nearest (centroid depth) are refined.
  std::vector<char> refine_it(objects.size(), 0);
  {
    std::vector<std::size_t> order(objects.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return objects[a].depth_m < objects[b].depth_m; });
    for (std::size_t k = 0; k < order.size() && k < static_cast<std::size_t>(config_.refine_max_objects); ++k)
      refine_it[order[k]] = 1;
  }
  auto one = [&](StereoObject& o) {
    std::optional<double> surface_depth_m;  // the whole region's correlated depth (from F2), when refined
    if (config_.refine.enabled && refine_it[static_cast<std::size_t>(&o - objects.data())]) {
      const auto r = refiner_.refine(bgr1, bgr3, mask1, o.r1, o.point_m);
      if (r.valid && r.depth_m >= config_.match.min_depth_m && r.depth_m <= config_.match.max_depth_m) {
        surface_depth_m = r.depth_m;
        // From the visible surface to the object's centre, along the same 1-omni ray (round-object model).
        const Eigen::Vector3d f1 = rig_.f1(), ray = r.point_m - f1;
        const double d1 = std::hypot(ray.x(), ray.y());
        const double half_width_m = 0.5 * region_median_width_rad(mask1, o.r1, spec_) * d1;
        o.point_m = f1 + ray * ((d1 + config_.surface_to_centre * half_width_m) / std::max(1e-6, d1));
        o.sigma_depth_m = r.sigma_depth_m;
        o.refined = true;
        o.zncc = r.zncc;
        // Eq. 14 through 1-desired from the correlated correspondence (the surface point's pixels).
        const auto q1 = stereo_.camera1().project(r.point_m), q3 = stereo_.camera3().project(r.point_m);
        o.depth_eq14_m.reset();
        if (q1.valid() && q3.valid()) {
          const auto rect = stereo_.rectify_1desired(q1.pixel, q3.pixel);
          if (rect.valid()) o.depth_eq14_m = rect.depth_eq14_m;
        }
      }
    }
    if (config_.direction == PipelineConfig::Direction::kExtentCentre) {
      // Height of the centre of the object's vertical extent, from each camera that sees all of it.
      // "Vertical" is the base frame's z (objects stand upright; the rig tilts with the head): the
      // region's top and bottom edges (at its centroid azimuth) and the object's horizontal distance
      // are taken in base-frame axes (about the rig origin), the centre is put back in rig axes.
      const Region* reg[2] = {&o.r1, &o.r3};
      const Eigen::Vector3d view[2] = {rig_.f1(), rig_.f3()};
      Eigen::Vector3d x_b = r_base_rig * o.point_m;
      ElevationExtent ext[2] = {region_elevation_extent(mask1, maps_[0].valid, o.r1, spec_),
                                region_elevation_extent(mask3, maps_[1].valid, o.r3, spec_)};
      // Base-frame height of camera c's edge at elevation `el`, put at the object's horizontal distance
      // from that camera plus `offset_m`.
      auto edge_z = [&](std::size_t c, double el, double offset_m) {
        const Eigen::Vector3d view_b = r_base_rig * view[c];
        const double d_c = std::hypot(x_b.x() - view_b.x(), x_b.y() - view_b.y());
        const Eigen::Vector3d d = r_base_rig * direction(reg[c]->azimuth_rad, el);
        return view_b.z() + (d_c + offset_m) * d.z() / std::max(1e-9, std::hypot(d.x(), d.y()));
      };
      // Each edge's horizontal distance from the camera: the object's, plus (for a tilted object) the
      // difference between that end's depth and the whole region's (end_depth_offsets, below).
      auto extent_sums = [&](double top_offset_m, double bottom_offset_m, double& top_sum, double& centre_sum,
                             double& height_sum, double& bottom_sum, int& n_top, int& n_full) {
        top_sum = centre_sum = height_sum = bottom_sum = 0.0, n_top = n_full = 0;
        for (std::size_t c = 0; c < 2; ++c) {
          const ElevationExtent& e = ext[c];
          if (!e.top_seen) continue;
          auto base_z = [&](double el, double offset_m) { return edge_z(c, el, offset_m); };
          const double z_top = base_z(e.top_rad, top_offset_m);
          top_sum += z_top, ++n_top;
          if (!e.bottom_seen) continue;
          const double z_bottom = base_z(e.bottom_rad, bottom_offset_m);
          centre_sum += 0.5 * (z_top + z_bottom), height_sum += z_top - z_bottom, bottom_sum += z_bottom, ++n_full;
        }
      };
      double top_sum = 0.0, centre_sum = 0.0, height_sum = 0.0, bottom_sum = 0.0;
      int n_top = 0, n_full = 0;
      extent_sums(0.0, 0.0, top_sum, centre_sum, height_sum, bottom_sum, n_top, n_full);
      const bool bottom_cut_everywhere = !ext[0].bottom_seen && !ext[1].bottom_seen;
      if (n_top > 0) o.top_z_m = top_sum / n_top;
      const Eigen::Matrix3d r_bh = r_base_rig * r_hr_.transpose();
      const std::optional<double> floor_z =
          config_.floor_z_m ? std::optional<double>(*config_.floor_z_m - (r_bh * rig_.mounting.translation_m).z()) : std::nullopt;
      // A bottom edge at the floor is where the object stands (its own: the floor just in front of a
      // far person's feet correlates nearer than the person too); only one above it can be an
      // occluder's top (and only there would the floor prior change the centre).
      const bool above_floor = n_full > 0 && floor_z && bottom_sum / n_full > *floor_z + kFloorContactM;
      // An extent above the floor whose bottom quarter does not correlate while its top quarter does:
      // that end is not the object's surface but the place it just left, fused below it (hil.eval
      // case 3, an arm raised off its rest place: the background holds the arm there). Its bottom
      // is taken at that quarter's top in both cameras, and nothing below it is an occluder's top.
      int cut_row1 = -1;  // 1-omni's first row cut off (−1: none)
      std::optional<EndBands> ends;  // 1-omni's end quarters, correlated once for the cut and the ends' depths
      if (config_.cut_uncorrelated_bottom && above_floor && surface_depth_m && ext[0].top_seen && ext[0].bottom_seen &&
          ext[1].bottom_seen) {
        ends = correlate_end_bands(o, bgr1, bgr3, mask1);
        if (const auto cut = uncorrelated_bottom_cut(o, *ends, mask3)) {
          ext[0].bottom_rad = cut->bottom1_rad, ext[1].bottom_rad = cut->bottom3_rad;
          extent_sums(0.0, 0.0, top_sum, centre_sum, height_sum, bottom_sum, n_top, n_full);
          cut_row1 = cut->first_row1;
        }
      }
      const bool bottom_cut = cut_row1 >= 0;
      const bool occluded = above_floor && !bottom_cut && refine_it[static_cast<std::size_t>(&o - objects.data())] &&
                            bottom_hidden_by_occluder(o, bgr1, bgr3, mask1);
      // Above the floor with its own bottom seen (an arm): a top seen is continued upward over the
      // unflagged rows that look like the region, not like what is beside them (the shoulder end, which
      // barely moves: case 3's arm tops 0.04–0.13 m low). Not for an occluded object (a person whose
      // top is its head: on case 2's far person it grew 0.5–1° too high). Only in a pipeline that
      // made the panoramas (process).
      if (config_.top_continuation_rows > 0 && above_floor && !occluded) {
        const cv::Mat* mask[2] = {&mask1, &mask3};
        bool grown = false;
        int rows_grown[2] = {0, 0};
        for (std::size_t c = 0; c < 2; ++c) {
          if (!ext[c].top_seen || pano_[c].empty()) continue;
          const int row = region_top_continued_row(*mask[c], pano_[c], *reg[c], spec_, config_.top_continuation_rows);
          if (row < 0) continue;
          const double top_rad = spec_.row_to_elevation(row - 0.5);
          rows_grown[c] = static_cast<int>(std::lround((top_rad - ext[c].top_rad) / spec_.elevation_step_rad()));
          grown = grown || top_rad != ext[c].top_rad;
          ext[c].top_rad = top_rad;
        }
        // The top is one edge both cameras see: where the two continued tops disagree in height by more
        // than a row's height at the object's distance (each edge is quantised to a row), the lower one
        // is taken to have stopped early (case 3's arm swung back: its region's top rows are the shaded
        // arm, the unflagged end above it is lit, so the colour test stops at once in one camera).
        if (grown && config_.top_continuation_agree && ext[0].top_seen && ext[1].top_seen) {
          const auto tops = agreeing_tops({ext[0].top_rad, ext[1].top_rad}, {rows_grown[0], rows_grown[1]},
                                          config_.top_continuation_rows, spec_.elevation_step_rad(),
                                          std::hypot(x_b.x(), x_b.y()) * spec_.elevation_step_rad(),
                                          [&](std::size_t c, double el) { return edge_z(c, el, 0.0); });
          ext[0].top_rad = tops[0], ext[1].top_rad = tops[1];
        }
        if (grown) {
          extent_sums(0.0, 0.0, top_sum, centre_sum, height_sum, bottom_sum, n_top, n_full);
          o.top_z_m = top_sum / n_top;
        }
      }
      if (n_full > 0 && !occluded) {
        o.stands = !floor_z || bottom_sum / n_full <= *floor_z + kFloorContactM;
        // What stands on the floor is upright (the premise of this step); an extent above it (an arm
        // swung toward the cameras, hil.eval case 3) can have its ends at different depths, and an
        // edge put at the object's depth is then off by the end's depth difference (the nearer hand
        // of a forward-swung arm ≈ 1° low at 1.8 m): each end's depth measured (end_depth_offsets).
        double top_offset_m = 0.0, bottom_offset_m = 0.0;  // each end's depth less the object's (end_depth_offsets)
        if (!o.stands && surface_depth_m && ext[0].top_seen && ext[0].bottom_seen) {
          // A cut-off bottom is not the object's end: the ends are correlated again without it.
          if (bottom_cut) {
            cv::Mat cut_mask1 = mask1.clone();
            cut_mask1.rowRange(cut_row1, cut_mask1.rows).setTo(0);
            ends = correlate_end_bands(o, bgr1, bgr3, cut_mask1);
          } else if (!ends) {
            ends = correlate_end_bands(o, bgr1, bgr3, mask1);
          }
          if (const auto off = end_depth_offsets(*ends, ext[0], *surface_depth_m, height_sum / n_full)) {
            // A straight object's centre lies midway between its ends, in depth too; the whole region's
            // correlation need not (case 3's forward-swung arm, frames 15/33: 7 % near).
            const double shift_m = config_.centre_between_ends ? 0.5 * (off->first + off->second) : 0.0;
            const double h = std::hypot(x_b.x(), x_b.y());
            x_b.x() *= (h + shift_m) / h, x_b.y() *= (h + shift_m) / h;
            top_offset_m = off->first - shift_m, bottom_offset_m = off->second - shift_m;
            extent_sums(top_offset_m, bottom_offset_m, top_sum, centre_sum, height_sum, bottom_sum, n_top, n_full);
          }
        }
        // The bottom of an extent above the floor is one edge both cameras see, as the top is: where the
        // two bottoms, put at that end's distance, disagree by more than a row's height there, the lower
        // one is raised to the higher. A region's bottom fails low (the place the object left, or t−1's
        // pose, fused below it: case 3's swung arm, 3-omni's bottom 2.5–4.3° low in frames 12, 19, 26).
        if (config_.bottom_agree && !o.stands && ext[0].top_seen && ext[0].bottom_seen && ext[1].top_seen &&
            ext[1].bottom_seen) {
          const double h_m = std::hypot(x_b.x(), x_b.y()) + bottom_offset_m;
          const auto bottoms = agreeing_bottoms({ext[0].bottom_rad, ext[1].bottom_rad}, {ext[0].top_rad, ext[1].top_rad},
                                                spec_.elevation_step_rad(), h_m * spec_.elevation_step_rad(),
                                                [&](std::size_t c, double el) { return edge_z(c, el, bottom_offset_m); });
          if (bottoms[0] != ext[0].bottom_rad || bottoms[1] != ext[1].bottom_rad) {
            ext[0].bottom_rad = bottoms[0], ext[1].bottom_rad = bottoms[1];
            extent_sums(top_offset_m, bottom_offset_m, top_sum, centre_sum, height_sum, bottom_sum, n_top, n_full);
          }
        }
        o.height_m = height_sum / n_full;
        o.point_m = r_base_rig.transpose() * Eigen::Vector3d(x_b.x(), x_b.y(), centre_sum / n_full);
      } else if (n_top > 0 && (bottom_cut_everywhere || occluded) && floor_z) {
        // Floor prior: the field of view cuts the bottom in every camera (a near person's feet), or an
        // occluder in front hides it (above), so the object is taken to stand on the floor. Not for a
        // bottom edge of its own seen above the floor (an arm, a ball): the extent above applies. The
        // floor is given about the neck pivot; top_z_m is about the rig origin, at R_BH·t_HR.
        if (*o.top_z_m > *floor_z)
          o.point_m = r_base_rig.transpose() * Eigen::Vector3d(x_b.x(), x_b.y(), 0.5 * (*o.top_z_m + *floor_z));
      }
    }
    set_direction_from_point(o, rig_.f2());
  };
  // Objects are independent (read-only inputs): odd-indexed ones on a second thread.
  if (config_.parallel && config_.refine.enabled && objects.size() > 1) {
    auto other = std::async(std::launch::async, [&] {
      for (std::size_t i = 1; i < objects.size(); i += 2) one(objects[i]);
    });
    for (std::size_t i = 0; i < objects.size(); i += 2) one(objects[i]);
    other.get();
  } else {
    for (auto& o : objects) one(o);
  }
}

FrameResult Pipeline::process(const cv::Mat& bgr1, const cv::Mat& bgr3, std::int64_t stamp_ns,
                              const std::optional<JointSample>& joints) {
  const auto t_start = std::chrono::steady_clock::now();
  const geometry::Intrinsics* k[2] = {&rig_.omni1.intrinsics, &rig_.omni3.intrinsics};
  const cv::Mat* in[2] = {&bgr1, &bgr3};
  for (int i = 0; i < 2; ++i) {
    if (in[i]->type() != CV_8UC3 || in[i]->cols != k[i]->width_px || in[i]->rows != k[i]->height_px)
      throw std::invalid_argument("camera " + std::string(i == 0 ? "1" : "3") + " frame is " + std::to_string(in[i]->cols) +
                                  "x" + std::to_string(in[i]->rows) + " with " + std::to_string(in[i]->channels()) +
                                  " channels; the calibration expects " + std::to_string(k[i]->width_px) + "x" +
                                  std::to_string(k[i]->height_px) + " BGR");
  }
  FrameResult res;
  res.stamp_ns = stamp_ns;
  res.have_pose = joints.has_value();
  const Eigen::Matrix3d r_br = joints ? Eigen::Matrix3d(head_rotation(*joints) * r_hr_) : Eigen::Matrix3d(r_hr_);
  std::array<SegmentationStats, 2> stats;
  std::array<double, 2> unwarp_ms{};
  auto camera = [&](std::size_t i) {
    auto t0 = std::chrono::steady_clock::now();
    unwarp(*in[i], maps_[i], pano_[i]);
    unwarp_ms[i] = elapsed_ms(t0);
    if (seg_[i]) {
      res.regions[i] = seg_[i]->process(pano_[i], r_br, joints.has_value(), &stats[i]);
    } else {
      t0 = std::chrono::steady_clock::now();
      res.regions[i] = mog2_[i]->process(pano_[i]);
      stats[i].residual_ms = elapsed_ms(t0);
    }
  };
  auto t0 = std::chrono::steady_clock::now();
  if (config_.parallel) {
    auto other = std::async(std::launch::async, camera, std::size_t{1});
    camera(0);
    other.get();
  } else {
    camera(0);
    camera(1);
  }
  res.times.segment_wall_ms = elapsed_ms(t0);
  for (std::size_t i = 0; i < 2; ++i) {
    res.times.unwarp_ms += unwarp_ms[i];
    res.times.ego_ms += stats[i].ego_ms;
    res.times.dominant_ms += stats[i].dominant_ms;
    res.times.residual_ms += stats[i].residual_ms;
    res.times.regions_ms += stats[i].regions_ms;
  }

  t0 = std::chrono::steady_clock::now();
  res.detections = match(res.regions[0], res.regions[1]);
  drop_unpaired_small_regions(res, config_.segmentation.min_area_px);
  res.times.match_ms = elapsed_ms(t0);
  t0 = std::chrono::steady_clock::now();
  refine(res.detections, bgr1, bgr3, last_mask(0), last_mask(1), r_br);
  res.times.refine_ms = elapsed_ms(t0);

  t0 = std::chrono::steady_clock::now();
  std::vector<Observation> obs;
  obs.reserve(res.detections.size());
  // World-fixed (neck base) position for the tracker's stop rule: p_B = R_BH·(R_HR·p_rig + t_HR).
  const Eigen::Matrix3d r_bh = joints ? head_rotation(*joints) : Eigen::Matrix3d::Identity();
  for (const auto& d : res.detections) {
    const Eigen::Vector3d p_b = r_br * d.point_m + r_bh * rig_.mounting.translation_m;
    const double range_b = std::hypot(p_b.x(), p_b.y());
    obs.push_back({d.azimuth_rad, d.elevation_rad, d.depth_m, d.sigma_depth_m, d.motion_score,
                   std::atan2(p_b.y(), p_b.x()), std::atan2(p_b.z(), range_b), range_b});
  }
  res.tracks = tracker_.update(obs, stamp_ns);
  if (config_.direction == PipelineConfig::Direction::kExtentCentre)
    apply_remembered_heights(extents_, res, r_br, (r_bh * rig_.mounting.translation_m).z(), rig_.f2(), config_.hidden_bottom);
  std::vector<AttentionCandidate> cands;
  cands.reserve(res.tracks.size());
  for (const auto& t : res.tracks) cands.push_back({t.id, t.depth_m, t.speed_rad_s, t.moving});
  res.decision = attention_step(config_.attention, attention_, cands, stamp_ns);
  res.target = res.decision.target;
  res.times.track_ms = elapsed_ms(t0);
  res.times.total_ms = elapsed_ms(t_start);
  return res;
}

}  // namespace panohead::perception
