#pragma once
// Object tracks across frames: stable ids for attention, angular speed (the "motion" of SPEC §3.6),
// and memory of movers that stopped (they become static objects, which attention ignores).
// Angles and depth are those of docs/frames.md (seen from F2, rig frame).
#include <cstdint>
#include <span>
#include <vector>

namespace panohead::perception {

struct Observation {
  double azimuth_rad = 0.0, elevation_rad = 0.0, depth_m = 0.0, sigma_depth_m = 0.0;
  double motion_score = 0.0;  // segmentation's normalised residual (dimensionless)
};

struct Track {
  int id = 0;
  double azimuth_rad = 0.0, elevation_rad = 0.0, depth_m = 0.0, sigma_depth_m = 0.0;
  double az_rate_rad_s = 0.0, el_rate_rad_s = 0.0;  // filtered angular velocity
  double speed_rad_s = 0.0;                         // |angular velocity| (great-circle)
  std::int64_t last_seen_ns = 0, first_seen_ns = 0;
  int hits = 0;
  bool seen_now = false;  // observed in the latest frame
  bool moving = false;    // seen within coast_s
  int observation = -1;   // index of this frame's observation, or −1
};

struct TrackerConfig {
  double gate_rad = 0.26;        // association gate around the predicted direction (15°)
  double depth_gate_rel = 0.5;   // and |Δdepth| ≤ this × depth
  double velocity_alpha = 0.5;   // low-pass of the angular velocity estimate, (0, 1]
  double coast_s = 0.2;          // a mover missed for less than this is still "moving"
  double static_keep_s = 10.0;   // a stopped object is remembered (as static) this long
};

class Tracker {
 public:
  explicit Tracker(TrackerConfig config = {}) : config_(config) {}
  // Associates this frame's observations (greedy, nearest predicted direction first) and returns the
  // live tracks. Time is passed in (the image's stamp).
  const std::vector<Track>& update(std::span<const Observation> observations, std::int64_t stamp_ns);
  const std::vector<Track>& tracks() const { return tracks_; }

 private:
  TrackerConfig config_;
  std::vector<Track> tracks_;
  int next_id_ = 1;
};

}  // namespace panohead::perception
