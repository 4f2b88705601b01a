#pragma once
// Object tracks across frames: stable ids for attention, angular speed (the "motion" of SPEC §3.6),
// and memory of movers that stopped (they become static objects, which attention ignores).
// A track stops being a mover when it is missed for longer than coast_s, or when it is still seen
// (segmentation keeps flagging an object that stopped until its background adapts) but has not
// moved over the last stop_window_s: every observation in that window within stop_angle of the
// current direction and stop_depth_rel of the current depth, in a world-fixed frame (base) when given.
// Angles and depth are those of docs/frames.md (seen from F2, rig frame).
#include <cstdint>
#include <deque>
#include <limits>
#include <span>
#include <vector>

namespace panohead::perception {

struct Observation {
  double azimuth_rad = 0.0, elevation_rad = 0.0, depth_m = 0.0, sigma_depth_m = 0.0;
  double motion_score = 0.0;  // segmentation's normalised residual (dimensionless)
  // The same point in a frame fixed to the world (the neck base, when the head pose is known), for
  // the stop rule: rig angles change when the head turns toward a stopped object. NaN: use the above.
  double world_azimuth_rad = std::numeric_limits<double>::quiet_NaN();
  double world_elevation_rad = std::numeric_limits<double>::quiet_NaN();
  double world_range_m = std::numeric_limits<double>::quiet_NaN();
};

struct TrackSample {  // world-fixed direction and range (or rig, when unknown) of one observation
  std::int64_t stamp_ns = 0;
  double azimuth_rad = 0.0, elevation_rad = 0.0, depth_m = 0.0;
};

struct Track {
  int id = 0;
  double azimuth_rad = 0.0, elevation_rad = 0.0, depth_m = 0.0, sigma_depth_m = 0.0;
  double az_rate_rad_s = 0.0, el_rate_rad_s = 0.0;  // filtered angular velocity
  double speed_rad_s = 0.0;                         // |angular velocity| (great-circle)
  std::int64_t last_seen_ns = 0, first_seen_ns = 0;
  int hits = 0;
  bool seen_now = false;  // observed in the latest frame
  bool moving = false;    // a mover: seen within coast_s and not stopped
  bool stopped = false;   // seen, but without displacement over stop_window_s
  int observation = -1;   // index of this frame's observation, or −1
  std::deque<TrackSample> recent;  // observations within stop_window_s (newest last)
};

struct TrackerConfig {
  double gate_rad = 0.26;        // association gate around the predicted direction (15°)
  double depth_gate_rel = 0.5;   // and |Δdepth| ≤ this × depth
  double velocity_alpha = 0.5;   // low-pass of the angular velocity estimate, (0, 1]
  double coast_s = 0.2;          // a mover missed for less than this is still "moving"
  double static_keep_s = 10.0;   // a stopped object is remembered (as static) this long
  double max_speed_rad_s = 3.0;  // gate of a track without a velocity yet: max(gate, this × Δt)
  double stop_window_s = 0.5;    // no displacement over this long → stopped (0 disables)
  double stop_angle_rad = 0.0044;  // (0.25°) displacement below this is none (a waving arm moves its region more)
  double stop_depth_rel = 0.05;  // and depth change below this × depth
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
