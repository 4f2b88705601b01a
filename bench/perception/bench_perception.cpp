// bench_perception [--spool DIR] [--frames N] [--threads N] [--no-retain-freed-memory]
//
// Frames: a renderer spool (DIR/cam1, DIR/cam3, DIR/joint_states.csv) or, by default, synthetic omni
// frames made by sampling a textured world through the geometry library's back-projection (a moving
// textured disc, the head yawing 1°/frame). Each frame pair runs the whole pipeline (Pipeline::process,
// two camera threads); baselines in the same run on the same frames: cv::remap of one full frame to a
// 3600×900 panorama (geometry's PanoramaUnwarper maps) and OpenCV MOG2 on one full-resolution frame.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <sys/resource.h>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "panohead/geometry/rig.hpp"
#include "panohead/geometry/unwarp.hpp"
#include "panohead/perception/detect_io.hpp"
#include "panohead/perception/ego_motion.hpp"
#include "panohead/perception/pipeline.hpp"
#include "panohead/perception/process_memory.hpp"

namespace {
using Clock = std::chrono::steady_clock;
namespace pp = panohead::perception;

struct Stats {
  double median_ms = 0, p99_ms = 0, max_ms = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median_ms = v[v.size() / 2];
  s.p99_ms = v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(v.size()))) - 1)];
  s.max_ms = v.back();
  return s;
}

std::string json(const Stats& s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "{\"median_ms\": %.3f, \"p99_ms\": %.3f, \"max_ms\": %.3f}", s.median_ms, s.p99_ms, s.max_ms);
  return buf;
}

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double load_1min() {
  double load = -1.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1.0;
    std::fclose(f);
  }
  return load;
}

// CPU time of the whole process (all threads), ms: on a shared host the wall time includes waiting
// for other processes' cores; the CPU time is what the pipeline itself costs (≤ 2 × wall on 2 cores).
double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Minor page faults of the process so far: fresh memory touched for the first time (a buffer
// allocated and returned to the kernel every frame costs one fault per 4 KiB page, kernel time).
double minor_faults() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_minflt);
}

// Synthetic omni frame: every pixel's ray (geometry back-projection) samples a world texture by the
// base-frame direction; a textured disc at (disc_az, −0.2 rad) moves in front of it.
cv::Mat synth_frame(const panohead::geometry::OmniCamera& cam, const Eigen::Matrix3d& r_base_rig, const cv::Mat& world,
                    const cv::Mat& disc, double disc_az) {
  const auto& k = cam.calibration().intrinsics;
  cv::Mat mx(k.height_px, k.width_px, CV_32FC1, cv::Scalar(-1)), my(k.height_px, k.width_px, CV_32FC1, cv::Scalar(-1));
  cv::Mat dx(k.height_px, k.width_px, CV_32FC1, cv::Scalar(-1)), dy(k.height_px, k.width_px, CV_32FC1, cv::Scalar(-1));
  for (int v = 0; v < k.height_px; v += 1) {
    for (int u = 0; u < k.width_px; u += 1) {
      const auto bp = cam.back_project({u, v});
      if (!bp.valid()) continue;
      const Eigen::Vector3d d = r_base_rig * bp.ray;
      const double a = std::atan2(d.y(), d.x()), e = std::asin(std::clamp(d.z(), -1.0, 1.0));
      mx.at<float>(v, u) = static_cast<float>((a + std::numbers::pi) / (2 * std::numbers::pi) * world.cols);
      my.at<float>(v, u) = static_cast<float>((0.9 - e) / 1.8 * world.rows);
      const double da = std::remainder(a - disc_az, 2 * std::numbers::pi), de = e + 0.2;
      if (da * da + de * de < 0.15 * 0.15) {
        dx.at<float>(v, u) = static_cast<float>((da / 0.15 + 1) * 0.5 * disc.cols);
        dy.at<float>(v, u) = static_cast<float>((de / 0.15 + 1) * 0.5 * disc.rows);
      }
    }
  }
  cv::Mat out, obj;
  cv::remap(world, out, mx, my, cv::INTER_LINEAR, cv::BORDER_WRAP);
  cv::remap(disc, obj, dx, dy, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  obj.copyTo(out, dx >= 0);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string spool;
  int frames = 24, threads = 2;
  bool no_retain = false;  // glibc's default allocator policy instead of vision_pc's (process_memory.hpp)
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--spool") && i + 1 < argc) spool = argv[++i];
    else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::max(4, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--no-retain-freed-memory")) no_retain = true;
    else {
      std::fprintf(stderr, "usage: bench_perception [--spool DIR] [--frames N] [--threads N] [--no-retain-freed-memory]\n");
      return 2;
    }
  }
  cv::setNumThreads(threads);
  if (!no_retain) pp::retain_freed_memory();  // as vision_pc run / detect do
  const auto rig = panohead::geometry::default_rig();
  std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
  std::vector<pp::JointSample> poses;
  std::string source;
  if (!spool.empty()) {
    const auto plan = pp::plan_sequence(spool + "/cam1", spool + "/cam3");
    const auto track = pp::JointTrack::from_csv(spool + "/joint_states.csv");
    for (const auto& fp : plan.pairs) {
      if (static_cast<int>(pairs.size()) >= frames) break;
      pairs.emplace_back(cv::imread(fp.path1, cv::IMREAD_COLOR), cv::imread(fp.path3, cv::IMREAD_COLOR));
      if (pairs.back().first.empty() || pairs.back().second.empty()) {
        std::fprintf(stderr, "bench_perception: cannot read %s\n", fp.name.c_str());
        return 2;
      }
      poses.push_back(track.at(fp.stamp_ns).value_or(pp::JointSample{fp.stamp_ns, 0, 0, 0}));
    }
    source = "renderer spool " + spool;
  } else {
    cv::Mat world(900, 3600, CV_8UC3), disc(64, 64, CV_8UC3);
    cv::RNG rng(7);
    rng.fill(world, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
    cv::GaussianBlur(world, world, cv::Size(0, 0), 3.0);
    cv::normalize(world, world, 20, 235, cv::NORM_MINMAX);
    rng.fill(disc, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
    cv::GaussianBlur(disc, disc, cv::Size(0, 0), 1.5);
    const auto cam1 = rig.camera1(), cam3 = rig.camera3();
    const Eigen::Matrix3d r_hr = rig.mounting.rotation();
    for (int f = 0; f < std::min(frames, 8); ++f) {
      const pp::JointSample js{static_cast<std::int64_t>(f * 166'666'667LL), 0.0175 * f, 0.0, 0.0};
      const Eigen::Matrix3d r = pp::head_rotation(js) * r_hr;
      pairs.emplace_back(synth_frame(cam1, r, world, disc, 0.5 + 0.04 * f), synth_frame(cam3, r, world, disc, 0.5 + 0.04 * f));
      poses.push_back(js);
    }
    source = "synthetic (geometry back-projection of a textured world, head yaw 1 deg/frame, moving disc)";
  }
  if (pairs.size() < 4) {
    std::fprintf(stderr, "bench_perception: need at least 4 frame pairs\n");
    return 2;
  }
  // Repeat the sequence (with advancing stamps) until `frames` pairs were processed.
  pp::Pipeline pipeline(rig, pp::PipelineConfig{});
  std::vector<double> total, cpu, faults, seg, unwarp, ego, dom, resid, reg, match;
  std::size_t detections = 0;
  const double period = poses.size() > 1 ? static_cast<double>(poses[1].stamp_ns - poses[0].stamp_ns) : 1.6e8;
  for (int f = 0; f < frames; ++f) {
    const std::size_t i = static_cast<std::size_t>(f) % pairs.size();
    pp::JointSample js = poses[i];
    js.stamp_ns = static_cast<std::int64_t>(f * period);
    const auto t0 = Clock::now();
    const double cpu0 = process_cpu_ms(), faults0 = minor_faults();
    const auto r = pipeline.process(pairs[i].first, pairs[i].second, js.stamp_ns, js);
    const double ms = ms_since(t0);
    const double cpu_ms = process_cpu_ms() - cpu0, n_faults = minor_faults() - faults0;
    if (f < 3) continue;  // warm-up: the background stack fills
    total.push_back(ms);
    cpu.push_back(cpu_ms);
    faults.push_back(n_faults);
    seg.push_back(r.times.segment_wall_ms);
    unwarp.push_back(r.times.unwarp_ms);
    ego.push_back(r.times.ego_ms);
    dom.push_back(r.times.dominant_ms);
    resid.push_back(r.times.residual_ms);
    reg.push_back(r.times.regions_ms);
    match.push_back(r.times.match_ms + r.times.track_ms);
    detections += r.detections.size();
  }
  // Baselines on the same frames.
  panohead::geometry::PanoramaSpec big;
  big.width_px = 3600;
  big.height_px = 900;
  const panohead::geometry::PanoramaUnwarper full_unwarp(rig.camera1(), big);
  std::vector<double> remap_ms, mog_ms;
  auto mog = cv::createBackgroundSubtractorMOG2(500, 16.0, false);
  cv::Mat dst, fg;
  for (int f = 0; f < frames; ++f) {
    const auto& img = pairs[static_cast<std::size_t>(f) % pairs.size()].first;
    auto t0 = Clock::now();
    full_unwarp.apply(img, dst);
    remap_ms.push_back(ms_since(t0));
    t0 = Clock::now();
    mog->apply(img, fg);
    mog_ms.push_back(ms_since(t0));
  }
  const auto& spec = pipeline.panorama();
  std::printf("{\n  \"bench\": \"perception\",\n  \"source\": \"%s\",\n  \"frame_pairs\": %zu,\n  \"image\": \"2560x1920 BGR x 2 cameras\",\n",
              source.c_str(), total.size());
  std::printf("  \"panorama\": \"%dx%d at pyramid level %d\",\n  \"threads\": %d,\n", spec.width_px, spec.height_px, spec.level, threads);
  std::printf("  \"end_to_end\": %s,\n", json(stats(total)).c_str());
  std::printf("  \"cpu_per_pair_all_threads\": %s,\n", json(stats(cpu)).c_str());
  std::printf("  \"retain_freed_memory\": %s,\n", no_retain ? "false" : "true");
  std::printf("  \"minor_page_faults_per_pair_median\": %.0f,\n", stats(faults).median_ms);
  std::printf("  \"host_load_1min\": %.2f,\n", load_1min());
  std::printf("  \"stages\": {\"segmentation_wall_both_cameras\": %s,\n", json(stats(seg)).c_str());
  std::printf("             \"unwarp_sum\": %s,\n             \"ego_motion_sum\": %s,\n", json(stats(unwarp)).c_str(), json(stats(ego)).c_str());
  std::printf("             \"dominant_motion_sum\": %s,\n             \"background_residual_sum\": %s,\n", json(stats(dom)).c_str(),
              json(stats(resid)).c_str());
  std::printf("             \"regions_sum\": %s,\n             \"match_track_attention\": %s},\n", json(stats(reg)).c_str(),
              json(stats(match)).c_str());
  std::printf("  \"baseline_remap_full_frame\": {\"what\": \"cv::remap of one 2560x1920 frame to 3600x900 (geometry maps)\", \"stats\": %s},\n",
              json(stats(remap_ms)).c_str());
  std::printf("  \"baseline_mog2_full_frame\": {\"what\": \"OpenCV MOG2 apply on one 2560x1920 frame\", \"stats\": %s},\n",
              json(stats(mog_ms)).c_str());
  std::printf("  \"goal_median_ms\": 30,\n  \"detections\": %zu\n}\n", detections);
  return 0;
}
