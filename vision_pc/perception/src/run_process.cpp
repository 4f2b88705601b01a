#include "run_process.hpp"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <vector>

#include "panohead/cli.hpp"
#include "panohead/config.hpp"
#include "panohead/geometry/rig.hpp"
#include "panohead/perception/detect_io.hpp"
#include "panohead/perception/process_memory.hpp"
#include "panohead/perception/sources.hpp"
#include "panohead/vision/neck_client.hpp"
#include "panohead/vision/target_gaze.hpp"

namespace panohead::vision {

VisionConfig read_vision_config(const std::string& path) {
  auto reader = config::Reader::from_file(path);
  const auto root = reader.root();
  VisionConfig c;
  c.calib_file = root.text("calib_file", c.calib_file);
  c.pipeline = perception::read_pipeline_config(root);
  const auto src = root.section("sources");
  c.cam1 = src.text("cam1", c.cam1);
  c.cam3 = src.text("cam3", c.cam3);
  c.spool = src.text("spool", c.spool);
  c.stamps = src.text("stamps", c.stamps, {"source", "arrival"});
  c.drop_late = src.boolean("drop_late", c.drop_late);
  c.spool_poll_ms = src.number("spool_poll_ms", 1.0, 1000.0, c.spool_poll_ms);
  c.pair_tolerance_ms = src.number("pair_tolerance_ms", 0.0, 1000.0, c.pair_tolerance_ms);
  c.pair_max_wait_ms = src.number("pair_max_wait_ms", 0.0, 10000.0, c.pair_max_wait_ms);
  c.fps = src.number("fps", 0.1, 120.0, c.fps);
  const auto dds = root.section("dds");
  c.domain_id = static_cast<int>(dds.integer("domain_id", 0, 232, c.domain_id));
  c.qos_file = dds.text("qos_file", c.qos_file);
  c.reply_timeout_ms = dds.number("reply_timeout_ms", 10.0, 60000.0, c.reply_timeout_ms);
  c.joint_state_max_age_ms = dds.number("joint_state_max_age_ms", 1.0, 10000.0, c.joint_state_max_age_ms);
  c.reconnect_period_ms = dds.number("reconnect_period_ms", 10.0, 60000.0, c.reconnect_period_ms);
  c.retry_max_ms = dds.number("retry_max_ms", 10.0, 600000.0, c.retry_max_ms);
  if (c.retry_max_ms < c.reconnect_period_ms) dds.fail("retry_max_ms", "must be >= reconnect_period_ms");
  c.server_lost_ms = dds.number("server_lost_ms", 100.0, 60000.0, c.server_lost_ms);
  c.enable_on_start = dds.boolean("enable_on_start", c.enable_on_start);
  c.home_on_start = dds.boolean("home_on_start", c.home_on_start);
  c.auto_reset_fault = dds.boolean("auto_reset_fault", c.auto_reset_fault);
  const auto rec = root.section("recording");
  c.record_jsonl = rec.text("detections_jsonl", c.record_jsonl);
  c.record_video = rec.text("annotated_video", c.record_video);
  c.max_runtime_s = root.number("max_runtime_s", 0.0, 1e7, c.max_runtime_s);
  reader.finish();
  return c;
}

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void log_line(const std::string& msg) { std::cerr << "vision_pc: " << msg << std::endl; }

struct Timings {
  std::vector<double> read_ms, pipeline_ms, segment_ms, match_ms;
  static double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  }
  std::string summary() const {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(1);
    o << "median ms per frame pair over " << read_ms.size() << ": decode " << median(read_ms) << ", pipeline "
      << median(pipeline_ms) << " (segmentation wall " << median(segment_ms) << ", matching+tracking+attention "
      << median(match_ms) << ")";
    return o.str();
  }
};

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o.precision(12);  // sub-nanoradian: the recording can be compared with what the neck received
  o << v;
  return o.str();
}

struct RunOptions {
  std::string config_path, record;
  std::int64_t max_frames = 0;
};

int run_loop(const VisionConfig& cfg, const RunOptions& opt) {
  const geometry::Rig rig = geometry::load_rig(cfg.calib_file);
  perception::SourcesConfig scfg;
  scfg.cam1 = cfg.cam1;
  scfg.cam3 = cfg.cam3;
  scfg.spool = cfg.spool;
  scfg.drop_late = cfg.drop_late;
  scfg.spool_poll_ns = std::llround(cfg.spool_poll_ms * 1e6);
  scfg.pair_tolerance_ns = std::llround(cfg.pair_tolerance_ms * 1e6);
  scfg.pair_max_wait_ns = std::llround(cfg.pair_max_wait_ms * 1e6);
  scfg.fps = cfg.fps;
  std::unique_ptr<perception::FrameSource> source;
  try {
    source = perception::open_frame_source(scfg, log_line, monotonic_ns);
  } catch (const perception::SourceError& e) {
    log_line(e.what());
    return 2;
  }
  std::ofstream record;
  const std::string record_path = opt.record.empty() ? cfg.record_jsonl : opt.record;
  if (!record_path.empty()) {
    record.open(record_path, std::ios::trunc);
    if (!record) {
      log_line("cannot write the recording " + record_path);
      return 2;
    }
  }

  NeckClientConfig ncfg;
  ncfg.domain_id = static_cast<std::uint32_t>(cfg.domain_id);
  ncfg.qos_file = cfg.qos_file;
  ncfg.reply_timeout_ns = std::llround(cfg.reply_timeout_ms * 1e6);
  ncfg.retry_initial_ns = std::llround(cfg.reconnect_period_ms * 1e6);
  ncfg.retry_max_ns = std::llround(cfg.retry_max_ms * 1e6);
  ncfg.joint_state_max_age_ns = std::llround(cfg.joint_state_max_age_ms * 1e6);
  ncfg.server_lost_ns = std::llround(cfg.server_lost_ms * 1e6);
  ncfg.enable_on_start = cfg.enable_on_start;
  ncfg.home_on_start = cfg.home_on_start;
  ncfg.auto_reset_fault = cfg.auto_reset_fault;
  NeckClient client(ncfg, log_line, monotonic_ns);
  log_line("DDS client " + client.client_id_text() + " on domain " + std::to_string(cfg.domain_id) + ", waiting for the neck controller");

  perception::retain_freed_memory();  // no page faults of the per-frame temporaries (process_memory.hpp)
  perception::Pipeline pipeline(rig, cfg.pipeline);
  TargetGaze target_gaze;
  cv::VideoWriter video;
  bool video_on = !cfg.record_video.empty();
  Timings timings;
  std::int64_t frames = 0, sent = 0, no_pose = 0;
  const std::int64_t start_ns = monotonic_ns();
  const std::int64_t poll_ns = std::llround(cfg.spool_poll_ms * 1e6);
  std::string stop_reason = "signal";
  for (;;) {
    if (g_stop) break;
    const std::int64_t now = monotonic_ns();
    if (cfg.max_runtime_s > 0 && now - start_ns >= std::llround(cfg.max_runtime_s * 1e9)) {
      stop_reason = "max_runtime_s";
      break;
    }
    if (opt.max_frames > 0 && frames + source->counts().skipped_pairs >= opt.max_frames) {
      stop_reason = "--max-frames";
      break;
    }
    if (source->ended()) {
      stop_reason = source->end_reason();
      break;
    }
    // DDS first (never blocks longer than the source lets it), then the next frame pair if due.
    client.poll(std::clamp<std::int64_t>(source->wait_hint_ns(), 0, poll_ns));
    std::optional<perception::SourceFrame> got = source->next();
    if (!got) continue;
    perception::SourceFrame& fp = *got;
    const cv::Mat& img1 = fp.img1;
    const cv::Mat& img3 = fp.img3;
    const double read_ms = fp.read_ms;
    const std::int64_t arrival_ns = fp.arrival_ns;
    const std::int64_t stamp_ns = cfg.stamps == "arrival" ? arrival_ns : fp.stamp_ns;
    const std::optional<perception::JointSample> pose = client.pose_at(stamp_ns);
    perception::FrameResult r;
    try {
      r = pipeline.process(img1, img3, stamp_ns, pose);
    } catch (const std::invalid_argument& e) {
      log_line("frame " + fp.name + ": " + e.what() + ", skipped");
      source->note_corrupt_pair();
      continue;
    }
    ++frames;
    timings.read_ms.push_back(read_ms);
    timings.pipeline_ms.push_back(r.times.total_ms);
    timings.segment_ms.push_back(r.times.segment_wall_ms);
    timings.match_ms.push_back(r.times.match_ms + r.times.track_ms);
    // Without a fresh head pose the camera angles cannot be put in the base frame: send nothing
    // (the neck's stream deadline then holds it), never a guess.
    std::optional<GazeOut> gaze;
    bool wrote = false;
    if (pose) {
      gaze = target_gaze.update(rig, r, *pose, stamp_ns);
      wrote = client.stream_gaze(gaze);
      sent += wrote ? 1 : 0;
    } else {
      ++no_pose;
      if (client.state() == LinkState::streaming) log_line("frame " + fp.name + ": no joint state within joint_state_max_age_ms of the image time; nothing sent");
    }
    if (record.is_open()) {
      std::ostringstream obj;
      perception::write_frame_json(obj, fp.name, r);
      std::string line = obj.str();
      line.pop_back();  // reopen the object to append the process's fields
      std::ostringstream o;
      o << line << ", \"stamp_ns\": " << stamp_ns << ", \"pose\": ";
      if (pose) o << "{\"yaw_rad\": " << json_number(pose->yaw_rad) << ", \"pitch_rad\": " << json_number(pose->pitch_rad) << ", \"roll_rad\": " << json_number(pose->roll_rad) << "}";
      else o << "null";
      o << ", \"gaze\": ";
      if (gaze) o << "{\"azimuth_rad\": " << json_number(gaze->azimuth_rad) << ", \"elevation_rad\": " << json_number(gaze->elevation_rad) << ", \"disparity_rad\": " << json_number(gaze->disparity_rad) << ", \"confidence\": " << json_number(gaze->confidence) << ", \"target_id\": " << gaze->target_id << "}";
      else o << "null";
      const perception::SourceCounts& sc = source->counts();
      o << ", \"source\": {\"stamp1_ns\": " << fp.stamp1_ns << ", \"stamp3_ns\": " << fp.stamp3_ns << ", \"dropped\": " << sc.dropped
        << ", \"late\": " << sc.late << ", \"duplicate\": " << sc.duplicate << ", \"mismatched\": " << sc.mismatched << ", \"corrupt\": " << sc.corrupt << "}";
      o << ", \"sent\": " << (wrote ? "true" : "false") << ", \"link\": \"" << to_string(client.state()) << "\", \"times_ms\": {\"decode\": " << json_number(read_ms)
        << ", \"pipeline\": " << json_number(r.times.total_ms) << ", \"segmentation\": " << json_number(r.times.segment_wall_ms) << ", \"matching\": " << json_number(r.times.match_ms + r.times.track_ms) << "}}\n";
      record << o.str();
      record.flush();
    }
    if (video_on) {
      cv::Mat view = pipeline.last_panorama(0).clone();
      view.setTo(cv::Scalar(0, 0, 255), pipeline.last_mask(0));
      if (!video.isOpened() && !video.open(cfg.record_video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), cfg.fps, view.size())) {
        log_line("cannot write the annotated video " + cfg.record_video + "; video recording off");
        video_on = false;
      } else {
        cv::putText(view, fp.name + (gaze ? " target " + std::to_string(gaze->target_id) : " no target"), {4, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 255, 0});
        video.write(view);
      }
    }
    if (frames % 10 == 0) log_line(timings.summary());
  }
  const perception::SourceCounts& sc = source->counts();
  log_line("stopped (" + stop_reason + "): " + std::to_string(frames) + " frames processed, " + std::to_string(sc.skipped_pairs) + " pairs skipped, " +
           std::to_string(no_pose) + " without a head pose, " + std::to_string(sent) + " gaze samples sent; " + timings.summary());
  log_line("sources: skipped camera frames: " + std::to_string(sc.dropped) + " dropped, " + std::to_string(sc.late) + " late, " +
           std::to_string(sc.duplicate) + " duplicate, " + std::to_string(sc.mismatched) + " mismatched, " + std::to_string(sc.corrupt) + " corrupt");
  const ClientCounters c = client.counters();
  log_line("DDS: " + std::to_string(c.control_taken) + " control takes, " + std::to_string(c.requests) + " requests, " +
           std::to_string(c.timeouts) + " timeouts, " + std::to_string(c.busy) + " BUSY, " + std::to_string(c.joint_states) + " joint states received");
  return 0;
}

}  // namespace

int run_process(int argc, char** argv) {
  cli::Parser cli("vision_pc run", "The vision process: cameras in, gaze targets out over DDS.");
  cli.option("config", "FILE", "YAML configuration (config/vision_pc.yaml documents every key)", "config/vision_pc.yaml")
      .flag("check-config", "validate the configuration, print 'config ok' and exit")
      .option("spool", "DIR", "renderer output directory to follow (overrides sources.spool/cam1/cam3)")
      .option("record", "FILE.jsonl", "per-frame detections, target and sent gaze (overrides recording.detections_jsonl)")
      .option("dds-domain", "N", "DDS domain (overrides dds.domain_id)")
      .option("max-frames", "N", "stop after N frames (0 = no limit)", "0")
      .epilog("Stops on SIGINT/SIGTERM, after max_runtime_s, after --max-frames, or at the end of an image sequence;\n"
              "releases control of the neck on the way out.");
  try {
    cli.parse(argc, argv);
    if (cli.answer_help_or_version(std::cout)) return 0;
    const std::string path = *cli.value("config");
    VisionConfig cfg = read_vision_config(path);
    if (cli.value("dds-domain")) cfg.domain_id = static_cast<int>(cli.integer("dds-domain", 0, 232));
    if (auto s = cli.value("spool")) cfg.spool = *s;
    RunOptions opt;
    opt.config_path = path;
    opt.record = cli.value_or("record", "");
    opt.max_frames = static_cast<decltype(opt.max_frames)>(cli.integer("max-frames", 0, 1'000'000'000));
    if (cli.is_set("check-config")) {
      std::cout << "vision_pc: " << path << ": config ok (calib " << cfg.calib_file << ", DDS domain " << cfg.domain_id << ")" << std::endl;
      return 0;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    return run_loop(cfg, opt);
  } catch (const cli::UsageError& e) {
    std::cerr << "vision_pc run: " << e.what() << " (see vision_pc run --help)\n";
    return 2;
  } catch (const config::ConfigError& e) {
    std::cerr << "vision_pc: config error: " << e.what() << "\n";
    return 2;
  } catch (const geometry::RigError& e) {
    std::cerr << "vision_pc: calibration error: " << e.what() << "\n";
    return 2;
  } catch (const ClientError& e) {
    std::cerr << "vision_pc: DDS error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "vision_pc: " << e.what() << "\n";
    return 1;
  }
}

int eval_scenarios(int, char**) {
  std::cerr << "vision_pc eval: use python -m hil.eval (hil/eval/README.md)\n";
  return 2;
}

}  // namespace panohead::vision
