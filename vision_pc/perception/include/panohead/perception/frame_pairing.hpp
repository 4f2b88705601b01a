#pragma once
// Pairs the frames of the two cameras by timestamp (issue #8 item 1, SPEC §7). Pure logic: no I/O,
// no clock; the caller keeps the images and refers to them by id.
//
// A cam1 frame a and a cam3 frame b are paired when |a − b| ≤ tolerance and each is the other's
// nearest frame, now and in the future: each stream's stamps are assumed to increase from now on,
// so a decision waits until the other stream has passed far enough (or until the streams end, or
// until one stream stalls: a frame waits at most max_wait_ns of its own stream's time). Frames
// that cannot be paired are rejected with a reason, never silently lost:
//   mismatched — no frame of the other camera within the tolerance (or not the nearest one);
//   late       — arrived out of order, older than a frame of its stream already decided;
//   duplicate  — same stamp as a frame of its stream already seen.
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

namespace panohead::perception {

struct StampedRef {
  std::int64_t stamp_ns = 0;
  std::uint64_t id = 0;  // the caller's handle of the image
};

enum class PairIssue { mismatched, late, duplicate };
const char* to_string(PairIssue issue);

struct PairEvent {
  bool paired = false;
  StampedRef cam1, cam3;  // paired: both; rejected: the frame is in cam1 or cam3 as `camera` says
  int camera = 0;         // rejected frame's camera: 1 or 3
  PairIssue issue = PairIssue::mismatched;
};

struct PairerConfig {
  std::int64_t tolerance_ns = 40'000'000;  // |stamp1 − stamp3| ≤ this pairs (inclusive)
  std::int64_t max_wait_ns = 500'000'000;  // a frame waits at most this long for the other stream
};

class StampPairer {
 public:
  explicit StampPairer(PairerConfig config);  // throws std::invalid_argument on negative times

  // One frame of camera 1 or 3 (throws std::invalid_argument for another camera number). Returns
  // what could be decided: pairs in stamp order and rejected frames.
  std::vector<PairEvent> push(int camera, StampedRef frame);
  // Both streams ended: decides every frame still waiting.
  std::vector<PairEvent> finish();
  std::size_t waiting() const { return q_[0].size() + q_[1].size(); }

 private:
  void decide(bool final, std::vector<PairEvent>& out);
  void reject(int s, PairIssue issue, std::vector<PairEvent>& out);

  PairerConfig cfg_;
  std::deque<StampedRef> q_[2];                 // waiting frames per stream (0: cam1, 1: cam3), by stamp
  std::optional<std::int64_t> newest_[2], decided_[2];  // newest stamp seen; newest stamp decided
};

}  // namespace panohead::perception
