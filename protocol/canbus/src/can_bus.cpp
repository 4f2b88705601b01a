#include "panohead/can/can_bus.hpp"

namespace panohead::can {

const char* to_string(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::timeout: return "timeout";
    case Status::would_block: return "transmit queue full";
    case Status::bus_down: return "bus down";
    case Status::invalid: return "invalid frame";
    case Status::error: return "error";
  }
  return "?";
}

bool valid(const Frame& f) {
  if (f.dlc > 8) return false;
  return f.extended ? f.id <= 0x1FFFFFFFu : f.id <= 0x7FFu;
}

}  // namespace panohead::can
