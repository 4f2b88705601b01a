#pragma once
// E-stop input on a GPIO line through libgpiod (v1 API), read once per control cycle (one ioctl,
// non-blocking). Also, optionally, direct A/B encoder lines decoded in software
// (quadrature.hpp) — GpioEncoder.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "panohead/neck/quadrature.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace panohead::neck {

class GpioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class GpioEstop {
 public:
  // chip: name ("gpiochip0"), path or label; throws GpioError naming chip/line and the reason.
  GpioEstop(const std::string& chip, unsigned line, bool active_low, const std::string& consumer = "neck_controller");
  ~GpioEstop();
  GpioEstop(const GpioEstop&) = delete;
  GpioEstop& operator=(const GpioEstop&) = delete;
  // True when the E-stop is active. A read error counts as active (fail safe).
  bool active();
  std::uint64_t read_errors() const { return read_errors_; }

 private:
  gpiod_chip* chip_ = nullptr;
  gpiod_line* line_ = nullptr;
  std::uint64_t read_errors_ = 0;
};

// Two input lines A and B sampled by poll(): each sample feeds the quadrature decoder.
class GpioEncoder {
 public:
  GpioEncoder(const std::string& chip, unsigned line_a, unsigned line_b, const std::string& consumer = "neck_controller");
  ~GpioEncoder();
  GpioEncoder(const GpioEncoder&) = delete;
  GpioEncoder& operator=(const GpioEncoder&) = delete;
  // Samples both lines once; false on a read error.
  bool poll();
  const QuadratureDecoder& decoder() const { return dec_; }
  QuadratureDecoder& decoder() { return dec_; }

 private:
  gpiod_chip* chip_ = nullptr;
  gpiod_line* a_ = nullptr;
  gpiod_line* b_ = nullptr;
  QuadratureDecoder dec_;
};

}  // namespace panohead::neck
