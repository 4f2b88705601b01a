#pragma once
// The tiny hardware interface between the control loop and the drives (moteus style): one
// exchange per control cycle. Backends: SocketCAN drives (can_drives.hpp, real and vcan, real time
// or lockstep) and an in-process simulation on sim_motor's plant model (sim_drives.hpp).
#include <cstdint>
#include <string_view>

#include "panohead/neck/controller.hpp"

namespace panohead::neck {

class DriveInterface {
 public:
  virtual ~DriveInterface() = default;
  DriveInterface() = default;
  DriveInterface(const DriveInterface&) = delete;
  DriveInterface& operator=(const DriveInterface&) = delete;

  // Sends the commands computed for cycle `cycle` (and, in lockstep, the SYNC that lets the plant
  // integrate it). Never blocks; never allocates.
  virtual void send(const ControlOutput& out, std::uint64_t cycle) = 0;
  // Gathers everything the drives sent for the feedback of cycle `cycle` into `in.drive` /
  // `in.estop`. Real time: drains what has arrived (non-blocking). Lockstep: waits until the three
  // DRIVE_FB of `cycle` arrived or `timeout_us` passed (missing ones are reported as missing).
  virtual void receive(ControlInput& in, std::uint64_t cycle, int timeout_us) = 0;
  virtual std::string_view name() const = 0;
};

}  // namespace panohead::neck
