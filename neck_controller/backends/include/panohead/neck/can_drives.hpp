#pragma once
// SocketCAN (or in-process) drives: the three drive nodes behind protocol/can (docs/can_bus_design.md).
//   send():    DRIVE_CMD (one broadcast frame, E2E counter), then SYNC(cycle mod 2^16); DRIVE_CONFIG_n
//              every 100 ms and whenever a current limit changes; HEARTBEAT (CTRL) every 100 ms.
//   receive(): decodes DRIVE_FB_n / DRIVE_STATUS_n / ESTOP with CRC and counter checks (corrupt,
//              repeated and lost frames are counted per drive as bad_frames for the controller's
//              error budget). Real time: drains the socket without blocking. Lockstep: waits for the
//              three DRIVE_FB of this cycle, at most timeout_us.
// No allocation; the bus calls never throw.
#include <array>
#include <cstdint>

#include "panohead/can/can_bus.hpp"
#include "panohead/can_protocol.hpp"
#include "panohead/neck/drive_interface.hpp"

namespace panohead::neck {

struct CanDriveStats {
  std::uint64_t frames_rx = 0, frames_tx = 0, tx_errors = 0, error_frames = 0, unknown_frames = 0;
  std::array<std::uint32_t, 3> crc_errors{}, stale{}, lost{};
};

class CanDrives final : public DriveInterface {
 public:
  CanDrives(can::Bus& bus, bool lockstep, int period_us);
  void send(const ControlOutput& out, std::uint64_t cycle) override;
  void receive(ControlInput& in, std::uint64_t cycle, int timeout_us) override;
  std::string_view name() const override { return bus_.name(); }
  const CanDriveStats& stats() const { return stats_; }

 private:
  void on_frame(const can::Frame& f, ControlInput& in, std::array<bool, 3>& got_fb);
  void transmit(const can::Frame& f);
  can::Bus& bus_;
  bool lockstep_;
  int slow_every_cycles_;
  std::uint8_t cmd_counter_ = 0, estop_counter_ = 0;
  std::array<std::uint8_t, 3> cfg_counter_{};
  std::array<double, 3> sent_limit_a_{-1.0, -1.0, -1.0};
  std::array<can::proto::E2eChecker, 3> fb_check_{}, status_check_{};
  can::proto::E2eChecker estop_check_{};
  bool estop_active_ = false;
  CanDriveStats stats_{};
};

}  // namespace panohead::neck
