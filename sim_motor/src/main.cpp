// sim_motor: the simulated neck plant as CAN nodes (SPEC §6).
#include <iostream>

#include "panohead/cli.hpp"
#include "panohead/config.hpp"

namespace {

struct SimConfig {
  int period_us = 1000;
};

SimConfig load_config(const std::string& path) {
  auto reader = panohead::config::Reader::from_file(path);
  SimConfig c;
  c.period_us = static_cast<int>(reader.root().section("plant").integer("period_us", 100, 10000, 1000));
  reader.finish();
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  panohead::cli::Parser cli("sim_motor", "panohead simulated neck: motors, gearboxes, differential, encoders and drives as CAN nodes.");
  cli.option("config", "FILE", "YAML configuration (SPEC §7)", "config/sim_motor.yaml")
      .option("can", "IFACE", "SocketCAN interface", "vcan0")
      .option("clock", "MODE", "realtime | lockstep", "realtime")
      .option("modbus", "HOST:PORT", "Modbus TCP test-bench address", "127.0.0.1:15020");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      cli.print_help(std::cout);
      return 0;
    }
    if (cli.version_requested()) {
      panohead::cli::print_version(std::cout, "sim_motor");
      return 0;
    }
    const SimConfig cfg = load_config(*cli.value("config"));
    std::cout << "sim_motor: config " << *cli.value("config") << " ok (period " << cfg.period_us << " us)\n";
    return 0;
  } catch (const panohead::cli::UsageError& e) {
    std::cerr << "sim_motor: " << e.what() << "\n";
    return 2;
  } catch (const panohead::config::ConfigError& e) {
    std::cerr << "sim_motor: config error: " << e.what() << "\n";
    return 2;
  }
}
