#pragma once
// config/neck_controller.yaml → ControllerConfig + process settings (SPEC §7). Every key has a
// unit in its name and a range; unknown keys are rejected; the cross-checks of validate() run on
// load and their message names the section. Throws config::ConfigError.
#include <string>

#include "panohead/neck/controller.hpp"

namespace panohead::neck {

struct AppConfig {
  int period_us = 1000;
  bool lockstep = false;
  int rt_priority = 80;            // SCHED_FIFO priority when permitted
  int cpu = -1;                    // pin the control thread (-1: no pinning)
  int lockstep_timeout_ms = 1000;  // wall-clock wait for one step's feedback
  std::string can_interface = "vcan0";
  std::string estop_gpio_chip;     // empty: no GPIO E-stop
  int estop_gpio_line = 0;
  bool estop_active_low = true;
  int dds_domain_id = 0;
  int joint_state_rate_hz = 100;
  int liveliness_lease_ms = 1000;
};

struct NeckConfig {
  ControllerConfig controller;
  AppConfig app;
};

NeckConfig load_config_file(const std::string& path);
NeckConfig load_config_text(const std::string& yaml, const std::string& name = "<string>");

}  // namespace panohead::neck
