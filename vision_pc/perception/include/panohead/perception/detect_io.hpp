#pragma once
// Offline input/output of `vision_pc detect` (issue #8 item 7): PNG sequence pairing, frame times,
// and the JSON-lines record of one frame pair.
#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "panohead/perception/pipeline.hpp"

namespace panohead::perception {

struct FramePair {
  std::string name;  // file stem shared by both cameras (e.g. "000012")
  std::string path1, path3;
  std::int64_t stamp_ns = 0;
};

struct SequencePlan {
  std::vector<FramePair> pairs;       // sorted by name
  std::vector<std::string> problems;  // frames present in one camera only, unknown stamps, …
  std::string times_source;           // which times.csv was used, or "6 fps default"
};

// Pairs DIR1/*.png and DIR3/*.png by file name; frame times from `times.csv` (`frame,stamp_s`) in
// DIR1, DIR3 or their parent directory, else index / fps. Throws std::runtime_error when a
// directory cannot be read or a times.csv is malformed (naming file and line).
SequencePlan plan_sequence(const std::string& dir1, const std::string& dir3, double default_fps = 6.0);

// Reads `frame,stamp_s` into name → stamp_ns ("frame" may be the file stem or the file name).
std::map<std::string, std::int64_t> read_times_csv(const std::string& path);

// One JSON object (no newline): {"frame", "objects": [...], "target"} as in the CLI contract.
void write_frame_json(std::ostream& out, const std::string& frame, const FrameResult& result);

}  // namespace panohead::perception
