// vision_pc: the vision process (SPEC §2-§3) and its offline tools, as subcommands.
#include <cstring>
#include <iostream>

#include "commands.hpp"
#include "panohead/cli.hpp"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* help;
};

constexpr Command kCommands[] = {
    {"run", panohead::vision::cmd_run, "the vision process: cameras in, gaze targets out over DDS (default)"},
    {"detect", panohead::vision::cmd_detect, "run the perception pipeline offline on two PNG sequences"},
    {"eval", panohead::vision::cmd_eval, "evaluate perception on rendered scenarios against ground truth"},
    {"geometry", panohead::vision::cmd_geometry, "project / triangulate points with a rig calibration"},
    {"mirror-design", panohead::vision::cmd_mirror_design, "design a hyperbolic mirror for a camera"},
    {"calibrate", panohead::vision::cmd_calibrate, "calibrate a camera from checkerboard images (cv::omnidir)"},
};

void print_help() {
  std::cout << "usage: vision_pc [COMMAND] [options]\n\n"
               "panohead vision: omni capture, unwarping, motion segmentation, stereo depth, attention, gaze client.\n\n"
               "commands:\n";
  for (const auto& c : kCommands) std::cout << "  " << c.name << std::string(16 - std::strlen(c.name), ' ') << c.help << "\n";
  std::cout << "\noptions:\n"
               "  --config FILE   the vision process's YAML configuration (as 'run --config')\n"
               "  --help          show this help and exit\n"
               "  --version       show the version and exit\n"
               "\n'vision_pc COMMAND --help' shows a command's options; without a command, 'run' is used.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    print_help();
    return 0;
  }
  if (argc >= 2 && std::strcmp(argv[1], "--version") == 0) {
    panohead::cli::print_version(std::cout, "vision_pc");
    return 0;
  }
  if (argc >= 2 && argv[1][0] != '-') {
    for (const auto& c : kCommands) {
      if (std::strcmp(argv[1], c.name) == 0) return c.run(argc - 1, argv + 1);
    }
    std::cerr << "vision_pc: unknown command '" << argv[1] << "' (see vision_pc --help)\n";
    return 2;
  }
  // No subcommand: the vision process itself, with all arguments.
  char run_name[] = "run";
  argv[0] = run_name;
  return panohead::vision::cmd_run(argc, argv);
}
