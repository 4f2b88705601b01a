// Full-resolution ROI depth (stereo_refine.hpp) on omni images ray-cast through the geometry
// library's camera model: a textured surface at a known depth in front of a textured far wall.
#include "panohead/perception/stereo_refine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "panohead/geometry/unwarp.hpp"
#include "panohead/perception/pipeline.hpp"

namespace pp = panohead::perception;
namespace pg = panohead::geometry;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Random smooth texture (blurred uniform noise, 20..235), looked up with wrap at (u, v) in texels.
const cv::Mat& noise_texture() {
  static const cv::Mat t = [] {
    cv::Mat n(512, 512, CV_32FC1);
    cv::RNG rng(12345);
    rng.fill(n, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::GaussianBlur(n, n, cv::Size(0, 0), 1.5, 1.5, cv::BORDER_REFLECT);
    cv::normalize(n, n, 20, 235, cv::NORM_MINMAX);
    return n;
  }();
  return t;
}
double texture(double u, double v) {
  const cv::Mat& t = noise_texture();
  const int x = ((static_cast<int>(std::floor(u)) % t.cols) + t.cols) % t.cols;
  const int y = ((static_cast<int>(std::floor(v)) % t.rows) + t.rows) % t.rows;
  return t.at<float>(y, x);
}

// The object: part of the vertical cylinder of radius `axis_dist_m` about the 1-omni axis (the
// refiner's depth hypothesis is exact for it), azimuth (seen from F1) within ±half_width of
// `azimuth_rad`, heights [z_lo, z_hi]. Returns the ray parameter of the hit, or −1.
struct Surface {
  Eigen::Vector3d f1;
  double axis_dist_m, azimuth_rad, half_width_rad, z_lo, z_hi;
  double hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, Eigen::Vector3d& x) const {
    const Eigen::Vector2d oo(o.x() - f1.x(), o.y() - f1.y()), dd(d.x(), d.y());
    const double a = dd.squaredNorm(), b = 2 * oo.dot(dd), c = oo.squaredNorm() - axis_dist_m * axis_dist_m;
    const double disc = b * b - 4 * a * c;
    if (a < 1e-12 || disc < 0) return -1;
    const double t = (-b + std::sqrt(disc)) / (2 * a);  // the far root: the camera is inside the cylinder
    if (t <= 0) return -1;
    x = o + t * d;
    const double az = std::atan2(x.y() - f1.y(), x.x() - f1.x());
    if (std::fabs(std::remainder(az - azimuth_rad, 2 * std::numbers::pi)) > half_width_rad) return -1;
    if (x.z() < z_lo || x.z() > z_hi) return -1;
    return t;
  }
};

// Far wall: a sphere of 8 m about the rig origin, 17 mm texels.
double far_wall_grey(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const double b = o.dot(d), c = o.squaredNorm() - 64.0;
  const Eigen::Vector3d w = o + (-b + std::sqrt(b * b - c)) * d;
  return texture(std::atan2(w.y(), w.x()) * 8.0 * 60.0 + 200.0, w.z() * 60.0 + 300.0);
}

// The camera's image by ray casting: grey(viewpoint, ray) for every pixel with a mirror ray.
template <class Grey>
cv::Mat render_omni(const pg::OmniCamera& cam, Grey grey) {
  const auto& k = cam.calibration().intrinsics;
  cv::Mat img(k.height_px, k.width_px, CV_8UC3, cv::Scalar::all(0));
  for (int v = 0; v < k.height_px; ++v)
    for (int u = 0; u < k.width_px; ++u) {
      const auto bp = cam.back_project(Eigen::Vector2d(u, v));
      if (!bp.valid()) continue;
      const double g = grey(cam.viewpoint(), bp.ray);
      img.at<cv::Vec3b>(v, u) = cv::Vec3b::all(static_cast<std::uint8_t>(std::clamp(g, 0.0, 255.0)));
    }
  return img;
}

cv::Mat render(const pg::OmniCamera& cam, const Surface& s, bool flat_object) {
  return render_omni(cam, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    Eigen::Vector3d x;
    if (s.hit(o, d, x) <= 0) return far_wall_grey(o, d);
    const double az = std::atan2(x.y() - s.f1.y(), x.x() - s.f1.x());
    return flat_object ? 90.0 : texture(az * s.axis_dist_m * 50.0, x.z() * 50.0);  // 2 cm texels
  });
}

struct Scene {
  pg::Rig rig;
  pg::StereoRig stereo;
  pp::PanoramaSpec spec;
  Surface surface;
  cv::Mat bgr1, bgr3, mask1;
  pp::Region r1;
  Scene(double axis_dist_m, double azimuth_rad, bool flat_object) : rig(half_size(pg::default_rig())), stereo(rig) {
    const auto ring = pg::PanoramaSpec::for_mirror(rig.omni1.mirror, 720, 2, pg::PanoramaProjection::kEquirectangular);
    spec.width_px = 720;
    spec.elevation_min_rad = ring.elevation_min_rad;
    spec.elevation_max_rad = ring.elevation_max_rad;
    spec.height_px = static_cast<int>(std::lround((ring.elevation_max_rad - ring.elevation_min_rad) / (0.5 * kDeg)));
    surface = {rig.f1(), axis_dist_m, azimuth_rad, 8 * kDeg, rig.h_m - 0.9, rig.h_m + 0.2};
    bgr1 = render(stereo.camera1(), surface, flat_object);
    bgr3 = render(stereo.camera3(), surface, flat_object);
    // 1-omni's panorama mask of the object (what segmentation would give) and its region.
    mask1 = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
    for (int i = 0; i < spec.height_px; ++i)
      for (int j = 0; j < spec.width_px; ++j) {
        Eigen::Vector3d x;
        if (surface.hit(rig.f1(), spec.direction(j, i), x) > 0) mask1.at<std::uint8_t>(i, j) = 255;
      }
    const auto regions = pp::extract_regions(mask1, cv::Mat(), cv::Mat::zeros(mask1.size(), CV_8UC3), spec, 10);
    if (regions.size() == 1) r1 = regions[0];
  }
  static pg::Rig half_size(pg::Rig r) {
    for (auto* c : {&r.omni1, &r.omni3}) {
      auto& k = c->intrinsics;
      k.width_px /= 2, k.height_px /= 2;
      k.fx_px /= 2, k.fy_px /= 2;
      k.cx_px = (k.cx_px + 0.5) / 2 - 0.5, k.cy_px = (k.cy_px + 0.5) / 2 - 0.5;
    }
    return r;
  }
  // A point on r1's centroid ray whose horizontal distance from the 1-omni axis is d (the initial guess).
  Eigen::Vector3d guess(double d) const {
    const Eigen::Vector3d dir = spec.direction(r1.col, r1.row);
    return rig.f1() + d / std::hypot(dir.x(), dir.y()) * dir;
  }
  double horizontal_from_f1(const Eigen::Vector3d& p) const { return std::hypot(p.x() - rig.f1().x(), p.y() - rig.f1().y()); }
};

pp::RefineConfig config_for_half_size() {
  pp::RefineConfig c;
  c.step_rad = 0.25 * kDeg;  // ≈ 1 px at 1280×960
  return c;
}

}  // namespace

TEST(StereoRefine, RecoversTheDepthOfATexturedSurfaceFromAWrongStart) {
  for (const double truth : {1.2, 2.0, 3.0}) {
    const Scene s(truth, 60 * kDeg, false);
    ASSERT_GT(s.r1.area_px, 50.0) << "the object must be a region of the panorama";
    const pp::StereoRefiner refiner(s.stereo, s.spec, config_for_half_size());
    for (const double start : {0.82, 1.18}) {
      const auto r = refiner.refine(s.bgr1, s.bgr3, s.mask1, s.r1, s.guess(start * truth));
      ASSERT_TRUE(r.valid) << "truth " << truth << " start " << start;
      EXPECT_NEAR(s.horizontal_from_f1(r.point_m), truth, 0.01 * truth) << "truth " << truth << " start " << start;
      EXPECT_GT(r.zncc, 0.8);
      EXPECT_NEAR(r.depth_m, std::hypot(r.point_m.x(), r.point_m.y()), 1e-9);  // depth is seen from the z axis
      // σ from the correlation: positive, and the error is within a few of it or ≤ 0.5 %.
      EXPECT_GT(r.sigma_depth_m, 0.0);
      EXPECT_LT(r.sigma_depth_m, 0.05 * truth);
    }
  }
}

TEST(StereoRefine, NearTheRearEpipoleToo) {
  // Azimuth 150° (seen from F1): the 1-omni → 3-omni baseline is steep there; still no singularity.
  const Scene s(2.0, 150 * kDeg, false);
  const pp::StereoRefiner refiner(s.stereo, s.spec, config_for_half_size());
  const auto r = refiner.refine(s.bgr1, s.bgr3, s.mask1, s.r1, s.guess(2.2));
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(s.horizontal_from_f1(r.point_m), 2.0, 0.02);
}

TEST(StereoRefine, FlatObjectRefusedAndTrueDepthOutsideTheRangeSearchedAgain) {
  const Scene flat(2.0, 60 * kDeg, true);
  auto cfg = config_for_half_size();
  cfg.mask_dilate_px = 0;  // the template holds the object only: no texture at all
  const pp::StereoRefiner refiner(flat.stereo, flat.spec, cfg);
  EXPECT_FALSE(refiner.refine(flat.bgr1, flat.bgr3, flat.mask1, flat.r1, flat.guess(2.0)).valid);

  const Scene s(2.0, 60 * kDeg, false);
  cfg = config_for_half_size();
  cfg.search_rel = 0.2;
  const pp::StereoRefiner narrow(s.stereo, s.spec, cfg);
  // 2.0 m is outside 2.7 m ± 20 %: the peak at the near end starts a second search there, which finds it.
  const auto again = narrow.refine(s.bgr1, s.bgr3, s.mask1, s.r1, s.guess(2.7));
  ASSERT_TRUE(again.valid);
  EXPECT_NEAR(s.horizontal_from_f1(again.point_m), 2.0, 0.02);
  // From 6 m, three searches of ± 20 % (down to ≈ 3.1 m) do not reach it: refused, not a wrong depth.
  EXPECT_FALSE(narrow.refine(s.bgr1, s.bgr3, s.mask1, s.r1, s.guess(6.0)).valid);
  cfg.enabled = false;
  const pp::StereoRefiner off(s.stereo, s.spec, cfg);
  EXPECT_FALSE(off.refine(s.bgr1, s.bgr3, s.mask1, s.r1, s.guess(2.0)).valid);
}

TEST(StereoRefine, BadInputIsRefusedNotACrash) {
  const Scene s(2.0, 60 * kDeg, false);
  const pp::StereoRefiner refiner(s.stereo, s.spec, config_for_half_size());
  cv::Mat gray;
  cv::cvtColor(s.bgr1, gray, cv::COLOR_BGR2GRAY);
  EXPECT_FALSE(refiner.refine(gray, s.bgr3, s.mask1, s.r1, s.guess(2.0)).valid);
  EXPECT_FALSE(refiner.refine(s.bgr1, s.bgr3, cv::Mat::zeros(10, 10, CV_8UC1), s.r1, s.guess(2.0)).valid);
  EXPECT_FALSE(refiner.refine(s.bgr1, s.bgr3, cv::Mat::zeros(s.mask1.size(), CV_8UC1), s.r1, s.guess(2.0)).valid);
  EXPECT_FALSE(refiner.refine(s.bgr1, s.bgr3, s.mask1, s.r1, s.rig.f1()).valid) << "zero initial depth";
}

TEST(RegionElevationExtent, EdgesOfTheRegionAndCutsByTheFieldOfView) {
  pp::PanoramaSpec spec;
  spec.width_px = 720, spec.height_px = 100, spec.elevation_min_rad = -40 * kDeg, spec.elevation_max_rad = 10 * kDeg;
  cv::Mat mask = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  mask(cv::Rect(100, 20, 10, 30)).setTo(255);  // rows 20..49
  mask(cv::Rect(300, 5, 10, 5)).setTo(255);    // another region, elsewhere
  auto regions = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), spec, 10);
  ASSERT_EQ(regions.size(), 2u);
  const auto& r = regions[0].bbox.x == 100 ? regions[0] : regions[1];
  auto e = pp::region_elevation_extent(mask, cv::Mat(), r, spec);
  ASSERT_TRUE(e.top_seen && e.bottom_seen);
  EXPECT_NEAR(e.top_rad, 10 * kDeg - 20 * 0.5 * kDeg, 1e-9);
  EXPECT_NEAR(e.bottom_rad, 10 * kDeg - 50 * 0.5 * kDeg, 1e-9);
  // The mirror ring ends just above the region: its top is not the object's, its bottom is.
  cv::Mat valid(spec.height_px, spec.width_px, CV_8UC1, cv::Scalar(255));
  valid.rowRange(0, 20).setTo(0);
  e = pp::region_elevation_extent(mask, valid, r, spec);
  EXPECT_FALSE(e.top_seen);
  EXPECT_TRUE(e.bottom_seen);
  // Touching the panorama's last row.
  mask(cv::Rect(100, 20, 10, 80)).setTo(255);
  regions = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), spec, 10);
  const auto& r2 = regions[0].bbox.x == 100 ? regions[0] : regions[1];
  e = pp::region_elevation_extent(mask, cv::Mat(), r2, spec);
  EXPECT_TRUE(e.top_seen);
  EXPECT_FALSE(e.bottom_seen);
}

TEST(StereoRefine, PipelineReportsTheCentreBehindTheSurfaceAndEq14OfTheCorrespondence) {
  const Scene s(2.0, 60 * kDeg, false);
  pp::PipelineConfig c;
  c.refine = config_for_half_size();
  c.direction = pp::PipelineConfig::Direction::kCentroid;
  const pp::Pipeline p(s.rig, c);
  ASSERT_EQ(p.panorama().height_px, s.spec.height_px);
  pp::StereoObject o;
  o.r1 = s.r1;
  o.point_m = s.guess(2.3);
  std::vector<pp::StereoObject> objs{o};
  p.refine(objs, s.bgr1, s.bgr3, s.mask1, cv::Mat(), Eigen::Matrix3d::Identity());
  ASSERT_TRUE(objs[0].refined);
  // The surface is the cylinder of 2.0 m about F1's axis; the centre is put π/4 × half its width behind.
  const double half_width_m = 0.5 * pp::region_median_width_rad(s.mask1, s.r1, s.spec) * 2.0;
  EXPECT_GT(half_width_m, 0.2);  // ±8° at 2 m ≈ 0.28 m
  const Eigen::Vector3d ray = objs[0].point_m - s.rig.f1();
  EXPECT_NEAR(std::hypot(ray.x(), ray.y()), 2.0 + 0.785 * half_width_m, 0.02);
  ASSERT_TRUE(objs[0].depth_eq14_m.has_value());
  // Eq. 14 of the correlated point (on the surface), seen from the z axis: ≈ 2 m from F1's axis.
  const Eigen::Vector3d surface = s.rig.f1() + ray * (2.0 / std::hypot(ray.x(), ray.y()));
  EXPECT_NEAR(*objs[0].depth_eq14_m, std::hypot(surface.x(), surface.y()), 0.03);
}

TEST(StereoRefine, OnlyTheNearestObjectsAreRefined) {
  const Scene s(2.0, 60 * kDeg, false);
  pp::PipelineConfig c;
  c.refine = config_for_half_size();
  c.direction = pp::PipelineConfig::Direction::kCentroid;
  c.refine_max_objects = 1;
  const pp::Pipeline p(s.rig, c);
  pp::StereoObject near_start, far_start;
  near_start.r1 = far_start.r1 = s.r1;
  near_start.point_m = s.guess(2.2), near_start.depth_m = 2.2;
  far_start.point_m = s.guess(2.4), far_start.depth_m = 2.4;
  std::vector<pp::StereoObject> objs{far_start, near_start};
  p.refine(objs, s.bgr1, s.bgr3, s.mask1, cv::Mat(), Eigen::Matrix3d::Identity());
  EXPECT_FALSE(objs[0].refined) << "the farther one is left at its centroid depth";
  EXPECT_TRUE(objs[1].refined);
}

TEST(RegionBottomBand, RowsBelowTheRegionsBottomWhereSeenAndNotAnotherMover) {
  pp::PanoramaSpec spec;
  spec.width_px = 720, spec.height_px = 100, spec.elevation_min_rad = -40 * kDeg, spec.elevation_max_rad = 10 * kDeg;
  cv::Mat mask = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  mask(cv::Rect(100, 20, 10, 30)).setTo(255);  // the region: rows 20..49, columns 100..109
  mask(cv::Rect(100, 10, 20, 5)).setTo(255);   // an arm reaching out higher up: its columns 110..119 do not end at the bottom
  mask(cv::Rect(100, 15, 2, 5)).setTo(255);    // (joins the two)
  mask(cv::Rect(108, 54, 2, 2)).setTo(255);    // another mover inside the band
  const auto regions = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), spec, 3);
  const auto it = std::find_if(regions.begin(), regions.end(), [](const pp::Region& r) { return r.bbox.y == 10; });
  ASSERT_NE(it, regions.end());
  cv::Mat band;
  cv::Mat valid(spec.height_px, spec.width_px, CV_8UC1, cv::Scalar(255));
  valid(cv::Rect(100, 58, 1, 1)).setTo(0);  // one pixel outside the mirror ring
  const pp::Region b = pp::region_bottom_band(mask, valid, *it, spec, 2, 6, band);
  // Rows 52..57 (2 skipped below row 49), columns 100..109, less the other mover's 4 pixels.
  EXPECT_EQ(cv::countNonZero(band), 6 * 10 - 4);
  EXPECT_EQ(cv::countNonZero(band.colRange(110, 120)), 0) << "columns whose region pixels end higher up";
  EXPECT_EQ(b.area_px, 56.0);
  EXPECT_EQ(b.bbox, cv::Rect(100, 52, 10, 6));
  EXPECT_NEAR(b.elevation_rad, spec.row_to_elevation(b.row), 1e-12);
  EXPECT_GT(b.row, 52.0);
  EXPECT_LT(b.row, 57.0);
  // The band is cut by the panorama's end; none at all below the last row.
  mask(cv::Rect(100, 50, 10, 47)).setTo(255);  // now rows 20..96
  const auto tall = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), spec, 3);
  const auto t = std::find_if(tall.begin(), tall.end(), [](const pp::Region& r) { return r.bbox.y == 10; });
  ASSERT_NE(t, tall.end());
  EXPECT_EQ(pp::region_bottom_band(mask, cv::Mat(), *t, spec, 0, 6, band).area_px, 10.0 * 3);  // rows 97..99
  EXPECT_EQ(pp::region_bottom_band(mask, cv::Mat(), *t, spec, 3, 6, band).area_px, 0.0);
  EXPECT_EQ(pp::region_bottom_band(cv::Mat::zeros(5, 5, CV_8UC1), cv::Mat(), *t, spec, 2, 6, band).area_px, 0.0);
}

namespace {

// A person-like textured cylinder standing on a textured floor, optionally behind a nearer textured
// crate-like cylinder that hides its lower part; a far textured sphere behind everything. Rendered
// through the camera model (half-size images), with both cameras' panorama masks of what is visible
// of the person (what segmentation gives).
struct OcclusionScene {
  pg::Rig rig = Scene::half_size(pg::default_rig());
  pg::StereoRig stereo{rig};
  pp::PanoramaSpec spec;
  double floor_rig_z = -1.35;  // the floor 1.25 m below the pivot, the rig origin 0.10 m above it
  Surface person, crate;
  bool with_crate, with_floor;
  cv::Mat bgr1, bgr3, mask1, mask3;
  pp::Region r1, r3;

  double person_dist_m;
  OcclusionScene(double person_dist_m_, double person_bottom_z, bool crate_in_front, bool floor_seen)
      : with_crate(crate_in_front), with_floor(floor_seen), person_dist_m(person_dist_m_) {
    const auto ring = pg::PanoramaSpec::for_mirror(rig.omni1.mirror, 720, 2, pg::PanoramaProjection::kEquirectangular);
    spec.width_px = 720;
    spec.elevation_min_rad = ring.elevation_min_rad;
    spec.elevation_max_rad = ring.elevation_max_rad;
    spec.height_px = static_cast<int>(std::lround((ring.elevation_max_rad - ring.elevation_min_rad) / (0.5 * kDeg)));
    person = {rig.f1(), person_dist_m, 60 * kDeg, 5 * kDeg, person_bottom_z, 0.40};
    crate = {rig.f1(), 1.6, 60 * kDeg, 9 * kDeg, floor_rig_z, -0.75};
    bgr1 = render_view(stereo.camera1());
    bgr3 = render_view(stereo.camera3());
    mask1 = person_mask(rig.f1(), r1);
    mask3 = person_mask(rig.f3(), r3);
  }
  // What a ray from o along d hits first: 0 nothing of the scene, 1 the person, 2 the crate, 3 the floor.
  int first_hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, Eigen::Vector3d& x) const {
    int what = 0;
    double best = 1e9;
    Eigen::Vector3d h;
    if (const double t = person.hit(o, d, h); t > 0 && t < best) best = t, x = h, what = 1;
    if (with_crate)
      if (const double t = crate.hit(o, d, h); t > 0 && t < best) best = t, x = h, what = 2;
    if (with_floor && d.z() < 0)
      if (const double t = (floor_rig_z - o.z()) / d.z(); t > 0 && t < best) best = t, x = o + t * d, what = 3;
    return what;
  }
  cv::Mat render_view(const pg::OmniCamera& cam) const {
    return render_omni(cam, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
      Eigen::Vector3d x = Eigen::Vector3d::Zero();  // set by first_hit when it hits something
      switch (first_hit(o, d, x)) {
        case 1: return texture(std::atan2(x.y() - person.f1.y(), x.x() - person.f1.x()) * person_dist_m * 50.0, x.z() * 50.0);
        case 2: return texture(std::atan2(x.y() - crate.f1.y(), x.x() - crate.f1.x()) * 1.6 * 50.0 + 100.0, x.z() * 50.0 + 100.0);
        case 3: return texture(x.x() * 50.0 + 300.0, x.y() * 50.0 + 200.0);
        default: return far_wall_grey(o, d);
      }
    });
  }
  cv::Mat person_mask(const Eigen::Vector3d& view, pp::Region& region) const {
    cv::Mat m = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
    for (int i = 0; i < spec.height_px; ++i)
      for (int j = 0; j < spec.width_px; ++j) {
        Eigen::Vector3d x;
        if (first_hit(view, spec.direction(j, i), x) == 1) m.at<std::uint8_t>(i, j) = 255;
      }
    const auto regions = pp::extract_regions(m, cv::Mat(), cv::Mat::zeros(m.size(), CV_8UC3), spec, 10);
    EXPECT_EQ(regions.size(), 1u);
    if (!regions.empty()) region = regions[0];
    return m;
  }
  // The pipeline's reported point for the person (matched, starting on the centroid ray at its distance).
  pp::StereoObject report(const pp::PipelineConfig& c) const {
    const pp::Pipeline p(rig, c);
    EXPECT_EQ(p.panorama().height_px, spec.height_px);
    pp::StereoObject o;
    o.r1 = r1, o.r3 = r3;
    const Eigen::Vector3d dir = spec.direction(r1.col, r1.row);
    o.point_m = rig.f1() + person_dist_m / std::hypot(dir.x(), dir.y()) * dir;
    std::vector<pp::StereoObject> objs{o};
    p.refine(objs, bgr1, bgr3, mask1, mask3, Eigen::Matrix3d::Identity());
    return objs[0];
  }
};

pp::PipelineConfig occlusion_config() {
  pp::PipelineConfig c;
  c.refine = config_for_half_size();
  c.direction = pp::PipelineConfig::Direction::kExtentCentre;
  c.floor_z_m = -1.25;
  c.surface_to_centre = 0.0;  // the test surfaces are thin shells: their surface is their centre
  return c;
}

}  // namespace

TEST(OccludedBottom, BottomHiddenByANearerObjectStandsOnTheFloor) {
  // The person (rig z −1.35 … 0.40, centre −0.475) 2.4 m away behind a crate 1.6 m away whose top
  // (−0.75) hides it below ≈ −1.16 from 1-omni: the visible part's extent centre is ≈ 0.1 m high.
  const OcclusionScene s(2.4, -1.35, true, true);
  ASSERT_GT(s.r1.area_px, 200.0);
  ASSERT_GT(s.r3.area_px, 200.0);
  const double centre_z = 0.5 * (-1.35 + 0.40);
  const pp::StereoObject o = s.report(occlusion_config());
  ASSERT_TRUE(o.refined);
  EXPECT_NEAR(o.point_m.z(), centre_z, 0.03);
  EXPECT_FALSE(o.height_m) << "the crate's top is not the person's bottom: nothing to remember";
  ASSERT_TRUE(o.top_z_m);
  EXPECT_NEAR(*o.top_z_m, 0.40, 0.03);

  auto off = occlusion_config();
  off.occluder_depth_share = 0.0;
  off.bottom_agree = false;
  const pp::StereoObject measured = s.report(off);
  EXPECT_GT(measured.point_m.z(), centre_z + 0.06) << "without the rule: the visible part's extent centre";
  EXPECT_TRUE(measured.height_m);
  // Without the occluder rule but with bottom_agree, the crate's top (nearer than the person, so the two
  // cameras' bottoms disagree by its parallax) has the lower bottom raised: the centre ≈ 0.007 m higher
  // still. The occluder rule is what keeps that bottom out of the agreement.
  auto off_agree = off;
  off_agree.bottom_agree = true;
  EXPECT_NEAR(s.report(off_agree).point_m.z(), measured.point_m.z(), 0.01);
  // Without a floor height there is no prior to use: the visible extent stays.
  auto no_floor = occlusion_config();
  no_floor.floor_z_m.reset();
  EXPECT_NEAR(s.report(no_floor).point_m.z(), measured.point_m.z(), 1e-9);
}

TEST(OccludedBottom, OwnBottomOnFreeFloorOrOverTheWallIsMeasured) {
  // Feet on the floor 5 m away, nothing in front: the floor band just below the feet correlates
  // nearer than the person (≈ 0.84 of its depth, below the 0.88 of the band test), but a bottom edge
  // at the floor is the object's own contact: measured.
  const OcclusionScene on_floor(5.0, -1.35, false, true);
  const pp::StereoObject o = on_floor.report(occlusion_config());
  ASSERT_TRUE(o.refined);
  ASSERT_TRUE(o.height_m) << "a bottom of its own is measured and remembered";
  EXPECT_NEAR(*o.height_m, 1.75, 0.05);
  EXPECT_NEAR(o.point_m.z(), 0.5 * (-1.35 + 0.40), 0.03);
  // A body hanging above the floor (rig z −0.6 … 0.40) in front of the far wall: its bottom is its own.
  const OcclusionScene hanging(2.4, -0.6, false, false);
  const pp::StereoObject h = hanging.report(occlusion_config());
  ASSERT_TRUE(h.height_m);
  EXPECT_NEAR(*h.height_m, 1.0, 0.05);
  EXPECT_NEAR(h.point_m.z(), 0.5 * (-0.6 + 0.40), 0.03);
}

TEST(RegionEndBand, TopAndBottomShareOfTheRegionsRows) {
  pp::PanoramaSpec spec;
  cv::Mat mask = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  mask(cv::Rect(100, 20, 4, 40)).setTo(255);  // rows 20..59
  mask(cv::Rect(104, 50, 2, 10)).setTo(255);  // wider at the bottom
  const auto regions = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), spec, 5);
  ASSERT_EQ(regions.size(), 1u);
  cv::Mat band;
  const pp::Region top = pp::region_end_band(mask, regions[0], spec, true, 0.25, band);
  EXPECT_EQ(top.area_px, 10.0 * 4);  // rows 20..29
  EXPECT_EQ(top.bbox, cv::Rect(100, 20, 4, 10));
  EXPECT_EQ(cv::countNonZero(band), 40);
  EXPECT_NEAR(top.row, 24.5, 1e-9);
  const pp::Region bottom = pp::region_end_band(mask, regions[0], spec, false, 0.25, band);
  EXPECT_EQ(bottom.area_px, 10.0 * 6);  // rows 50..59, 6 columns
  EXPECT_EQ(bottom.bbox, cv::Rect(100, 50, 6, 10));
  EXPECT_EQ(pp::region_end_band(mask, regions[0], spec, true, 0.0, band).area_px, 2.0 * 4) << "at least 2 rows";
  EXPECT_EQ(pp::region_end_band(cv::Mat::zeros(5, 5, CV_8UC1), regions[0], spec, true, 0.25, band).area_px, 0.0);
}

namespace {

// A textured flat strip (an arm) 0.6 × 0.12 m, centre `centre`, tilted by `tilt_rad` about the
// horizontal axis across the line of sight: positive brings its bottom end nearer the rig. In front
// of the far wall; rendered through the camera model, with both cameras' panorama masks of it.
struct TiltedStrip {
  pg::Rig rig = Scene::half_size(pg::default_rig());
  pg::StereoRig stereo{rig};
  pp::PanoramaSpec spec;
  Eigen::Vector3d centre, along, across, normal;  // along: from the top end to the bottom end
  static constexpr double kHalfLengthM = 0.3, kHalfWidthM = 0.06;
  cv::Mat bgr1, bgr3, mask1, mask3;
  pp::Region r1, r3;
  TiltedStrip(const Eigen::Vector3d& centre_m, double tilt_rad) : centre(centre_m) {
    const auto ring = pg::PanoramaSpec::for_mirror(rig.omni1.mirror, 720, 2, pg::PanoramaProjection::kEquirectangular);
    spec.width_px = 720;
    spec.elevation_min_rad = ring.elevation_min_rad;
    spec.elevation_max_rad = ring.elevation_max_rad;
    spec.height_px = static_cast<int>(std::lround((ring.elevation_max_rad - ring.elevation_min_rad) / (0.5 * kDeg)));
    const Eigen::Vector3d radial = Eigen::Vector3d(centre.x(), centre.y(), 0.0).normalized();
    along = -std::sin(tilt_rad) * radial - std::cos(tilt_rad) * Eigen::Vector3d::UnitZ();
    across = Eigen::Vector3d::UnitZ().cross(radial);
    normal = along.cross(across);
    auto grey = [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
      Eigen::Vector3d x;
      return hit(o, d, x) ? texture((x - centre).dot(along) * 50.0, (x - centre).dot(across) * 50.0) : far_wall_grey(o, d);
    };
    bgr1 = render_omni(stereo.camera1(), grey);
    bgr3 = render_omni(stereo.camera3(), grey);
    mask1 = strip_mask(rig.f1(), r1);
    mask3 = strip_mask(rig.f3(), r3);
  }
  bool hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, Eigen::Vector3d& x) const {
    const double dn = d.dot(normal);
    if (std::fabs(dn) < 1e-9) return false;
    const double t = (centre - o).dot(normal) / dn;
    if (t <= 0) return false;
    x = o + t * d;
    return std::fabs((x - centre).dot(along)) <= kHalfLengthM && std::fabs((x - centre).dot(across)) <= kHalfWidthM;
  }
  cv::Mat strip_mask(const Eigen::Vector3d& view, pp::Region& region) const {
    cv::Mat m = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
    for (int i = 0; i < spec.height_px; ++i)
      for (int j = 0; j < spec.width_px; ++j) {
        Eigen::Vector3d x;
        if (hit(view, spec.direction(j, i), x)) m.at<std::uint8_t>(i, j) = 255;
      }
    const auto regions = pp::extract_regions(m, cv::Mat(), cv::Mat::zeros(m.size(), CV_8UC3), spec, 10);
    EXPECT_EQ(regions.size(), 1u);
    if (!regions.empty()) region = regions[0];
    return m;
  }
  pp::StereoObject report(const pp::PipelineConfig& c = occlusion_config()) const {
    const pp::Pipeline p(rig, c);
    EXPECT_EQ(p.panorama().height_px, spec.height_px);
    pp::StereoObject o;
    o.r1 = r1, o.r3 = r3;
    const Eigen::Vector3d dir = spec.direction(r1.col, r1.row);
    o.point_m = rig.f1() + std::hypot(centre.x() - rig.f1().x(), centre.y() - rig.f1().y()) / std::hypot(dir.x(), dir.y()) * dir;
    std::vector<pp::StereoObject> objs{o};
    p.refine(objs, bgr1, bgr3, mask1, mask3, Eigen::Matrix3d::Identity());
    return objs[0];
  }
  double elevation_error_rad(const pp::StereoObject& o) const {
    const Eigen::Vector3d v = centre - rig.f2();
    return o.elevation_rad - std::atan2(v.z(), std::hypot(v.x(), v.y()));
  }
};

}  // namespace

TEST(TiltedExtent, AnExtentAboveTheFloorWithItsBottomNearerIsCentredOnItsEnds) {
  // An arm swung 50° toward the rig, its centre 1.8 m away and 0.45 m below F2, well above the floor:
  // put at the object's depth, its nearer bottom edge is too low (1.0° low without the rule).
  const Eigen::Vector3d centre(1.8 * std::cos(60 * kDeg), 1.8 * std::sin(60 * kDeg), pg::default_rig().h_m - 0.45);
  const TiltedStrip forward(centre, 50 * kDeg);
  ASSERT_GT(forward.r1.area_px, 100.0);
  const pp::StereoObject o = forward.report();
  ASSERT_TRUE(o.refined);
  EXPECT_FALSE(o.stands);
  EXPECT_LT(std::fabs(forward.elevation_error_rad(o)), 0.3 * kDeg) << forward.elevation_error_rad(o) / kDeg;

  // Upright (no tilt): nothing to correct, the extent centre as before.
  const TiltedStrip upright(centre, 0.0);
  const pp::StereoObject u = upright.report();
  ASSERT_TRUE(u.refined);
  EXPECT_LT(std::fabs(upright.elevation_error_rad(u)), 0.3 * kDeg) << upright.elevation_error_rad(u) / kDeg;

  // Its bottom farther (swung back): not corrected (a farther bottom may be hidden or revealed
  // background), so the edge put at the object's depth is too high.
  const TiltedStrip back(centre, -50 * kDeg);
  const pp::StereoObject b = back.report();
  ASSERT_TRUE(b.refined);
  EXPECT_GT(back.elevation_error_rad(b), 0.4 * kDeg) << back.elevation_error_rad(b) / kDeg;
}

TEST(TiltedExtent, AnUncorrelatedBottomQuarterIsCutAsThePlaceTheObjectLeft) {
  // An upright arm 1.8 m away, 0.45 m below F2, its region in both cameras fused with 12 rows (6°)
  // below it that show the far wall (the place an arm raised off its rest pose just left, which the
  // background still holds): the bottom quarter does not correlate near the arm's depth.
  const Eigen::Vector3d centre(1.8 * std::cos(60 * kDeg), 1.8 * std::sin(60 * kDeg), pg::default_rig().h_m - 0.45);
  TiltedStrip fused(centre, 0.0);
  auto extend = [&](cv::Mat& mask, pp::Region& region) {
    int bottom = -1;
    for (int i = 0; i < mask.rows; ++i)
      if (cv::countNonZero(mask.row(i)) > 0) bottom = i;
    ASSERT_GT(bottom, 0);
    for (int j = 0; j < mask.cols; ++j)
      if (mask.at<std::uint8_t>(bottom, j))
        for (int i = bottom + 1; i <= std::min(mask.rows - 1, bottom + 12); ++i) mask.at<std::uint8_t>(i, j) = 255;
    const auto regions = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), fused.spec, 10);
    ASSERT_EQ(regions.size(), 1u);
    region = regions[0];
  };
  extend(fused.mask1, fused.r1);
  extend(fused.mask3, fused.r3);
  const pp::StereoObject o = fused.report();
  ASSERT_TRUE(o.refined);
  EXPECT_LT(std::fabs(fused.elevation_error_rad(o)), 0.5 * kDeg) << fused.elevation_error_rad(o) / kDeg;

  // Without the rule the extent reaches 6° lower: the centre ≈ 3° low.
  auto off = occlusion_config();
  off.cut_uncorrelated_bottom = false;
  const pp::StereoObject uncut = fused.report(off);
  EXPECT_LT(fused.elevation_error_rad(uncut), -2.0 * kDeg) << fused.elevation_error_rad(uncut) / kDeg;

  // Swung 50° toward the rig and fused so: its ends are correlated without the part cut off, and
  // the centre is put between them (c3el), in depth too (−0.57°, −0.006 m; with the ends left
  // uncorrelated after a cut: −1.28°, +0.021 m).
  TiltedStrip swung(centre, 50 * kDeg);
  extend(swung.mask1, swung.r1);
  extend(swung.mask3, swung.r3);
  const pp::StereoObject w = swung.report();
  ASSERT_TRUE(w.refined);
  const Eigen::Vector3d v = centre - swung.rig.f2();
  EXPECT_LT(std::fabs(swung.elevation_error_rad(w)), 0.8 * kDeg) << swung.elevation_error_rad(w) / kDeg;
  EXPECT_LT(std::fabs(w.depth_m - std::hypot(v.x(), v.y())), 0.012) << w.depth_m - std::hypot(v.x(), v.y());

  // The arm alone: its bottom quarter correlates, nothing is cut (the extent centre as before).
  const TiltedStrip alone(centre, 0.0);
  const pp::StereoObject a = alone.report();
  ASSERT_TRUE(a.refined);
  EXPECT_LT(std::fabs(alone.elevation_error_rad(a)), 0.3 * kDeg) << alone.elevation_error_rad(a) / kDeg;
}

TEST(TiltedExtent, OneCamerasBottomFusedWithThePlaceBelowIsRaisedToTheOthers) {
  // An arm 1.8 m away, 0.45 m below F2, whose 3-omni region only is fused with 6 rows (3°) below it
  // over the far wall (t−1's pose or the place it left, in that camera's view): 1-omni's bottom
  // quarter correlates, so nothing is cut; the two bottoms disagree and the lower is raised.
  const Eigen::Vector3d centre(1.8 * std::cos(60 * kDeg), 1.8 * std::sin(60 * kDeg), pg::default_rig().h_m - 0.45);
  auto extend3 = [](TiltedStrip& s) {
    int bottom = -1;
    for (int i = 0; i < s.mask3.rows; ++i)
      if (cv::countNonZero(s.mask3.row(i)) > 0) bottom = i;
    ASSERT_GT(bottom, 0);
    for (int j = 0; j < s.mask3.cols; ++j)
      if (s.mask3.at<std::uint8_t>(bottom, j))
        for (int i = bottom + 1; i <= std::min(s.mask3.rows - 1, bottom + 6); ++i) s.mask3.at<std::uint8_t>(i, j) = 255;
    const auto regions = pp::extract_regions(s.mask3, cv::Mat(), cv::Mat::zeros(s.mask3.size(), CV_8UC3), s.spec, 10);
    ASSERT_EQ(regions.size(), 1u);
    s.r3 = regions[0];
  };
  auto off = occlusion_config();
  off.bottom_agree = false;
  for (const double tilt_deg : {0.0, 50.0}) {
    SCOPED_TRACE(tilt_deg);
    TiltedStrip s(centre, tilt_deg * kDeg);
    extend3(s);
    const pp::StereoObject with = s.report(), without = s.report(off);
    ASSERT_TRUE(with.refined);
    ASSERT_TRUE(without.refined);
    EXPECT_LT(std::fabs(s.elevation_error_rad(with)), 0.3 * kDeg) << s.elevation_error_rad(with) / kDeg;
    EXPECT_LT(s.elevation_error_rad(without), -0.5 * kDeg) << s.elevation_error_rad(without) / kDeg;
  }
  // Both cameras' regions as they are: the bottoms agree, the same report with the rule or without.
  const TiltedStrip alone(centre, 50 * kDeg);
  EXPECT_DOUBLE_EQ(alone.report().elevation_rad, alone.report(off).elevation_rad);
}

TEST(RegionTopContinuedRow, OverRowsThatLookLikeTheRegionNotWhatIsBesideThem) {
  // A wall (grey-brown, ±6 DN texture) with a skin-coloured arm in columns 100..105 from row 20 down;
  // the mask flags it from row 25 only (its top end did not move).
  pp::PanoramaSpec spec;
  cv::Mat pano(spec.height_px, spec.width_px, CV_8UC3);
  cv::RNG rng(7);
  for (int i = 0; i < pano.rows; ++i)
    for (int j = 0; j < pano.cols; ++j) {
      const bool arm = j >= 100 && j <= 105 && i >= 20;
      const int n = rng.uniform(-6, 7);
      pano.at<cv::Vec3b>(i, j) = arm ? cv::Vec3b(125 + n, 140 + n, 160 + n) : cv::Vec3b(80 + n, 95 + n, 100 + n);
    }
  cv::Mat mask = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  mask(cv::Rect(100, 25, 6, 30)).setTo(255);
  auto region = [&] {
    const auto regions = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), spec, 5);
    EXPECT_EQ(regions.size(), 1u);
    return regions.empty() ? pp::Region{} : regions[0];
  };
  EXPECT_EQ(pp::region_top_continued_row(mask, pano, region(), spec, 8), 20) << "the arm's unflagged top rows";
  EXPECT_EQ(pp::region_top_continued_row(mask, pano, region(), spec, 3), 22) << "at most max_rows";
  EXPECT_EQ(pp::region_top_continued_row(mask, pano, region(), spec, 0), 25);
  // Flagged from its true top: the wall above is not continued.
  mask(cv::Rect(100, 20, 6, 5)).setTo(255);
  EXPECT_EQ(pp::region_top_continued_row(mask, pano, region(), spec, 8), 20);
  EXPECT_EQ(pp::region_top_continued_row(cv::Mat::zeros(5, 5, CV_8UC1), pano, region(), spec, 8), -1);
  EXPECT_EQ(pp::region_top_continued_row(mask, cv::Mat(), region(), spec, 8), -1);
}

TEST(TiltedExtent, ATiltedExtentIsCentredBetweenItsEndsInDepthToo) {
  // The arm swung 50° toward the rig (as above): the whole region's correlated depth is not midway
  // between its ends' (here 0.020 m beyond the centre); midway between the ends' it is 0.013 m short.
  const Eigen::Vector3d centre(1.8 * std::cos(60 * kDeg), 1.8 * std::sin(60 * kDeg), pg::default_rig().h_m - 0.45);
  const TiltedStrip forward(centre, 50 * kDeg);
  auto depth_error_m = [&](bool between) {
    auto c = occlusion_config();
    c.centre_between_ends = between;
    const pp::StereoObject o = forward.report(c);
    EXPECT_TRUE(o.refined);
    const Eigen::Vector3d v = centre - forward.rig.f2();
    return o.depth_m - std::hypot(v.x(), v.y());
  };
  const double on = depth_error_m(true), off = depth_error_m(false);
  EXPECT_LT(std::fabs(on), 0.016) << on;
  EXPECT_GT(std::fabs(off), 0.018) << off;
}
