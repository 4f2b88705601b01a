#pragma once
// Small CAN bus interface (classic CAN, 11- or 29-bit ids) with a SocketCAN backend and an
// in-process backend for unit tests. send/receive never throw and never allocate: they return a
// status, so they are usable from the real-time control loop.
#include <array>
#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace panohead::can {

struct Frame {
  std::uint32_t id = 0;          // 11-bit or 29-bit identifier (without flag bits)
  bool extended = false;         // 29-bit identifier
  bool rtr = false;              // remote transmission request
  bool error = false;            // error frame reported by the controller / kernel (id = CAN_ERR_* class bits)
  std::uint8_t dlc = 0;          // 0..8 data bytes
  std::array<std::uint8_t, 8> data{};
  std::int64_t stamp_ns = 0;     // receive time: hardware stamp if available, else kernel, else user space
  enum class StampSource : std::uint8_t { none, user, kernel, hardware } stamp_source = StampSource::none;
};

struct Filter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  // frame accepted when (frame.id & mask) == (id & mask)
  bool extended = false;
};

enum class Status : std::uint8_t {
  ok,
  timeout,       // receive: nothing arrived within the timeout
  would_block,   // send: transmit queue full (ENOBUFS / EAGAIN)
  bus_down,      // interface down or removed (ENETDOWN, ENODEV, ENXIO)
  invalid,       // frame invalid (dlc > 8, id out of range)
  error,         // any other OS error; see last_errno()
};

const char* to_string(Status s);

class Bus {
 public:
  virtual ~Bus() = default;
  Bus() = default;
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  // Non-blocking send.
  virtual Status send(const Frame& frame) = 0;
  // Waits up to `timeout` (zero: poll) for one frame that passes the filters. Error frames are
  // always delivered (Frame::error set) so faults are never silent.
  virtual Status receive(Frame& out, std::chrono::microseconds timeout) = 0;
  // Replaces the acceptance filters; an empty span accepts every frame.
  virtual Status set_filters(std::span<const Filter> filters) = 0;
  virtual std::string_view name() const = 0;
  // errno of the last failed call (0 when not an OS error).
  virtual int last_errno() const = 0;
};

bool valid(const Frame& f);

}  // namespace panohead::can
