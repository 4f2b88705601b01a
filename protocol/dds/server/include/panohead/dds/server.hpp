#pragma once
// panohead DDS server (SPEC §5, issue #3): the protocol side of the neck controller.
//
// The Server owns the DDS entities (participant, the five topics with their qos.xml profiles,
// readers and writers) and runs on ONE non-real-time thread (`spin()`): it waits on a waitset (no
// polling), validates every request, enforces single-client motion ownership and answers every
// request with a Reply. The semantics are delegated to a RequestHandler, called only from the
// spin() thread, AFTER validation — a handler never sees a NaN, an out-of-range value, an unknown
// kind, a wrong protocol version or a non-owner's motion request.
//
// Validation order (the first failure is the reply): nil client id -> REJECTED_INVALID; other
// major version -> VERSION_MISMATCH; unknown kind -> UNKNOWN; motion request by a non-owner ->
// BUSY (another client owns control) or REJECTED_STATE (nobody owns it: TAKE_CONTROL first);
// non-finite/out-of-range numbers -> REJECTED_RANGE naming the field; unknown/duplicate parameter
// names -> REJECTED_INVALID; then the handler's own answer (typically REJECTED_STATE).
// Motion requests: ENABLE, HOME, RESET_FAULT, GAZE_TARGET, JOINT_TARGET, SET_PARAMETERS.
// Any client may DISABLE, STOP and GET_PARAMETERS (safety and monitoring never need ownership).
//
// For neck_controller (#5): implement RequestHandler; in each call, hand the command to the RT
// loop through your lock-free buffer and return at once (the reply is sent when you return).
// joint_state()/status() are called at their publication periods to snapshot the loop's state.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <span>
#include <string>
#include <vector>

namespace panohead::dds {

using ClientId = std::array<std::uint8_t, 16>;
std::string to_string(const ClientId& id);  // 8-4-4-4-12 hex UUID form

// Mirror the IDL enums (static_assert-ed equal to the generated C values in server.cpp).
enum class ResultCode : std::uint8_t { ok, rejected_range, rejected_state, busy, version_mismatch, unknown, rejected_invalid, internal };
enum class Mode : std::uint8_t { disabled, homing, ready, tracking, fault, estop };
const char* to_string(ResultCode c);
const char* to_string(Mode m);

struct Result {
  ResultCode code = ResultCode::ok;
  std::string message;  // human-readable; empty is fine for ok
  static Result ok(std::string msg = {}) { return {ResultCode::ok, std::move(msg)}; }
  static Result state(std::string msg) { return {ResultCode::rejected_state, std::move(msg)}; }
};

inline constexpr int kJoints = 3;  // yaw, pitch, roll

// Gaze target, already validated: finite, azimuth in [-pi, pi], elevation in [-pi/2, pi/2],
// disparity in [0, pi] rad, confidence in [0, 1], image_stamp_ns >= 0. Neck base frame.
struct GazeCommand {
  double azimuth_rad = 0, elevation_rad = 0, disparity_rad = 0, confidence = 0;
  std::int64_t image_stamp_ns = 0;
  std::uint32_t target_id = 0;
};

// Joint target, already validated against Limits (finite, within [min, max] per joint).
struct JointCommand {
  std::array<double, kJoints> position_rad{};
  double max_velocity_rad_s = 0;  // 0: the controller's default; else (0, Limits::max_velocity_rad_s]
};

// Ranges the server validates joint targets against (the handler's hard ranges; soft limits
// inside them are the controller's business).
struct Limits {
  std::array<double, kJoints> joint_min_rad{-1.5707963267948966, -0.6981317007977318, -0.5235987755982988};
  std::array<double, kJoints> joint_max_rad{1.5707963267948966, 0.6981317007977318, 0.5235987755982988};
  double max_velocity_rad_s = 10.0;
};

struct Parameter {
  std::string name;  // with its unit, e.g. "soft_margin_rad", "k_roll"
  double value = 0, min = 0, max = 0;
};

struct JointSample {
  double position_rad = 0, velocity_rad_s = 0, target_rad = 0;
  std::uint8_t limit_flags = 0;  // panohead_LIMIT_* bits
};
struct MotorSample {
  double current_a = 0, voltage_v = 0;
  std::int64_t encoder_count = 0;
};
struct JointStateSample {
  std::int64_t stamp_ns = 0;
  std::array<JointSample, kJoints> joints{};
  std::array<MotorSample, kJoints> motors{};
};

struct FaultInfo {
  std::uint32_t code = 0;
  std::string text;  // truncated to 128 bytes on the wire
  std::int64_t since_ns = 0;
};
struct StatusSample {
  std::int64_t stamp_ns = 0;
  Mode mode = Mode::disabled;
  bool homed = false;
  std::vector<FaultInfo> faults;  // at most 16 are published
  std::uint64_t loop_cycles = 0, loop_overruns = 0;
};

class RequestHandler {
 public:
  virtual ~RequestHandler() = default;

  virtual Limits limits() const = 0;
  virtual Mode mode() const = 0;  // put in every reply

  virtual Result enable() = 0;
  virtual Result disable() = 0;
  virtual Result home() = 0;
  virtual Result reset_fault() = 0;
  virtual Result stop() = 0;
  virtual Result gaze_target(const GazeCommand& target) = 0;
  virtual Result joint_target(const JointCommand& target) = 0;

  // Every parameter with its current value and valid range (the server validates names and
  // ranges of a SET against this list before calling set_parameters).
  virtual std::vector<Parameter> parameters() const = 0;
  // All-or-nothing: `values` are known names, finite, in range, no duplicates.
  virtual Result set_parameters(std::span<const Parameter> values) = 0;

  // Gaze stream sample of the owner (validated like gaze_target), or nullopt = "no target".
  virtual void gaze_stream(const std::optional<GazeCommand>& target) = 0;
  // The owner's gaze stream missed its deadline (qos.xml): decelerate to hold.
  virtual void gaze_stream_deadline_missed() = 0;
  // Ownership changes. on_owner_lost: the owner's liveliness expired or its writer vanished
  // without RELEASE_CONTROL: decelerate to hold (SPEC §4 watchdog).
  virtual void on_control_taken(const ClientId& /*owner*/) {}
  virtual void on_control_released(const ClientId& /*owner*/) {}
  virtual void on_owner_lost(const ClientId& owner) = 0;

  virtual JointStateSample joint_state() = 0;
  virtual StatusSample status() = 0;
};

struct ServerConfig {
  std::uint32_t domain_id = 0;                // DDS domain (0..232)
  std::string qos_file;                       // empty: default_qos_file()
  std::int64_t joint_state_period_ns = 10'000'000;  // 100 Hz
  std::int64_t status_period_ns = 100'000'000;      // and after every request and mode/homed/fault change
  std::string software_version = "panohead";
};

class ServerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Per-server counters (read from any thread).
struct ServerStats {
  std::atomic<std::uint64_t> requests{0}, replies{0}, rejected{0}, stream_samples{0}, rejected_stream_samples{0},
      deadline_missed{0}, owner_lost{0}, joint_states{0}, statuses{0};
};

class Server {
 public:
  // Creates every DDS entity; throws ServerError naming the failing call and its return code.
  Server(const ServerConfig& config, RequestHandler& handler);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Serves until stop(). Throws ServerError on a DDS failure (never on bad client input).
  void spin();
  // Thread-safe request to leave spin() (not async-signal-safe: from a signal handler, set a flag
  // and call stop() from a normal thread).
  void stop();
  const ServerStats& stats() const { return stats_; }
  std::optional<ClientId> owner() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  ServerStats stats_;
};

}  // namespace panohead::dds
