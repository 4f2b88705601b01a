#pragma once
// SocketCAN raw-socket backend (real drives and vcan). The socket is non-blocking; receive waits
// with poll(); kernel / hardware receive timestamps come from SO_TIMESTAMPING.
#include <memory>
#include <stdexcept>

#include "panohead/can/can_bus.hpp"

namespace panohead::can {

class OpenError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SocketCanBus final : public Bus {
 public:
  // Throws OpenError naming the interface and the reason (missing, down, no CAN support).
  explicit SocketCanBus(const std::string& interface_name, bool receive_own_frames = false);
  ~SocketCanBus() override;

  Status send(const Frame& frame) override;
  Status receive(Frame& out, std::chrono::microseconds timeout) override;
  Status set_filters(std::span<const Filter> filters) override;
  std::string_view name() const override { return name_; }
  int last_errno() const override { return errno_; }
  int fd() const { return fd_; }

 private:
  std::string name_;
  int fd_ = -1;
  int errno_ = 0;
};

}  // namespace panohead::can
