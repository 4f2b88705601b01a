#include "panohead/vision/target_gaze.hpp"

#include <algorithm>
#include <cmath>

#include "panohead/vision/gaze.hpp"

namespace panohead::vision {

std::optional<GazeOut> TargetGaze::update(const geometry::Rig& rig, const perception::FrameResult& r, const perception::JointSample& head,
                                          std::int64_t stamp_ns) {
  // Forget tracks the tracker dropped.
  for (auto it = last_seen_.begin(); it != last_seen_.end();)
    it = std::any_of(r.tracks.begin(), r.tracks.end(), [&](const perception::Track& t) { return t.id == it->first; }) ? std::next(it)
                                                                                                                  : last_seen_.erase(it);
  if (!r.target) return std::nullopt;
  const auto it = std::find_if(r.tracks.begin(), r.tracks.end(), [&](const perception::Track& t) { return t.id == *r.target; });
  if (it == r.tracks.end()) return std::nullopt;
  if (!it->seen_now) {
    const auto seen = last_seen_.find(it->id);
    return seen == last_seen_.end() ? std::nullopt : std::optional<GazeOut>(seen->second);
  }
  if (!(it->depth_m > 0) || !std::isfinite(it->depth_m)) return std::nullopt;
  const BaseGaze g = rig_to_base_gaze(rig, head, it->azimuth_rad, it->elevation_rad, it->depth_m);
  GazeOut out;
  out.azimuth_rad = g.azimuth_rad;
  out.elevation_rad = g.elevation_rad;
  out.disparity_rad = g.disparity_rad;
  // Confidence from the relative depth uncertainty: 1 when exact, 0 at σ ≥ depth.
  out.confidence = std::isfinite(it->sigma_depth_m) ? std::clamp(1.0 - it->sigma_depth_m / it->depth_m, 0.0, 1.0) : 0.0;
  out.image_stamp_ns = std::max<std::int64_t>(0, stamp_ns);
  out.target_id = static_cast<std::uint32_t>(std::max(0, it->id));
  last_seen_[it->id] = out;
  return out;
}

}  // namespace panohead::vision
