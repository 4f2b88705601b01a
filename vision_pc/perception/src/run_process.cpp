#include "run_process.hpp"

#include <iostream>

#include "panohead/cli.hpp"
#include "panohead/config.hpp"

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
  c.pair_tolerance_ms = src.number("pair_tolerance_ms", 0.0, 1000.0, c.pair_tolerance_ms);
  c.fps = src.number("fps", 0.1, 120.0, c.fps);
  const auto dds = root.section("dds");
  c.domain_id = static_cast<int>(dds.integer("domain_id", 0, 232, c.domain_id));
  c.reply_timeout_ms = dds.number("reply_timeout_ms", 10.0, 60000.0, c.reply_timeout_ms);
  c.joint_state_max_age_ms = dds.number("joint_state_max_age_ms", 1.0, 10000.0, c.joint_state_max_age_ms);
  c.reconnect_period_ms = dds.number("reconnect_period_ms", 10.0, 60000.0, c.reconnect_period_ms);
  c.home_on_start = dds.boolean("home_on_start", c.home_on_start);
  c.k_disparity_near_rad = dds.number("disparity_near_rad", 0.001, 3.14, c.k_disparity_near_rad);
  const auto rec = root.section("recording");
  c.record_jsonl = rec.text("detections_jsonl", c.record_jsonl);
  c.record_video = rec.text("annotated_video", c.record_video);
  c.max_runtime_s = root.number("max_runtime_s", 0.0, 1e7, c.max_runtime_s);
  reader.finish();
  return c;
}

int run_process(int argc, char** argv) {
  cli::Parser cli("vision_pc run", "The vision process: cameras in, gaze targets out over DDS.");
  cli.option("config", "FILE", "YAML configuration (SPEC §7)", "config/vision_pc.yaml");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      cli.print_help(std::cout);
      return 0;
    }
    if (cli.version_requested()) {
      cli::print_version(std::cout, "vision_pc");
      return 0;
    }
    const auto cfg = read_vision_config(*cli.value("config"));
    std::cout << "vision_pc: config " << *cli.value("config") << " ok (calib " << cfg.calib_file << ", DDS domain "
              << cfg.domain_id << ")\n";
    return 0;
  } catch (const cli::UsageError& e) {
    std::cerr << "vision_pc: " << e.what() << "\n";
    return 2;
  } catch (const config::ConfigError& e) {
    std::cerr << "vision_pc: config error: " << e.what() << "\n";
    return 2;
  }
}

int eval_scenarios(int, char**) {
  std::cerr << "vision_pc eval: use python -m hil.eval (hil/eval/README.md)\n";
  return 2;
}

}  // namespace panohead::vision
