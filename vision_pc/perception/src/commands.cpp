// vision_pc run / detect / eval (issue #8). Errors are reported on stderr with what and where;
// bad frames are reported and skipped, never a crash.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "commands.hpp"
#include "panohead/cli.hpp"
#include "panohead/config.hpp"
#include "panohead/geometry/rig.hpp"
#include "panohead/perception/detect_io.hpp"
#include "panohead/perception/pipeline.hpp"
#include "panohead/perception/process_memory.hpp"
#include "run_process.hpp"

namespace panohead::vision {
namespace {

using perception::FrameResult;
using perception::Pipeline;
using perception::PipelineConfig;

struct StageLog {
  std::vector<double> total, segment, match, refine, unwarp, ego, dominant, residual, regions;
  void add(const perception::StageTimes& t) {
    total.push_back(t.total_ms);
    segment.push_back(t.segment_wall_ms);
    match.push_back(t.match_ms + t.track_ms);
    refine.push_back(t.refine_ms);
    unwarp.push_back(t.unwarp_ms);
    ego.push_back(t.ego_ms);
    dominant.push_back(t.dominant_ms);
    residual.push_back(t.residual_ms);
    regions.push_back(t.regions_ms);
  }
  static double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  }
  void print(std::ostream& out) const {
    out << std::fixed;
    out.precision(1);
    out << "vision_pc detect: median ms per pair: total " << median(total) << " (segmentation wall " << median(segment)
        << ", matching+tracking+attention " << median(match) << ", full-res depth " << median(refine) << "); summed over both cameras: unwarp " << median(unwarp)
        << ", ego-motion " << median(ego) << ", dominant motion " << median(dominant) << ", background+residual "
        << median(residual) << ", regions " << median(regions) << "\n";
  }
};

int usage_error(const std::string& prog, const std::string& msg) {
  std::cerr << prog << ": " << msg << " (see " << prog << " --help)\n";
  return 2;
}

}  // namespace

int cmd_run(int argc, char** argv) { return run_process(argc, argv); }

int cmd_detect(int argc, char** argv) {
  const std::string prog = "vision_pc detect";
  cli::Parser cli(prog, "Run the whole perception pipeline offline on two PNG sequences; one JSON line per frame pair.");
  cli.option("calib", "FILE", "rig calibration (calib/default_rig.yaml format)")
      .option("cam1", "DIR", "1-omni PNG sequence (same sorted file names = same instant)")
      .option("cam3", "DIR", "3-omni PNG sequence")
      .option("joint-states", "FILE.csv", "head pose stamp_s,yaw_rad,pitch_rad,roll_rad (default: head still)")
      .option("out", "FILE.jsonl", "output: {\"frame\", \"objects\": [...], \"target\"} per frame pair")
      .option("config", "FILE", "vision_pc.yaml with the perception keys (default: built-in defaults)")
      .option("segmenter", "NAME", "ego-motion (ours, default) or mog2 (OpenCV MOG2 baseline)", "ego-motion")
      .option("fps", "HZ", "frame rate when there is no times.csv", "6")
      .option("debug-dir", "DIR", "also write each frame's panoramas with the moving mask overlaid (PNG)")
      .epilog("Frame times come from times.csv (frame,stamp_s) in DIR1, DIR3 or their parent, else --fps.\n"
              "Unreadable or mismatched frames are reported on stderr and skipped.");
  try {
    cli.parse(argc, argv);
    if (cli.answer_help_or_version(std::cout)) return 0;
    for (const char* req : {"calib", "cam1", "cam3", "out"})
      if (!cli.value(req)) return usage_error(prog, std::string("--") + req + " is required");
    const std::string seg_name = cli.value_or("segmenter", "ego-motion");
    if (seg_name != "ego-motion" && seg_name != "mog2") return usage_error(prog, "--segmenter must be ego-motion or mog2");
    double fps = 0;
    try {
      fps = std::stod(cli.value_or("fps", "6"));
    } catch (const std::exception&) {
      fps = 0;
    }
    if (!(fps > 0 && fps <= 1000)) return usage_error(prog, "--fps must be in (0, 1000]");

    const geometry::Rig rig = geometry::load_rig(*cli.value("calib"));
    PipelineConfig cfg;
    if (auto path = cli.value("config")) cfg = read_vision_config(*path).pipeline;
    cfg.segmenter = seg_name == "mog2" ? PipelineConfig::Segmenter::kMog2 : PipelineConfig::Segmenter::kEgoMotion;

    std::optional<perception::JointTrack> joints;
    if (auto js = cli.value("joint-states")) joints = perception::JointTrack::from_csv(*js);

    const auto plan = perception::plan_sequence(*cli.value("cam1"), *cli.value("cam3"), fps);
    for (const auto& p : plan.problems) std::cerr << prog << ": " << p << "\n";
    if (plan.pairs.empty()) {
      std::cerr << prog << ": no frame pairs to process\n";
      return 1;
    }
    const auto debug_dir = cli.value("debug-dir");
    if (debug_dir) {
      std::error_code ec;
      std::filesystem::create_directories(*debug_dir, ec);
      if (ec) {
        std::cerr << prog << ": cannot create --debug-dir " << *debug_dir << ": " << ec.message() << "\n";
        return 2;
      }
    }
    std::ofstream out(*cli.value("out"));
    if (!out) {
      std::cerr << prog << ": cannot write " << *cli.value("out") << "\n";
      return 2;
    }
    perception::retain_freed_memory();  // no page faults of the per-frame temporaries (process_memory.hpp)
    Pipeline pipeline(rig, cfg);
    StageLog log;
    std::size_t done = 0, skipped = 0;
    for (const auto& fp : plan.pairs) {
      const cv::Mat img1 = cv::imread(fp.path1, cv::IMREAD_COLOR), img3 = cv::imread(fp.path3, cv::IMREAD_COLOR);
      if (img1.empty() || img3.empty()) {
        std::cerr << prog << ": frame " << fp.name << ": cannot decode " << (img1.empty() ? fp.path1 : fp.path3) << ", skipped\n";
        ++skipped;
        continue;
      }
      std::optional<perception::JointSample> pose;
      if (joints) {
        pose = joints->at(fp.stamp_ns);
        if (!pose) std::cerr << prog << ": frame " << fp.name << ": no joint state near its time; ego-motion not predicted\n";
      } else {
        pose = perception::JointSample{fp.stamp_ns, 0.0, 0.0, 0.0};  // head still
      }
      FrameResult r;
      try {
        r = pipeline.process(img1, img3, fp.stamp_ns, pose);
      } catch (const std::invalid_argument& e) {
        std::cerr << prog << ": frame " << fp.name << ": " << e.what() << ", skipped\n";
        ++skipped;
        continue;
      }
      if (debug_dir) {
        for (int c = 0; c < 2; ++c) {
          cv::Mat view = pipeline.last_panorama(c).clone();
          view.setTo(cv::Scalar(0, 0, 255), pipeline.last_mask(c));
          const std::string path = *debug_dir + "/" + fp.name + (c == 0 ? "_cam1.png" : "_cam3.png");
          if (!cv::imwrite(path, view)) std::cerr << prog << ": frame " << fp.name << ": cannot write " << path << "\n";
        }
      }
      perception::write_frame_json(out, fp.name, r);
      out << "\n";
      out.flush();
      log.add(r.times);
      ++done;
    }
    std::cerr << prog << ": " << done << " frame pairs written to " << *cli.value("out") << ", " << skipped
              << " skipped (times: " << plan.times_source << ")\n";
    log.print(std::cerr);
    return done > 0 ? 0 : 1;
  } catch (const cli::UsageError& e) {
    return usage_error(prog, e.what());
  } catch (const config::ConfigError& e) {
    std::cerr << prog << ": config error: " << e.what() << "\n";
    return 2;
  } catch (const geometry::RigError& e) {
    std::cerr << prog << ": calibration error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << prog << ": " << e.what() << "\n";
    return 2;
  }
}

int cmd_eval(int argc, char** argv) { return eval_scenarios(argc, argv); }

}  // namespace panohead::vision
