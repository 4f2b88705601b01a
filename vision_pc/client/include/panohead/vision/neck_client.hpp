#pragma once
// vision_pc's DDS client of the neck controller (protocol/README.md "client rules", issue #8 item 5).
//
// One thread: call poll() often (it waits on a waitset for at most `wait_ns`), then
// stream_gaze() once per processed frame. Joint states are taken by a DDS listener on Cyclone's
// receive thread into the pose history (the topic keeps only the newest sample, and a frame takes
// longer than a joint-state period), so pose_at() interpolates between every received sample. The client keeps its own connection state machine:
//   waiting_server -> taking_control -> preparing (ENABLE / HOME as configured) -> streaming
// and falls back on every failure: server absent or gone (no joint state/status within the
// liveliness lease, or unmatched) -> waiting_server; control lost (status owner is not us: server
// restarted or watchdog) -> taking_control; BUSY -> retry after a backoff; FAULT/ESTOP -> stop
// streaming, log the fault text, optional RESET_FAULT. Retries back off exponentially from
// retry_initial_ms to retry_max_ms. Every DDS return code is checked; a DDS failure throws
// ClientError naming the call and the code (never a crash on bad server data).
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "panohead/perception/ego_motion.hpp"

namespace panohead::vision {

class ClientError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct NeckClientConfig {
  std::uint32_t domain_id = 0;
  std::string qos_file;                       // empty: protocol's default (PANOHEAD_QOS_FILE or the source tree)
  std::int64_t reply_timeout_ns = 1'000'000'000;
  std::int64_t retry_initial_ns = 500'000'000;  // first retry after a failure, doubled up to retry_max_ns
  std::int64_t retry_max_ns = 5'000'000'000;
  std::int64_t joint_state_max_age_ns = 200'000'000;  // an older joint state is not used for a frame
  std::int64_t server_lost_ns = 1'000'000'000;        // no joint state/status this long: server gone (lease)
  bool enable_on_start = true;
  bool home_on_start = true;
  bool auto_reset_fault = false;
};

enum class LinkState { waiting_server, taking_control, preparing, streaming, busy, fault };
const char* to_string(LinkState s);

// Gaze target in the neck BASE frame (panohead.idl GazeTarget).
struct GazeOut {
  double azimuth_rad = 0, elevation_rad = 0, disparity_rad = 0, confidence = 0;
  std::int64_t image_stamp_ns = 0;
  std::uint32_t target_id = 0;
};

struct ClientCounters {
  std::uint64_t requests = 0, replies = 0, timeouts = 0, busy = 0, stream_sent = 0, joint_states = 0, statuses = 0,
                control_taken = 0;
};

class NeckClient {
 public:
  using Log = std::function<void(const std::string&)>;
  using Clock = std::function<std::int64_t()>;  // CLOCK_MONOTONIC ns (the joint-state clock)

  // Creates the participant, topics (qos.xml), readers, writers and waitset; throws ClientError.
  NeckClient(const NeckClientConfig& config, Log log, Clock clock);
  ~NeckClient();  // RELEASE_CONTROL when owning (best effort, bounded by the reply timeout)
  NeckClient(const NeckClient&) = delete;
  NeckClient& operator=(const NeckClient&) = delete;

  // Waits up to wait_ns for data, drains joint states/status/replies and advances the state machine.
  // Never waits for a reply: it may write one request, whose reply (or its reply_timeout_ns) a
  // later poll() acts on, so the caller's frame loop runs on while the server answers.
  void poll(std::int64_t wait_ns);
  // Head pose at an image time from the received joint states (nothing: none within the max age).
  std::optional<perception::JointSample> pose_at(std::int64_t stamp_ns) const;
  // Streams one sample (nothing = "no target", the neck holds). Sends only while streaming;
  // returns whether it was written.
  bool stream_gaze(const std::optional<GazeOut>& target);
  // RELEASE_CONTROL if owning (waits for the reply, at most reply_timeout_ns: only on the way out);
  // the state goes back to waiting_server.
  void release();

  LinkState state() const;
  ClientCounters counters() const;
  std::string client_id_text() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace panohead::vision
