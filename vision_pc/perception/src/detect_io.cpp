#include "panohead/perception/detect_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <stdexcept>

namespace panohead::perception {
namespace fs = std::filesystem;

namespace {
std::map<std::string, std::string> list_pngs(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(dir + ": not a directory");
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".png") out[e.path().stem().string()] = e.path().string();
  }
  if (ec) throw std::runtime_error(dir + ": " + ec.message());
  return out;
}

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string_view::npos ? std::string_view() : s.substr(b, e - b + 1);
}
}  // namespace

TimesLine parse_times_line(std::string_view line) {
  TimesLine r;
  const std::string_view text = trim(line);
  if (text.empty()) {
    r.kind = TimesLine::Kind::kBlank;
    return r;
  }
  if (text == "frame,stamp_s") {
    r.kind = TimesLine::Kind::kHeader;
    return r;
  }
  const auto comma = text.find(',');
  if (comma == std::string_view::npos) {
    r.error = "expected 'frame,stamp_s'";
    return r;
  }
  std::string name(trim(text.substr(0, comma)));
  const std::string stamp(trim(text.substr(comma + 1)));
  if (name.empty()) {
    r.error = "empty frame name";
    return r;
  }
  // strtod, as std::stod did in both callers before; the whole field must be the number.
  char* end = nullptr;
  const double s = stamp.empty() ? NAN : std::strtod(stamp.c_str(), &end);
  if (stamp.empty() || end != stamp.c_str() + stamp.size() || !std::isfinite(s)) {
    r.error = "stamp '" + stamp + "' is not a number";
    return r;
  }
  if (s < 0.0) {
    r.error = "stamp '" + stamp + "' is negative";
    return r;
  }
  if (s * 1e9 >= 9.2e18) {  // beyond std::int64_t nanoseconds (≈ 292 years)
    r.error = "stamp '" + stamp + "' is out of range";
    return r;
  }
  if (fs::path(name).extension() == ".png") name = fs::path(name).stem().string();
  r.kind = TimesLine::Kind::kEntry;
  r.name = std::move(name);
  r.stamp_ns = static_cast<std::int64_t>(std::llround(s * 1e9));
  return r;
}

std::map<std::string, std::int64_t> read_times_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line) || parse_times_line(line).kind != TimesLine::Kind::kHeader)
    throw std::runtime_error(path + ": line 1: expected header 'frame,stamp_s'");
  std::map<std::string, std::int64_t> out;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    const TimesLine t = parse_times_line(line);
    if (t.kind == TimesLine::Kind::kBlank) continue;
    if (t.kind != TimesLine::Kind::kEntry)
      throw std::runtime_error(path + ": line " + std::to_string(n) + ": " +
                               (t.kind == TimesLine::Kind::kHeader ? std::string("header repeated") : t.error));
    out[t.name] = t.stamp_ns;
  }
  return out;
}

SequencePlan plan_sequence(const std::string& dir1, const std::string& dir3, double default_fps) {
  const auto a = list_pngs(dir1), b = list_pngs(dir3);
  SequencePlan plan;
  std::optional<std::map<std::string, std::int64_t>> times;
  for (const fs::path& cand : {fs::path(dir1) / "times.csv", fs::path(dir3) / "times.csv",
                               fs::path(dir1).lexically_normal().parent_path() / "times.csv"}) {
    std::error_code ec;
    if (fs::is_regular_file(cand, ec)) {
      times = read_times_csv(cand.string());
      plan.times_source = cand.string();
      break;
    }
  }
  if (!times) plan.times_source = "default " + std::to_string(default_fps) + " fps";
  std::int64_t index = 0;
  for (const auto& [name, p1] : a) {
    const auto it = b.find(name);
    if (it == b.end()) {
      plan.problems.push_back("frame " + name + ": only in " + dir1 + ", skipped");
      continue;
    }
    FramePair fp{name, p1, it->second, 0};
    if (times) {
      const auto t = times->find(name);
      if (t == times->end()) {
        plan.problems.push_back("frame " + name + ": not in " + plan.times_source + ", skipped");
        continue;
      }
      fp.stamp_ns = t->second;
    } else {
      fp.stamp_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(index) / default_fps * 1e9));
    }
    ++index;
    plan.pairs.push_back(fp);
  }
  for (const auto& [name, p3] : b)
    if (!a.count(name)) plan.problems.push_back("frame " + name + ": only in " + dir3 + ", skipped");
  std::sort(plan.pairs.begin(), plan.pairs.end(), [](const FramePair& x, const FramePair& y) { return x.stamp_ns < y.stamp_ns; });
  return plan;
}

namespace {
void json_string(std::ostream& out, const std::string& s) {
  out << '"';
  for (const char c : s) {
    if (c == '"' || c == '\\') out << '\\' << c;
    else if (static_cast<unsigned char>(c) < 0x20) out << "\\u" << std::hex << std::setw(4) << std::setfill('0') << int(c) << std::dec;
    else out << c;
  }
  out << '"';
}
}  // namespace

void write_frame_json(std::ostream& out, const std::string& frame, const FrameResult& r) {
  std::ostringstream o;
  o << std::setprecision(9);
  o << "{\"frame\": ";
  json_string(o, frame);
  o << ", \"objects\": [";
  bool first = true;
  for (const auto& t : r.tracks) {
    if (!first) o << ", ";
    first = false;
    o << "{\"id\": " << t.id << ", \"azimuth_rad\": " << t.azimuth_rad << ", \"elevation_rad\": " << t.elevation_rad
      << ", \"depth_m\": " << t.depth_m << ", \"sigma_depth_m\": " << t.sigma_depth_m
      << ", \"moving\": " << (t.seen_now && !t.stopped ? "true" : "false") << ", \"motion\": " << t.speed_rad_s << "}";
  }
  o << "], \"target\": ";
  if (r.target) o << *r.target;
  else o << "null";
  o << "}";
  out << o.str();
}

}  // namespace panohead::perception
