// neck_controller: the real-time 3-axis neck servo server (SPEC §4, §5, issue #5).
// Threads: the control loop (real-time), the DDS server (protocol/dds, non-RT, NeckDdsHandler over
// the lock-free hand-off) and main (start-up commands, status lines, shutdown).
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "panohead/can/socketcan_bus.hpp"
#include "panohead/cli.hpp"
#include "panohead/config.hpp"
#include "panohead/neck/app_config.hpp"
#include "panohead/neck/can_drives.hpp"
#include "panohead/neck/control_loop.hpp"
#include "panohead/neck/dds_handler.hpp"
#include "panohead/neck/gpio_estop.hpp"
#include "panohead/neck/sim_drives.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

using namespace panohead::neck;

bool parse_target_deg(const std::string& s, Vec3& q) {
  std::istringstream in(s);
  char c1 = 0, c2 = 0;
  double y = 0, p = 0, r = 0;
  if (!(in >> y >> c1 >> p >> c2 >> r) || c1 != ',' || c2 != ',') return false;
  q = {deg_to_rad(y), deg_to_rad(p), deg_to_rad(r)};
  return true;
}

void print_status(const LoopSnapshot& s) {
  const Telemetry& t = s.tel;
  std::printf("cycle %llu mode %s homed %d yaw %.3f pitch %.3f roll %.3f deg overruns %llu max_late %.1f us compute %.1f us\n",
              static_cast<unsigned long long>(s.cycles), to_string(t.mode), t.homed ? 1 : 0, rad_to_deg(t.position_rad[0]),
              rad_to_deg(t.position_rad[1]), rad_to_deg(t.position_rad[2]), static_cast<unsigned long long>(s.overruns),
              s.max_lateness_ns / 1e3, s.last_compute_ns / 1e3);
  for (int i = 0; i < t.fault_count; ++i) std::printf("  fault: %s\n", describe(t.faults[i]).c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // status lines reach a log or pipe as they happen
  panohead::cli::Parser cli("neck_controller", "panohead neck controller: PID servo of yaw, pitch and roll over CAN; DDS server.");
  cli.option("config", "FILE", "YAML configuration (SPEC §7)", "config/neck_controller.yaml");
  cli.option("backend", "NAME", "drives: 'can' (SocketCAN, config can.interface) or 'sim' (in-process plant)", "can");
  cli.option("can", "IFACE", "override can.interface");
  cli.option("clock", "MODE", "override control.clock: realtime | lockstep");
  cli.option("dds-domain", "N", "override dds.domain_id (0..232)");
  cli.flag("no-dds", "do not start the DDS server (start-up commands only)");
  cli.option("estop-chip", "CHIP", "override gpio.estop_chip (libgpiod chip name, path or label)");
  cli.option("estop-line", "N", "override gpio.estop_line");
  cli.option("cycles", "N", "stop after N control cycles (default: run until SIGINT/SIGTERM)");
  cli.flag("home", "home and enable at start-up");
  cli.flag("check-config", "validate the configuration, print 'config ok' and exit");
  cli.option("target", "Y,P,R", "after homing, move to this joint target (degrees)");
  cli.option("status-every", "N", "print a status line every N cycles (0: only at exit)", "1000");
  try {
    cli.parse(argc, argv);
    if (cli.answer_help_or_version(std::cout)) return 0;
    NeckConfig cfg = load_config_file(*cli.value("config"));
    if (cli.is_set("clock")) {
      const std::string m = *cli.value("clock");
      if (m != "realtime" && m != "lockstep") throw panohead::cli::UsageError("--clock must be 'realtime' or 'lockstep', got '" + m + "'");
      cfg.app.lockstep = m == "lockstep";
    }
    if (cli.is_set("dds-domain")) cfg.app.dds_domain_id = static_cast<int>(cli.integer("dds-domain", 0, 232));
    if (cli.is_set("estop-chip")) cfg.app.estop_gpio_chip = *cli.value("estop-chip");
    if (cli.is_set("estop-line")) cfg.app.estop_gpio_line = static_cast<int>(cli.integer("estop-line", 0, 1023));
    if (cli.is_set("check-config")) {
      std::cout << "neck_controller: " << *cli.value("config") << ": config ok (period " << cfg.app.period_us << " us, "
                << (cfg.app.lockstep ? "lockstep" : "real time") << ", CAN " << cfg.app.can_interface << ")\n";
      return 0;
    }
    const std::string backend = cli.value_or("backend", "can");
    if (backend != "can" && backend != "sim") throw panohead::cli::UsageError("--backend must be 'can' or 'sim', got '" + backend + "'");
    const std::int64_t max_cycles = cli.is_set("cycles") ? cli.integer("cycles", 0, 1L << 40) : -1;
    const long status_every = cli.integer("status-every", 0, 1L << 30);
    Vec3 target{};
    const bool have_target = cli.is_set("target");
    if (have_target && !parse_target_deg(*cli.value("target"), target))
      throw panohead::cli::UsageError("--target must be Y,P,R in degrees, got '" + *cli.value("target") + "'");

    std::unique_ptr<panohead::can::SocketCanBus> bus;
    std::unique_ptr<DriveInterface> drives;
    AppConfig app = cfg.app;
    if (backend == "sim") {
      panohead::sim::PlantParams p = panohead::sim::PlantParams::defaults();
      p.period_us = app.period_us;
      drives = std::make_unique<SimDrives>(p);
      app.lockstep = false;  // paced by the clock; the in-process plant steps once per exchange
    } else {
      const std::string iface = cli.value_or("can", app.can_interface);
      bus = std::make_unique<panohead::can::SocketCanBus>(iface);
      drives = std::make_unique<CanDrives>(*bus, app.lockstep, app.period_us);
    }
    std::unique_ptr<GpioEstop> estop;
    if (!app.estop_gpio_chip.empty())
      estop = std::make_unique<GpioEstop>(app.estop_gpio_chip, static_cast<unsigned>(app.estop_gpio_line), app.estop_active_low);

    Controller ctl(cfg.controller);
    ControlLoop loop(ctl, *drives, estop.get(), app);
    // A lockstep loop may wait lockstep_timeout_ms for one step: give requests room for a few.
    const int reply_timeout_ms = app.lockstep ? 3 * app.lockstep_timeout_ms + 500 : 1000;
    NeckDdsHandler handler(loop, cfg.controller, reply_timeout_ms);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);

    std::string rt_report;
    std::atomic<bool> rt_started{false};
    std::thread rt([&] {
      rt_report = setup_realtime(app.rt_priority, app.cpu);
      rt_started.store(true);
      loop.run(g_stop, max_cycles);
      g_stop.store(true);
    });
    while (!rt_started.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::printf("neck_controller: backend %s (%s), period %d us, realtime: %s\n", std::string(drives->name()).c_str(),
                app.lockstep ? "lockstep" : "real time", app.period_us, rt_report.c_str());

    // The DDS server: its own thread; a DDS failure stops the process (outputs off via the loop).
    std::unique_ptr<panohead::dds::Server> server;
    std::thread spinner;
    std::string dds_failure;
    if (!cli.is_set("no-dds")) {
      panohead::dds::ServerConfig sc;
      sc.domain_id = static_cast<std::uint32_t>(app.dds_domain_id);
      sc.joint_state_period_ns = 1'000'000'000LL / app.joint_state_rate_hz;
      sc.software_version = "neck_controller";
      try {
        server = std::make_unique<panohead::dds::Server>(sc, handler);
      } catch (const std::exception& e) {
        g_stop.store(true);
        rt.join();
        std::cerr << "neck_controller: DDS: " << e.what() << "\n";
        return 3;
      }
      spinner = std::thread([&] {
        try {
          server->spin();
        } catch (const std::exception& e) {
          dds_failure = e.what();
          g_stop.store(true);
        }
      });
      std::printf("neck_controller: DDS server on domain %d (joint state %d Hz)\n", app.dds_domain_id, app.joint_state_rate_hz);
    }
    std::printf("neck_controller: ready\n");
    std::fflush(stdout);

    auto send = [&](Command::Kind k) {
      Command c;
      c.kind = k;
      const CommandReply r = handler.submit(c);
      std::printf("request %d: %s %s\n", static_cast<int>(k), to_string(r.code), r.message.data());
      return r.code == Result::ok;
    };
    if (cli.is_set("home")) {
      // The drives must have reported for a few cycles before the controller accepts HOME.
      LoopSnapshot first{};
      while (!g_stop.load() && (!loop.snapshot.read(first) || first.cycles < 20)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      if (send(Command::Kind::home)) {
        LoopSnapshot s{};
        while (!g_stop.load() && (!loop.snapshot.read(s) || s.tel.mode == Mode::homing || s.tel.mode == Mode::disabled))
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        std::printf("homing finished: mode %s\n", to_string(s.tel.mode));
        if (have_target && s.tel.mode == Mode::ready) {
          Command c;
          c.kind = Command::Kind::joint_target;
          c.joint_rad = target;
          const CommandReply r = handler.submit(c);
          std::printf("target: %s %s\n", to_string(r.code), r.message.data());
        }
      }
    }
    std::uint64_t last_print = 0;
    LoopSnapshot s{};
    while (!g_stop.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (status_every > 0 && loop.snapshot.read(s) && s.cycles >= last_print + static_cast<std::uint64_t>(status_every)) {
        last_print = s.cycles;
        print_status(s);
      }
    }
    if (server) {
      server->stop();
      spinner.join();
    }
    rt.join();
    if (loop.snapshot.read(s)) print_status(s);
    if (!dds_failure.empty()) {
      std::cerr << "neck_controller: DDS: " << dds_failure << "\n";
      return 3;
    }
    return 0;
  } catch (const panohead::cli::UsageError& e) {
    std::cerr << "neck_controller: " << e.what() << "\n";
    return 2;
  } catch (const panohead::config::ConfigError& e) {
    std::cerr << "neck_controller: config error: " << e.what() << "\n";
    return 2;
  } catch (const panohead::can::OpenError& e) {
    std::cerr << "neck_controller: CAN: " << e.what() << "\n";
    return 3;
  } catch (const GpioError& e) {
    std::cerr << "neck_controller: GPIO: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "neck_controller: " << e.what() << "\n";
    return 1;
  }
}
