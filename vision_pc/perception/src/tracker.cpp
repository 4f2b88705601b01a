#include "panohead/perception/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace panohead::perception {
namespace {
TrackSample stop_sample(const Observation& o, std::int64_t stamp_ns) {
  if (std::isnan(o.world_azimuth_rad) || std::isnan(o.world_elevation_rad) || std::isnan(o.world_range_m))
    return {stamp_ns, o.azimuth_rad, o.elevation_rad, o.depth_m};
  return {stamp_ns, o.world_azimuth_rad, o.world_elevation_rad, o.world_range_m};
}
double angle_between(double a1, double e1, double a2, double e2) {
  // Great-circle angle (haversine: accurate for small angles).
  const double da = std::remainder(a2 - a1, 2 * std::numbers::pi), de = e2 - e1;
  const double h = std::sin(de / 2) * std::sin(de / 2) + std::cos(e1) * std::cos(e2) * std::sin(da / 2) * std::sin(da / 2);
  return 2 * std::asin(std::min(1.0, std::sqrt(h)));
}
}  // namespace

const std::vector<Track>& Tracker::update(std::span<const Observation> obs, std::int64_t stamp_ns) {
  struct Pair {
    double cost;
    std::size_t track, obs;
  };
  std::vector<Pair> pairs;
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    const Track& tr = tracks_[t];
    const double since = static_cast<double>(stamp_ns - tr.last_seen_ns) * 1e-9;
    const double pa = tr.azimuth_rad + tr.az_rate_rad_s * since, pe = tr.elevation_rad + tr.el_rate_rad_s * since;
    // Without a velocity yet (one observation) the prediction is the last direction: the gate must
    // hold what a fast mover can travel in the meantime (a kicked ball: ≈ 20° per frame at 6 fps).
    const double gate = tr.hits == 1 ? std::max(config_.gate_rad, config_.max_speed_rad_s * since) : config_.gate_rad;
    for (std::size_t o = 0; o < obs.size(); ++o) {
      const double ang = angle_between(pa, pe, obs[o].azimuth_rad, obs[o].elevation_rad);
      const bool depth_ok = std::fabs(obs[o].depth_m - tr.depth_m) <= config_.depth_gate_rel * std::max(tr.depth_m, 0.3);
      if (ang <= gate && depth_ok) pairs.push_back({ang, t, o});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.cost < b.cost; });
  std::vector<char> track_used(tracks_.size(), 0), obs_used(obs.size(), 0);
  for (auto& tr : tracks_) {
    tr.seen_now = false;
    tr.observation = -1;
  }
  for (const auto& p : pairs) {
    if (track_used[p.track] || obs_used[p.obs]) continue;
    track_used[p.track] = obs_used[p.obs] = 1;
    Track& tr = tracks_[p.track];
    const Observation& o = obs[p.obs];
    const double since = std::max(1e-3, static_cast<double>(stamp_ns - tr.last_seen_ns) * 1e-9);
    const double va = std::remainder(o.azimuth_rad - tr.azimuth_rad, 2 * std::numbers::pi) / since;
    const double ve = (o.elevation_rad - tr.elevation_rad) / since;
    const double k = config_.velocity_alpha;
    tr.az_rate_rad_s = tr.hits == 1 ? va : (1 - k) * tr.az_rate_rad_s + k * va;
    tr.el_rate_rad_s = tr.hits == 1 ? ve : (1 - k) * tr.el_rate_rad_s + k * ve;
    tr.speed_rad_s = std::hypot(tr.az_rate_rad_s * std::cos(o.elevation_rad), tr.el_rate_rad_s);
    tr.azimuth_rad = o.azimuth_rad;
    tr.elevation_rad = o.elevation_rad;
    tr.depth_m = o.depth_m;
    tr.sigma_depth_m = o.sigma_depth_m;
    tr.last_seen_ns = stamp_ns;
    tr.hits += 1;
    tr.seen_now = true;
    tr.observation = static_cast<int>(p.obs);
    tr.recent.push_back(stop_sample(o, stamp_ns));
  }
  for (std::size_t o = 0; o < obs.size(); ++o) {
    if (obs_used[o]) continue;
    Track tr;
    tr.id = next_id_++;
    tr.azimuth_rad = obs[o].azimuth_rad;
    tr.elevation_rad = obs[o].elevation_rad;
    tr.depth_m = obs[o].depth_m;
    tr.sigma_depth_m = obs[o].sigma_depth_m;
    tr.first_seen_ns = tr.last_seen_ns = stamp_ns;
    tr.hits = 1;
    tr.seen_now = true;
    tr.observation = static_cast<int>(o);
    tr.recent.push_back(stop_sample(obs[o], stamp_ns));
    tracks_.push_back(tr);
  }
  const auto keep_ns = static_cast<std::int64_t>(config_.static_keep_s * 1e9);
  std::erase_if(tracks_, [&](const Track& t) { return stamp_ns - t.last_seen_ns > keep_ns; });
  const auto coast_ns = static_cast<std::int64_t>(config_.coast_s * 1e9);
  const auto window_ns = static_cast<std::int64_t>(config_.stop_window_s * 1e9);
  for (auto& t : tracks_) {
    // Keep the observations of the window, plus the one just before it (it spans the whole window).
    while (t.recent.size() > 1 && stamp_ns - t.recent[1].stamp_ns >= window_ns) t.recent.pop_front();
    // Decided when seen; a stopped object missed for a frame stays stopped while it coasts.
    if (t.seen_now) t.stopped = false;
    // Evidence of stillness needs observations across the window: a gap longer than coast_s (a track
    // found again after a while) says nothing about what it did in between.
    bool continuous = true;
    for (std::size_t k = 1; k < t.recent.size(); ++k)
      continuous = continuous && t.recent[k].stamp_ns - t.recent[k - 1].stamp_ns <= coast_ns;
    if (window_ns > 0 && t.seen_now && continuous && stamp_ns - t.recent.front().stamp_ns >= window_ns) {
      const TrackSample& now = t.recent.back();
      t.stopped = std::all_of(t.recent.begin(), t.recent.end(), [&](const TrackSample& s) {
        return angle_between(s.azimuth_rad, s.elevation_rad, now.azimuth_rad, now.elevation_rad) <= config_.stop_angle_rad &&
               std::fabs(s.depth_m - now.depth_m) <= config_.stop_depth_rel * now.depth_m;
      });
    }
    t.moving = stamp_ns - t.last_seen_ns <= coast_ns && !t.stopped;
    if (!t.moving) t.speed_rad_s = 0.0;
  }
  return tracks_;
}

}  // namespace panohead::perception
