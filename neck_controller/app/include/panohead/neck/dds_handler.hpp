#pragma once
// The neck controller behind the DDS server of protocol/dds (SPEC §5): implements
// panohead::dds::RequestHandler on the non-real-time side of the lock-free hand-off.
//   requests: Command → ControlLoop::requests (SPSC); the answer comes back on ControlLoop::replies
//             and the call returns once the loop's snapshot includes the request's effect (so the
//             reply's mode and the status published after it are current), or after reply_timeout.
//   stream:   gaze samples / "no target" / deadline missed / owner lost are pushed unanswered.
//   params:   get/set through a table over ControllerConfig; a set is validate()d as a whole and
//             handed to the loop (ControlLoop::configs), which applies it at a cycle boundary.
//   topics:   joint_state() / status() read the loop's seqlock snapshot.
// Thread safety: every method may be called from the DDS spin thread and (for start-up commands)
// from main(); a mutex serialises them here, so the RT queues keep exactly one producer. The RT
// thread never sees that mutex.
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "panohead/dds/server.hpp"
#include "panohead/neck/control_loop.hpp"

namespace panohead::neck {

class NeckDdsHandler final : public dds::RequestHandler {
 public:
  // `cfg` is the configuration the Controller was built with; reply_timeout_ms bounds every wait
  // for the loop (a loop that does not answer yields INTERNAL; the request may still be applied).
  NeckDdsHandler(ControlLoop& loop, const ControllerConfig& cfg, int reply_timeout_ms);

  // One command through the loop, waiting for its reply (start-up commands of main() use it too).
  CommandReply submit(const Command& c);

  dds::Limits limits() const override;
  dds::Mode mode() const override;
  dds::Result enable() override;
  dds::Result disable() override;
  dds::Result home() override;
  dds::Result reset_fault() override;
  dds::Result stop() override;
  dds::Result gaze_target(const dds::GazeCommand& target) override;
  dds::Result joint_target(const dds::JointCommand& target) override;
  std::vector<dds::Parameter> parameters() const override;
  dds::Result set_parameters(std::span<const dds::Parameter> values) override;
  void gaze_stream(const std::optional<dds::GazeCommand>& target) override;
  void gaze_stream_deadline_missed() override;
  void on_owner_lost(const dds::ClientId& owner) override;
  dds::JointStateSample joint_state() override;
  dds::StatusSample status() override;

  std::uint64_t dropped_stream_samples() const { return dropped_stream_; }

 private:
  dds::Result run(const Command& c);
  void push_unanswered(const Command& c);
  // Pops every reply; returns true when the one for `token` was among them (copied to `out`).
  bool drain(std::uint64_t token, ReplyMsg& out);
  bool wait_reply(std::uint64_t token, ReplyMsg& out);
  void wait_snapshot_after(std::uint64_t cycle) const;

  ControlLoop& loop_;
  ControllerConfig cfg_;  // what the loop runs (updated on an acknowledged set)
  int reply_timeout_ms_;
  mutable std::recursive_mutex mu_;
  std::uint64_t next_token_ = 1;
  std::uint64_t dropped_stream_ = 0;
};

}  // namespace panohead::neck
