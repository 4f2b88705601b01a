#include <iostream>

#include "commands.hpp"
#include "panohead/cli.hpp"
#include "panohead/config.hpp"

namespace panohead::vision {
namespace {
int not_built(const char* name) {
  std::cerr << "vision_pc " << name << ": not implemented in this build (issue #8)\n";
  return 2;
}
}  // namespace

int cmd_run(int argc, char** argv) {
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
    auto reader = config::Reader::from_file(*cli.value("config"));
    auto root = reader.root();
    const std::string calib = root.text("calib_file", std::string("calib/default_rig.yaml"));
    const auto domain = root.section("dds").integer("domain_id", 0, 232, 0);
    reader.finish();
    std::cout << "vision_pc: config " << *cli.value("config") << " ok (calib " << calib << ", DDS domain " << domain << ")\n";
    return 0;
  } catch (const cli::UsageError& e) {
    std::cerr << "vision_pc: " << e.what() << "\n";
    return 2;
  } catch (const config::ConfigError& e) {
    std::cerr << "vision_pc: config error: " << e.what() << "\n";
    return 2;
  }
}

int cmd_detect(int, char**) { return not_built("detect"); }
int cmd_eval(int, char**) { return not_built("eval"); }
}  // namespace panohead::vision
