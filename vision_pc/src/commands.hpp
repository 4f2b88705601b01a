#pragma once
// vision_pc subcommands. Each is implemented by the library that owns it:
//   geometry, mirror-design, calibrate  → vision_pc/geometry   (issue #6)
//   run, detect, eval                   → vision_pc/perception (issue #8)
// Each takes the arguments after the subcommand name (argv[0] is the subcommand) and returns the
// process exit code; errors are reported on stderr, never as a crash.
namespace panohead::vision {
int cmd_geometry(int argc, char** argv);
int cmd_mirror_design(int argc, char** argv);
int cmd_calibrate(int argc, char** argv);
int cmd_run(int argc, char** argv);
int cmd_detect(int argc, char** argv);
int cmd_eval(int argc, char** argv);
}  // namespace panohead::vision
