#pragma once
// Head pose and the image motion of the static world it causes (docs/frames.md).
//
// R_BH(yaw, pitch, roll) = Rz(yaw) · Ry(−pitch) · Rx(roll) rotates head-frame vectors into the base frame;
// the rig sits on the head with p_H = R_HR · p_rig + t_HR. A static world direction seen in the rig frame
// at two times is related by d_prev = R_rel · d_cur with
//   R_rel = R_HRᵀ · R_BH(prev)ᵀ · R_BH(cur) · R_HR.
// The viewpoints also translate (they are not on the neck pivot); that parallax is depth dependent and
// is left to the robust residual-motion fit (perception.md explains why that is small).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace panohead::perception {

struct JointSample {
  std::int64_t stamp_ns = 0;
  double yaw_rad = 0.0, pitch_rad = 0.0, roll_rad = 0.0;
};

Eigen::Matrix3d head_rotation(const JointSample& joints);  // R_BH
Eigen::Matrix3d relative_rig_rotation(const JointSample& prev, const JointSample& cur, const Eigen::Matrix3d& r_hr);

// Joint-state history: interpolated at a frame time. Samples must be added in time order.
class JointTrack {
 public:
  // max_age_ns: a query further than this from the nearest sample gets nothing (SPEC §7).
  explicit JointTrack(std::int64_t max_age_ns = 200'000'000) : max_age_ns_(max_age_ns) {}
  // Loads `stamp_s,yaw_rad,pitch_rad,roll_rad` (header required, extra columns ignored).
  // Throws std::runtime_error naming file and line on malformed content.
  static JointTrack from_csv(const std::string& path, std::int64_t max_age_ns = 200'000'000);
  // Appends a sample; returns false (and ignores it) when it is older than the last one or not finite.
  bool add(const JointSample& s);
  std::optional<JointSample> at(std::int64_t stamp_ns) const;
  bool empty() const { return samples_.empty(); }
  std::size_t size() const { return samples_.size(); }
  // Drops samples older than stamp_ns − keep_ns (the live process keeps a bounded history).
  void trim_before(std::int64_t stamp_ns);

 private:
  std::int64_t max_age_ns_;
  std::vector<JointSample> samples_;
};

}  // namespace panohead::perception
