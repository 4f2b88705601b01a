#include <iostream>

#include "commands.hpp"

namespace panohead::vision {
namespace {
int not_built(const char* name) {
  std::cerr << "vision_pc " << name << ": not implemented in this build (issue #6)\n";
  return 2;
}
}  // namespace
int cmd_geometry(int, char**) { return not_built("geometry"); }
int cmd_mirror_design(int, char**) { return not_built("mirror-design"); }
int cmd_calibrate(int, char**) { return not_built("calibrate"); }
}  // namespace panohead::vision
