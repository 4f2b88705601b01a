#include "panohead/perception/ego_motion.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace panohead::perception {

Eigen::Matrix3d head_rotation(const JointSample& j) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(j.yaw_rad, Vector3d::UnitZ()) * AngleAxisd(-j.pitch_rad, Vector3d::UnitY()) *
          AngleAxisd(j.roll_rad, Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d relative_rig_rotation(const JointSample& prev, const JointSample& cur, const Eigen::Matrix3d& r_hr) {
  return r_hr.transpose() * head_rotation(prev).transpose() * head_rotation(cur) * r_hr;
}

namespace {
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
  }
  return out;
}

double parse_number(const std::string& text, const std::string& where) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    throw std::runtime_error(where + ": '" + text + "' is not a number");
  }
  if (used != text.size() || !std::isfinite(v)) throw std::runtime_error(where + ": '" + text + "' is not a finite number");
  return v;
}
}  // namespace

JointTrack JointTrack::from_csv(const std::string& path, std::int64_t max_age_ns) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open joint-state file");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty joint-state file");
  const auto header = split_csv(line);
  const char* names[] = {"stamp_s", "yaw_rad", "pitch_rad", "roll_rad"};
  int col[4];
  for (int k = 0; k < 4; ++k) {
    const auto it = std::find(header.begin(), header.end(), names[k]);
    if (it == header.end()) throw std::runtime_error(path + ": line 1: missing column '" + names[k] + "'");
    col[k] = static_cast<int>(it - header.begin());
  }
  JointTrack track(max_age_ns);
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split_csv(line);
    const std::string where = path + ": line " + std::to_string(line_no);
    if (cells.size() < header.size()) throw std::runtime_error(where + ": expected " + std::to_string(header.size()) + " columns");
    JointSample s;
    s.stamp_ns = static_cast<std::int64_t>(std::llround(parse_number(cells[static_cast<std::size_t>(col[0])], where) * 1e9));
    s.yaw_rad = parse_number(cells[static_cast<std::size_t>(col[1])], where);
    s.pitch_rad = parse_number(cells[static_cast<std::size_t>(col[2])], where);
    s.roll_rad = parse_number(cells[static_cast<std::size_t>(col[3])], where);
    if (!track.add(s)) throw std::runtime_error(where + ": stamps must increase");
  }
  if (track.empty()) throw std::runtime_error(path + ": no joint-state samples");
  return track;
}

bool JointTrack::add(const JointSample& s) {
  if (!std::isfinite(s.yaw_rad) || !std::isfinite(s.pitch_rad) || !std::isfinite(s.roll_rad)) return false;
  if (!samples_.empty() && s.stamp_ns <= samples_.back().stamp_ns) return false;
  samples_.push_back(s);
  return true;
}

std::optional<JointSample> JointTrack::at(std::int64_t stamp_ns) const {
  if (samples_.empty()) return std::nullopt;
  auto it = std::lower_bound(samples_.begin(), samples_.end(), stamp_ns,
                             [](const JointSample& s, std::int64_t t) { return s.stamp_ns < t; });
  if (it == samples_.begin() || it == samples_.end()) {
    const JointSample& edge = it == samples_.end() ? samples_.back() : samples_.front();
    if (std::llabs(edge.stamp_ns - stamp_ns) > max_age_ns_) return std::nullopt;
    JointSample s = edge;
    s.stamp_ns = stamp_ns;
    return s;
  }
  const JointSample& b = *it;
  const JointSample& a = *(it - 1);
  // Interpolating across a gap wider than the age limit would invent a pose: refuse it.
  if (std::min(stamp_ns - a.stamp_ns, b.stamp_ns - stamp_ns) > max_age_ns_) return std::nullopt;
  const double f = static_cast<double>(stamp_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  JointSample s;
  s.stamp_ns = stamp_ns;
  s.yaw_rad = a.yaw_rad + f * (b.yaw_rad - a.yaw_rad);
  s.pitch_rad = a.pitch_rad + f * (b.pitch_rad - a.pitch_rad);
  s.roll_rad = a.roll_rad + f * (b.roll_rad - a.roll_rad);
  return s;
}

void JointTrack::trim_before(std::int64_t stamp_ns) {
  // Keep one sample before the cut so interpolation at the cut still works.
  auto it = std::lower_bound(samples_.begin(), samples_.end(), stamp_ns,
                             [](const JointSample& s, std::int64_t t) { return s.stamp_ns < t; });
  if (it != samples_.begin()) samples_.erase(samples_.begin(), it - 1);
}

}  // namespace panohead::perception
