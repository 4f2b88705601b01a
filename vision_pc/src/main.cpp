// vision_pc: the vision process (SPEC §2-§3) and its offline tools.
#include <iostream>

#include "panohead/cli.hpp"
#include "panohead/config.hpp"

namespace {

struct VisionConfig {
  std::string calib_file;
  int domain_id = 0;
};

VisionConfig load_config(const std::string& path) {
  auto reader = panohead::config::Reader::from_file(path);
  auto root = reader.root();
  VisionConfig c;
  c.calib_file = root.text("calib_file", std::string("calib/default_rig.yaml"));
  c.domain_id = static_cast<int>(root.section("dds").integer("domain_id", 0, 232, 0));
  reader.finish();
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  panohead::cli::Parser cli("vision_pc", "panohead vision: omni capture, unwarping, motion segmentation, stereo depth, attention, gaze client.");
  cli.option("config", "FILE", "YAML configuration (SPEC §7)", "config/vision_pc.yaml");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      cli.print_help(std::cout);
      return 0;
    }
    if (cli.version_requested()) {
      panohead::cli::print_version(std::cout, "vision_pc");
      return 0;
    }
    const VisionConfig cfg = load_config(*cli.value("config"));
    std::cout << "vision_pc: config " << *cli.value("config") << " ok (calib " << cfg.calib_file << ", DDS domain " << cfg.domain_id << ")\n";
    return 0;
  } catch (const panohead::cli::UsageError& e) {
    std::cerr << "vision_pc: " << e.what() << "\n";
    return 2;
  } catch (const panohead::config::ConfigError& e) {
    std::cerr << "vision_pc: config error: " << e.what() << "\n";
    return 2;
  }
}
