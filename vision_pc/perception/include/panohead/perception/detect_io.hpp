#pragma once
// Offline input/output of `vision_pc detect` (issue #8 item 7): PNG sequence pairing, frame times,
// and the JSON-lines record of one frame pair.
#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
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

// One line of a `times.csv` (`frame,stamp_s`, docs/render.md), the one parser of read_times_csv and
// the spool source: the frame's name (file stem; a ".png" suffix is dropped) and its stamp, or why the
// line is not an entry. Fields are trimmed of spaces, tabs and a CR; the stamp must be the whole field,
// a finite number of seconds ≥ 0 (and within the int64 nanosecond range); the name must not be empty.
struct TimesLine {
  enum class Kind { kEntry, kHeader, kBlank, kBad } kind = Kind::kBad;
  std::string name;        // kEntry
  std::int64_t stamp_ns = 0;  // kEntry
  std::string error;       // kBad: why, e.g. "stamp '0.5s' is not a number"
};
TimesLine parse_times_line(std::string_view line);

// Reads `frame,stamp_s` into name → stamp_ns ("frame" may be the file stem or the file name). Blank
// lines are skipped; a missing header or any bad line throws std::runtime_error naming file and line.
std::map<std::string, std::int64_t> read_times_csv(const std::string& path);

// One JSON object (no newline): {"frame", "objects": [...], "target"} as in the CLI contract.
void write_frame_json(std::ostream& out, const std::string& frame, const FrameResult& result);

}  // namespace panohead::perception
