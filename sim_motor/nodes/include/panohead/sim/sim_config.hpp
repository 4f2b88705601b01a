#pragma once
// Loads config/sim_motor.yaml (every key range-checked, unknown keys rejected) into the model's
// PlantParams, then runs the model's physical consistency check. Errors are
// panohead::config::ConfigError naming the file, key and line.
#include <string>

#include "panohead/sim/params.hpp"

namespace panohead::sim {

struct RealtimeConfig {
  int priority = 0;
  bool lock_memory = false;
};

struct SimConfig {
  PlantParams plant = PlantParams::defaults();
  RealtimeConfig realtime{};
};

SimConfig load_sim_config_file(const std::string& path);
SimConfig load_sim_config_text(const std::string& yaml_text, const std::string& name = "<string>");

}  // namespace panohead::sim
