#include "panohead/perception/attention.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace panohead::perception {

void AttentionConfig::validate() const {
  auto check = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("attention.") + what);
  };
  check(std::isfinite(w_near) && w_near >= 0 && w_near <= 10, "w_near must be in [0, 10]");
  check(std::isfinite(w_motion) && w_motion >= 0 && w_motion <= 10, "w_motion must be in [0, 10]");
  check(std::isfinite(near_m) && near_m >= 0, "near_m must be >= 0");
  check(std::isfinite(far_m) && far_m > near_m, "far_m must be > near_m");
  check(std::isfinite(motion_ref_rad_s) && motion_ref_rad_s > 0, "motion_ref_rad_s must be > 0");
  check(std::isfinite(similar_margin_m) && similar_margin_m >= 0, "similar_margin_m must be >= 0");
  check(std::isfinite(hysteresis_m) && hysteresis_m >= 0, "hysteresis_m must be >= 0");
  check(std::isfinite(dwell_s) && dwell_s > 0, "dwell_s must be > 0");
}

double nearness(const AttentionConfig& c, double depth_m) {
  return std::clamp((c.far_m - depth_m) / (c.far_m - c.near_m), 0.0, 1.0);
}

double attention_score(const AttentionConfig& c, const AttentionCandidate& o) {
  return c.w_near * nearness(c, o.depth_m) + c.w_motion * std::min(1.0, std::max(0.0, o.motion_rad_s) / c.motion_ref_rad_s);
}

const char* to_string(AttentionReason r) {
  switch (r) {
    case AttentionReason::kNone: return "none";
    case AttentionReason::kKeep: return "keep";
    case AttentionReason::kFirst: return "first";
    case AttentionReason::kTakeOver: return "take-over";
    case AttentionReason::kAlternate: return "alternate";
  }
  return "?";
}

AttentionDecision attention_step(const AttentionConfig& c, AttentionState& state,
                                 std::span<const AttentionCandidate> candidates, std::int64_t now_ns) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& o : candidates)
    if (o.moving && std::isfinite(o.depth_m)) nearest = std::min(nearest, o.depth_m);
  AttentionDecision d;
  if (!std::isfinite(nearest)) {
    state.target.reset();
    return d;  // no mover: hold
  }
  auto in_group = [&](const AttentionCandidate& o, double margin) {
    return o.moving && std::isfinite(o.depth_m) && o.depth_m <= nearest + margin;
  };
  auto last_attended = [&](int id) {
    for (const auto& s : state.attended)
      if (s.id == id) return s.last_attended_ns;
    return std::numeric_limits<std::int64_t>::min();
  };
  const AttentionCandidate* current = nullptr;
  if (state.target)
    for (const auto& o : candidates)
      if (o.id == *state.target && in_group(o, c.similar_margin_m + c.hysteresis_m)) current = &o;

  const AttentionCandidate* choice = nullptr;
  if (!current) {
    for (const auto& o : candidates)
      if (in_group(o, c.similar_margin_m) && (!choice || attention_score(c, o) > attention_score(c, *choice))) choice = &o;
    d.reason = state.target ? AttentionReason::kTakeOver : AttentionReason::kFirst;
  } else if (static_cast<double>(now_ns - state.since_ns) * 1e-9 >= c.dwell_s) {
    // Alternate to the similar mover attended least recently (ties: higher score).
    for (const auto& o : candidates) {
      if (o.id == current->id || !in_group(o, c.similar_margin_m)) continue;
      if (!choice || last_attended(o.id) < last_attended(choice->id) ||
          (last_attended(o.id) == last_attended(choice->id) && attention_score(c, o) > attention_score(c, *choice)))
        choice = &o;
    }
    d.reason = choice ? AttentionReason::kAlternate : AttentionReason::kKeep;
    if (!choice) choice = current;
  } else {
    choice = current;
    d.reason = AttentionReason::kKeep;
  }
  if (!state.target || *state.target != choice->id) state.since_ns = now_ns;
  state.target = choice->id;
  // Remember attendance; forget ids that are no longer candidates (bounded state).
  std::erase_if(state.attended, [&](const AttentionState::Seen& s) {
    return std::none_of(candidates.begin(), candidates.end(), [&](const AttentionCandidate& o) { return o.id == s.id; });
  });
  bool found = false;
  for (auto& s : state.attended)
    if (s.id == choice->id) {
      s.last_attended_ns = now_ns;
      found = true;
    }
  if (!found) state.attended.push_back({choice->id, now_ns});
  d.target = choice->id;
  d.score = attention_score(c, *choice);
  return d;
}

}  // namespace panohead::perception
