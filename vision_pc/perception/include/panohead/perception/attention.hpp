#pragma once
// Attention (SPEC §3.6): which tracked object the head looks at. Pure: state in, state out, time passed in.
//
//   score(o) = w_near · nearness(depth) + w_motion · min(1, motion / motion_ref),
//   nearness(d) = clamp((far − d) / (far − near), 0, 1).
// Rules, in order:
//   - static objects are never targets, however near (only `moving` candidates are eligible);
//   - no eligible candidate → no target (the neck holds);
//   - the group G = movers within `similar_margin_m` of the nearest mover's depth; the current target
//     stays a member while within margin + `hysteresis_m` (no flicker on depth noise);
//   - current target not in G (lost, or a nearer mover appeared — the paper's case 1) → switch at
//     once to the best-scoring member of G;
//   - current target in G with other members → after `dwell_s` on it, switch to the member attended
//     least recently (the paper's case 3 "oscillatory" behaviour); otherwise keep it (case 2).
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace panohead::perception {

struct AttentionConfig {
  double w_near = 1.0;            // [0, 10] weight of nearness
  double w_motion = 0.5;          // [0, 10] weight of motion
  double near_m = 0.5;            // nearness 1 at or below this depth, m
  double far_m = 5.0;             // nearness 0 at or beyond this depth, m
  double motion_ref_rad_s = 0.5;  // motion that scores 1, rad/s of angular speed
  double similar_margin_m = 0.3;  // movers within this depth of the nearest are "similar", m
  double hysteresis_m = 0.15;     // extra depth margin before the current target loses its place, m
  double dwell_s = 1.5;           // time on one of several similar movers before alternating, s
  // Throws std::invalid_argument naming the field when a value is out of range or inconsistent.
  void validate() const;
};

struct AttentionCandidate {
  int id = 0;
  double depth_m = 0.0;
  double motion_rad_s = 0.0;
  bool moving = false;
};

struct AttentionState {
  std::optional<int> target;
  std::int64_t since_ns = 0;  // when the current target was chosen
  struct Seen {
    int id;
    std::int64_t last_attended_ns;
  };
  std::vector<Seen> attended;  // when each id was last the target (for alternation)
};

enum class AttentionReason { kNone, kKeep, kFirst, kTakeOver, kAlternate };

struct AttentionDecision {
  std::optional<int> target;
  double score = 0.0;
  AttentionReason reason = AttentionReason::kNone;
};

double nearness(const AttentionConfig& c, double depth_m);
double attention_score(const AttentionConfig& c, const AttentionCandidate& o);
AttentionDecision attention_step(const AttentionConfig& c, AttentionState& state,
                                 std::span<const AttentionCandidate> candidates, std::int64_t now_ns);
const char* to_string(AttentionReason r);

}  // namespace panohead::perception
