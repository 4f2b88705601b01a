#include "panohead/perception/frame_pairing.hpp"

#include <algorithm>
#include <stdexcept>

namespace panohead::perception {

const char* to_string(PairIssue issue) {
  switch (issue) {
    case PairIssue::mismatched: return "mismatched";
    case PairIssue::late: return "late";
    case PairIssue::duplicate: return "duplicate";
  }
  return "?";
}

StampPairer::StampPairer(PairerConfig config) : cfg_(config) {
  if (cfg_.tolerance_ns < 0 || cfg_.max_wait_ns < 0) throw std::invalid_argument("StampPairer: tolerance and max wait must be >= 0");
}

void StampPairer::reject(int s, PairIssue issue, std::vector<PairEvent>& out) {
  PairEvent e;
  e.camera = s == 0 ? 1 : 3;
  e.issue = issue;
  (s == 0 ? e.cam1 : e.cam3) = q_[s].front();
  decided_[s] = std::max(decided_[s].value_or(q_[s].front().stamp_ns), q_[s].front().stamp_ns);
  q_[s].pop_front();
  out.push_back(e);
}

std::vector<PairEvent> StampPairer::push(int camera, StampedRef frame) {
  if (camera != 1 && camera != 3) throw std::invalid_argument("StampPairer::push: camera must be 1 or 3, got " + std::to_string(camera));
  const int s = camera == 1 ? 0 : 1;
  std::vector<PairEvent> out;
  auto& q = q_[s];
  const bool seen = std::any_of(q.begin(), q.end(), [&](const StampedRef& f) { return f.stamp_ns == frame.stamp_ns; }) ||
                    (decided_[s] && *decided_[s] == frame.stamp_ns);
  if (seen || (decided_[s] && frame.stamp_ns < *decided_[s])) {
    PairEvent e;
    e.camera = camera;
    e.issue = seen ? PairIssue::duplicate : PairIssue::late;
    (s == 0 ? e.cam1 : e.cam3) = frame;
    out.push_back(e);
    return out;
  }
  // Out-of-order frames that are still undecided take their place in stamp order.
  q.insert(std::upper_bound(q.begin(), q.end(), frame, [](const StampedRef& x, const StampedRef& y) { return x.stamp_ns < y.stamp_ns; }), frame);
  newest_[s] = std::max(newest_[s].value_or(frame.stamp_ns), frame.stamp_ns);
  decide(false, out);
  return out;
}

std::vector<PairEvent> StampPairer::finish() {
  std::vector<PairEvent> out;
  decide(true, out);
  return out;
}

void StampPairer::decide(bool final, std::vector<PairEvent>& out) {
  const std::int64_t tol = cfg_.tolerance_ns;
  for (;;) {
    const bool e0 = q_[0].empty(), e1 = q_[1].empty();
    if (e0 && e1) return;
    if (e0 || e1) {
      // Only one stream has frames: its oldest is lost when the other stream's future frames
      // (newer than its newest) cannot reach it, or when the other stream is stalled.
      const int s = e0 ? 1 : 0, o = 1 - s;
      const std::int64_t f = q_[s].front().stamp_ns;
      if (final || (newest_[o] && *newest_[o] >= f + tol) || *newest_[s] - f > cfg_.max_wait_ns) {
        reject(s, PairIssue::mismatched, out);
        continue;
      }
      return;
    }
    const std::int64_t a = q_[0].front().stamp_ns, b = q_[1].front().stamp_ns;
    if (a < b - tol) {  // every cam3 frame, present or future, is newer than b: out of reach
      reject(0, PairIssue::mismatched, out);
      continue;
    }
    if (b < a - tol) {
      reject(1, PairIssue::mismatched, out);
      continue;
    }
    const std::int64_t d = a > b ? a - b : b - a;
    const auto dist = [](std::int64_t x, std::int64_t y) { return x > y ? x - y : y - x; };
    // b is not a's nearest: then no later cam1 frame prefers b either (they are all ≥ a).
    if (q_[1].size() > 1 && dist(q_[1][1].stamp_ns, a) < d) {
      reject(1, PairIssue::mismatched, out);
      continue;
    }
    if (q_[0].size() > 1 && dist(q_[0][1].stamp_ns, b) < d) {
      reject(0, PairIssue::mismatched, out);
      continue;
    }
    // Could a future frame be nearer? Future frames of a stream are newer than its newest.
    const bool settled_a = q_[1].size() > 1 || *newest_[1] >= a + d;
    const bool settled_b = q_[0].size() > 1 || *newest_[0] >= b + d;
    const bool stalled = std::max(*newest_[0], *newest_[1]) - std::min(a, b) > cfg_.max_wait_ns;
    if (!(final || stalled || (settled_a && settled_b))) return;
    PairEvent e;
    e.paired = true;
    e.cam1 = q_[0].front();
    e.cam3 = q_[1].front();
    for (int s = 0; s < 2; ++s) {
      decided_[s] = std::max(decided_[s].value_or(q_[s].front().stamp_ns), q_[s].front().stamp_ns);
      q_[s].pop_front();
    }
    out.push_back(e);
  }
}

}  // namespace panohead::perception
