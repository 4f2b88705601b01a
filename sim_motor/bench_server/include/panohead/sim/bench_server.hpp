#pragma once
// Modbus TCP test-bench server (libmodbus) on its own thread: serves ground truth from, and
// writes fault injection into, the plant's Exchange (register_map.hpp). Several clients may be
// connected at once. Writes outside a register's range are refused with exception 3 (illegal
// data value) and change nothing.
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "panohead/sim/injection.hpp"
#include "panohead/sim/runner.hpp"

namespace panohead::sim {

class BenchServerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class BenchServer {
 public:
  // Listens at once; throws BenchServerError naming the address and the reason.
  BenchServer(const std::string& host, int port, Exchange& ex, double supply_nominal_v);
  ~BenchServer();
  BenchServer(const BenchServer&) = delete;
  BenchServer& operator=(const BenchServer&) = delete;
  void start();
  void stop();
  int port() const { return port_; }

 private:
  struct Impl;
  void run();
  std::unique_ptr<Impl> impl_;
  Exchange& ex_;
  int port_;
  std::thread thread_;
};

// Parses "HOST:PORT" (IPv4 dotted host); throws BenchServerError on bad syntax or port range.
void parse_host_port(const std::string& text, std::string& host, int& port);

// The register map as JSON (for `sim_motor --print-registers` and the Python client's check).
std::string register_map_json();

// Applies register values to an Injection (pure, used by the server and its tests). Returns ""
// or the name of the first out-of-range register.
std::string injection_from_registers(const std::uint16_t* holding, int count, double supply_nominal_v,
                                     Injection& out);

}  // namespace panohead::sim
