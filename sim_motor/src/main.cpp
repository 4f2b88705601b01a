// sim_motor: the simulated neck plant as CAN nodes with a Modbus TCP test bench (SPEC §6, issue #4).
//   sim_motor --config config/sim_motor.yaml --can vcan0 --clock realtime|lockstep --modbus 127.0.0.1:15020
// Exit codes: 0 clean stop (SIGINT/SIGTERM), 2 bad usage, configuration, CAN interface or Modbus address.
#include <sched.h>
#include <sys/mman.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <iostream>
#include <memory>

#include "panohead/can/socketcan_bus.hpp"
#include "panohead/can_protocol.hpp"
#include "panohead/cli.hpp"
#include "panohead/config.hpp"
#include "panohead/sim/bench_server.hpp"
#include "panohead/sim/neck_nodes.hpp"
#include "panohead/sim/runner.hpp"
#include "panohead/sim/sim_config.hpp"

namespace {

std::atomic<bool>* g_stop = nullptr;  // lock-free, so setting it from a signal handler is allowed

extern "C" void on_signal(int) {
  if (g_stop) g_stop->store(true);
}

void apply_realtime(const panohead::sim::RealtimeConfig& rt) {
  if (rt.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    std::cerr << "sim_motor: warning: mlockall failed (" << std::strerror(errno) << "), continuing unlocked\n";
  if (rt.priority > 0) {
    sched_param sp{};
    sp.sched_priority = rt.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
      std::cerr << "sim_motor: warning: SCHED_FIFO " << rt.priority << " refused (" << std::strerror(errno)
                << "), running with normal scheduling\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace panohead;
  cli::Parser cli("sim_motor",
                  "panohead simulated neck: DC motors, gearboxes, differential, encoders and drives as CAN nodes, "
                  "with a Modbus TCP test bench for ground truth and fault injection.");
  cli.option("config", "FILE", "YAML configuration (config/sim_motor.yaml documents every key)", "config/sim_motor.yaml")
      .option("can", "IFACE", "SocketCAN interface", "vcan0")
      .option("clock", "MODE", "realtime (own 1 kHz clock) | lockstep (one step per SYNC frame)", "realtime")
      .option("modbus", "HOST:PORT", "Modbus TCP test-bench address, or 'off'", "127.0.0.1:15020")
      .flag("print-registers", "print the Modbus register map as JSON and exit")
      .flag("check-config", "validate the configuration, print a summary and exit")
      .epilog("Exit codes: 0 stopped by SIGINT/SIGTERM, 2 bad usage / config / CAN interface / Modbus address.");
  sim::SimConfig cfg;
  bool lockstep = false;
  std::string modbus_host;
  int modbus_port = 0;
  try {
    cli.parse(argc, argv);
    if (cli.answer_help_or_version(std::cout)) return 0;
    if (cli.is_set("print-registers")) {
      std::cout << sim::register_map_json();
      return 0;
    }
    const std::string clock = *cli.value("clock");
    if (clock != "realtime" && clock != "lockstep")
      throw cli::UsageError("--clock must be 'realtime' or 'lockstep', got '" + clock + "'");
    lockstep = clock == "lockstep";
    if (*cli.value("modbus") != "off") sim::parse_host_port(*cli.value("modbus"), modbus_host, modbus_port);
    cfg = sim::load_sim_config_file(*cli.value("config"));
    if (cli.is_set("check-config")) {
      std::cout << "sim_motor: " << *cli.value("config") << ": config ok (period " << cfg.plant.period_us << " us)\n";
      return 0;
    }
  } catch (const cli::UsageError& e) {
    std::cerr << "sim_motor: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const config::ConfigError& e) {
    std::cerr << "sim_motor: config error: " << e.what() << "\n";
    return 2;
  } catch (const sim::BenchServerError& e) {
    std::cerr << "sim_motor: " << e.what() << "\n";
    return 2;
  }

  std::unique_ptr<can::SocketCanBus> bus;
  try {
    bus = std::make_unique<can::SocketCanBus>(*cli.value("can"));
  } catch (const can::OpenError& e) {
    std::cerr << "sim_motor: cannot open CAN interface: " << e.what() << "\n";
    return 2;
  }
  namespace id = can::proto::id;
  const can::Filter filters[] = {{id::estop, 0x7FF, false}, {id::sync, 0x7FF, false}, {id::drive_cmd, 0x7FF, false},
                                 {id::drive_config_base, 0x7FC, false}};
  if (bus->set_filters(filters) != can::Status::ok) {
    std::cerr << "sim_motor: cannot set CAN filters on " << bus->name() << " (errno " << bus->last_errno() << ")\n";
    return 2;
  }

  sim::Exchange ex;
  std::unique_ptr<sim::BenchServer> server;
  if (modbus_port > 0) {
    try {
      server = std::make_unique<sim::BenchServer>(modbus_host, modbus_port, ex, cfg.plant.supply.nominal_v);
    } catch (const sim::BenchServerError& e) {
      std::cerr << "sim_motor: " << e.what() << "\n";
      return 2;
    }
  }
  g_stop = &ex.stop;
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  apply_realtime(cfg.realtime);
  sim::NeckNodes nodes(cfg.plant, *bus, lockstep);
  if (server) server->start();
  nodes.start();
  std::cout << "sim_motor: ready on " << bus->name() << ", clock " << (lockstep ? "lockstep" : "realtime")
            << ", period " << cfg.plant.period_us << " us, Modbus "
            << (server ? modbus_host + ":" + std::to_string(modbus_port) : std::string("off")) << std::endl;

  const auto stats = lockstep ? sim::run_lockstep(nodes, *bus, ex, std::cerr) : sim::run_realtime(nodes, *bus, ex, std::cerr);
  if (server) server->stop();
  std::cout << "sim_motor: stopped after " << stats.steps << " steps, " << stats.overruns << " overruns, max wake latency "
            << stats.max_wake_latency_ns / 1000 << " us, " << stats.bus_errors << " bus problems, " << nodes.tx_errors()
            << " send failures" << std::endl;
  return 0;
}
