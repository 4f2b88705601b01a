#pragma once
// The vision process (`vision_pc run`) and its configuration file (config/vision_pc.yaml).
#include <string>

#include "panohead/perception/pipeline.hpp"

namespace panohead::vision {

struct VisionConfig {
  std::string calib_file = "calib/default_rig.yaml";
  perception::PipelineConfig pipeline;
  // sources
  std::string cam1 = "/dev/video0", cam3 = "/dev/video1";
  std::string spool;               // renderer output directory (docs/render.md); overrides cam1/cam3
  // cam1/cam3: two PNG directories, or VideoCapture sources (V4L2 index or /dev/videoN, video
  // files, GStreamer pipelines, URLs): perception/sources.hpp
  std::string stamps = "source";   // "source": the frames' own stamps; "arrival": CLOCK_MONOTONIC when read
  bool drop_late = false;          // spool: when several frames are pending, process only the newest
  double spool_poll_ms = 20.0;
  double pair_tolerance_ms = 40.0;  // VideoCapture sources: cam1/cam3 stamps further apart are not a pair
  double pair_max_wait_ms = 500.0;  // a frame waits at most this long (its stream's time) for its partner
  double fps = 6.0;
  // DDS client
  int domain_id = 0;
  std::string qos_file;
  double reply_timeout_ms = 1000.0;
  double joint_state_max_age_ms = 200.0;
  double reconnect_period_ms = 1000.0;
  double retry_max_ms = 5000.0;
  double server_lost_ms = 1000.0;
  bool enable_on_start = true;
  bool home_on_start = true;
  bool auto_reset_fault = false;
  // recording
  std::string record_jsonl;
  std::string record_video;
  double max_runtime_s = 0.0;  // 0 = until stopped (SIGINT/SIGTERM) or the sources end
};

// Reads and validates every key of vision_pc.yaml; throws config::ConfigError naming file, key, line.
VisionConfig read_vision_config(const std::string& path);

int run_process(int argc, char** argv);
int eval_scenarios(int argc, char** argv);

}  // namespace panohead::vision
