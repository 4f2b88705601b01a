// neck_controller: the real-time 3-axis neck servo server (SPEC §4).
#include <iostream>

#include "panohead/cli.hpp"
#include "panohead/config.hpp"

namespace {

struct NeckConfig {
  int period_us = 1000;
  std::string clock;
  std::string can_interface;
  int domain_id = 0;
};

NeckConfig load_config(const std::string& path) {
  auto reader = panohead::config::Reader::from_file(path);
  auto root = reader.root();
  NeckConfig c;
  auto control = root.section("control");
  c.period_us = static_cast<int>(control.integer("period_us", 100, 10000, 1000));
  c.clock = control.text("clock", std::string("realtime"), {"realtime", "lockstep"});
  c.can_interface = root.section("can").text("interface", std::string("vcan0"));
  c.domain_id = static_cast<int>(root.section("dds").integer("domain_id", 0, 232, 0));
  reader.finish();
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  panohead::cli::Parser cli("neck_controller", "panohead neck controller: PID servo of yaw, pitch and roll over CAN; DDS server.");
  cli.option("config", "FILE", "YAML configuration (SPEC §7)", "config/neck_controller.yaml");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      cli.print_help(std::cout);
      return 0;
    }
    if (cli.version_requested()) {
      panohead::cli::print_version(std::cout, "neck_controller");
      return 0;
    }
    const NeckConfig cfg = load_config(*cli.value("config"));
    std::cout << "neck_controller: config " << *cli.value("config") << " ok (period " << cfg.period_us << " us, clock " << cfg.clock
              << ", CAN " << cfg.can_interface << ")\n";
    return 0;
  } catch (const panohead::cli::UsageError& e) {
    std::cerr << "neck_controller: " << e.what() << "\n";
    return 2;
  } catch (const panohead::config::ConfigError& e) {
    std::cerr << "neck_controller: config error: " << e.what() << "\n";
    return 2;
  }
}
