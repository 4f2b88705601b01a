#include "panohead/neck/gpio_estop.hpp"

#include <gpiod.h>

#include <cerrno>
#include <cstring>

namespace panohead::neck {

namespace {

gpiod_chip* open_chip(const std::string& chip) {
  gpiod_chip* c = gpiod_chip_open_lookup(chip.c_str());
  if (!c) throw GpioError("GPIO chip '" + chip + "': cannot open (" + std::strerror(errno) + ")");
  return c;
}

gpiod_line* request_input(gpiod_chip* c, const std::string& chip, unsigned line, const std::string& consumer, int flags) {
  gpiod_line* l = gpiod_chip_get_line(c, line);
  if (!l) throw GpioError("GPIO chip '" + chip + "' line " + std::to_string(line) + ": no such line (" + std::strerror(errno) + ")");
  gpiod_line_request_config cfg{};
  cfg.consumer = consumer.c_str();
  cfg.request_type = GPIOD_LINE_REQUEST_DIRECTION_INPUT;
  cfg.flags = flags;
  if (gpiod_line_request(l, &cfg, 0) != 0)
    throw GpioError("GPIO chip '" + chip + "' line " + std::to_string(line) + ": cannot request as input (" + std::strerror(errno) + ")");
  return l;
}

}  // namespace

GpioEstop::GpioEstop(const std::string& chip, unsigned line, bool active_low, const std::string& consumer) {
  chip_ = open_chip(chip);
  try {
    line_ = request_input(chip_, chip, line, consumer, active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0);
  } catch (...) {
    gpiod_chip_close(chip_);
    throw;
  }
}

GpioEstop::~GpioEstop() {
  if (line_) gpiod_line_release(line_);
  if (chip_) gpiod_chip_close(chip_);
}

bool GpioEstop::active() {
  const int v = gpiod_line_get_value(line_);
  if (v < 0) {
    ++read_errors_;
    return true;
  }
  return v == 1;
}

GpioEncoder::GpioEncoder(const std::string& chip, unsigned line_a, unsigned line_b, const std::string& consumer) {
  chip_ = open_chip(chip);
  try {
    a_ = request_input(chip_, chip, line_a, consumer, 0);
    b_ = request_input(chip_, chip, line_b, consumer, 0);
  } catch (...) {
    if (a_) gpiod_line_release(a_);
    gpiod_chip_close(chip_);
    throw;
  }
}

GpioEncoder::~GpioEncoder() {
  if (a_) gpiod_line_release(a_);
  if (b_) gpiod_line_release(b_);
  if (chip_) gpiod_chip_close(chip_);
}

bool GpioEncoder::poll() {
  const int a = gpiod_line_get_value(a_);
  const int b = gpiod_line_get_value(b_);
  if (a < 0 || b < 0) return false;
  dec_.update(a == 1, b == 1);
  return true;
}

}  // namespace panohead::neck
