// Benchmark of the geometry hot paths (issue #6). Prints one JSON object:
//  unwarp:      PanoramaUnwarper::apply on a 2560x1920 BGR frame (CV_16SC2 fixed-point maps),
//  baseline:    plain cv::remap of the same frame with the same maps as float CV_32FC1 (in the same run),
//  ratio:       unwarp median / baseline median (target ≤ 1.2),
//  triangulate: 1e5 pixel pairs → point + sigma, with back-projection of the 2e5 pixels as its baseline.
// Usage: bench_geometry [--reps N] [--threads N] [--pano WxH]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "panohead/geometry/stereo.hpp"
#include "panohead/geometry/unwarp.hpp"

namespace pg = panohead::geometry;

namespace {

struct Stats {
  double median_ms, p99_ms, max_ms;
};

Stats summarise(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  const auto q = [&](double p) { return t[static_cast<std::size_t>(p * (t.size() - 1) + 0.5)]; };
  return {q(0.5), q(0.99), t.back()};
}

double time_ms(const std::function<void()>& f) {
  const auto a = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
}

// Times `f` and its baseline `g` alternately, so both see the same machine load (shared host).
std::pair<Stats, Stats> measure_pair(int reps, const std::function<void()>& f, const std::function<void()>& g) {
  f();  // warm-up (page faults, lazy allocation)
  g();
  std::vector<double> tf, tg;
  for (int i = 0; i < reps; ++i) {
    tf.push_back(time_ms(f));
    tg.push_back(time_ms(g));
  }
  return {summarise(tf), summarise(tg)};
}

std::string json(const Stats& s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "{\"median_ms\": %.4f, \"p99_ms\": %.4f, \"max_ms\": %.4f}", s.median_ms, s.p99_ms, s.max_ms);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 50, threads = 1, pw = 2048, ph = 512;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::max(3, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--pano") && i + 1 < argc) {
      if (std::sscanf(argv[++i], "%dx%d", &pw, &ph) != 2 || pw < 16 || ph < 16) return std::fprintf(stderr, "bad --pano\n"), 2;
    } else {
      std::fprintf(stderr, "usage: bench_geometry [--reps N] [--threads N] [--pano WxH]\n");
      return 2;
    }
  }
  cv::setNumThreads(threads);
  const pg::Rig rig = pg::default_rig();
  const pg::OmniCamera cam = rig.camera1();

  cv::Mat frame(1920, 2560, CV_8UC3);
  cv::randu(frame, cv::Scalar::all(0), cv::Scalar::all(255));
  const auto t0 = std::chrono::steady_clock::now();
  const pg::PanoramaUnwarper unwarper(cam, pg::PanoramaSpec::for_mirror(cam.calibration().mirror, pw, ph, pg::PanoramaProjection::kCylindrical));
  const double build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  cv::Mat pano, pano_ref;
  const auto [unwarp, baseline] = measure_pair(
      reps, [&] { unwarper.apply(frame, pano); },
      [&] { cv::remap(frame, pano_ref, unwarper.map_x(), unwarper.map_y(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0)); });

  // 1e5 pixel pairs of random visible points (0.5–6 m).
  const pg::StereoRig stereo(rig);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> az(-3.14159, 3.14159), dist(0.5, 6.0), dz(-0.4, 0.4);
  std::vector<Eigen::Vector2d> p1, p3;
  while (p1.size() < 100000) {
    const double a = az(rng), d = dist(rng);
    const Eigen::Vector3d x(d * std::cos(a), d * std::sin(a), rig.h_m + dz(rng) * d);
    const auto q1 = stereo.camera1().project(x), q3 = stereo.camera3().project(x);
    if (!q1.valid() || !q3.valid()) continue;
    p1.push_back(q1.pixel);
    p3.push_back(q3.pixel);
  }
  double sink = 0.0;
  int valid = 0;
  const int tri_reps = std::max(3, reps / 5);
  const auto [tri, bp] = measure_pair(
      tri_reps,
      [&] {
        valid = 0;
        for (std::size_t i = 0; i < p1.size(); ++i) {
          const pg::Triangulation t = stereo.triangulate(p1[i], p3[i]);
          valid += t.valid();
          sink += t.sigma_depth_m;
        }
      },
      [&] {
        for (std::size_t i = 0; i < p1.size(); ++i) {
          sink += stereo.camera1().back_project(p1[i]).ray.x() + stereo.camera3().back_project(p3[i]).ray.x();
        }
      });

  std::printf("{\n  \"bench\": \"geometry\",\n  \"threads\": %d,\n  \"reps\": %d,\n", threads, reps);
  std::printf("  \"unwarp\": {\"input\": \"2560x1920 BGR\", \"output\": \"%dx%d\", \"maps\": \"CV_16SC2 fixed point\", \"map_build_ms\": %.1f, \"stats\": %s},\n",
              pw, ph, build_ms, json(unwarp).c_str());
  std::printf("  \"baseline\": {\"what\": \"plain cv::remap, same frame, same %dx%d maps as CV_32FC1\", \"stats\": %s},\n", pw, ph,
              json(baseline).c_str());
  std::printf("  \"ratio\": %.3f,\n", unwarp.median_ms / baseline.median_ms);
  std::printf("  \"triangulate\": {\"pairs\": %zu, \"valid\": %d, \"ns_per_pair\": %.1f, \"stats\": %s,\n", p1.size(), valid,
              tri.median_ms * 1e6 / p1.size(), json(tri).c_str());
  std::printf("    \"baseline\": {\"what\": \"back-projection of the same 2e5 pixels\", \"stats\": %s}},\n", json(bp).c_str());
  std::printf("  \"checksum\": %.6g\n}\n", sink);
  return 0;
}
