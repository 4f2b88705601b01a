// can_peer: a small SocketCAN peer for the HIL suite and for people at a terminal.
//   can_peer echo --can vcan0 [--count N] [--timeout-ms T]   reply to each frame with id+1, same data
//   can_peer send --can vcan0 --id 0x123 --data DEADBEEF [--count N] [--extended]
//   can_peer recv --can vcan0 [--count N] [--timeout-ms T] [--filter ID:MASK]
// Received frames are printed one per line: "<id hex> [<dlc>] <data hex> stamp=<source>" or
// "ERROR class=0x..." for error frames. Exit codes: 0 ok, 1 timeout, 2 usage or interface error.
#include <cstdio>
#include <iostream>
#include <string>

#include "panohead/can/socketcan_bus.hpp"
#include "panohead/cli.hpp"

namespace {

using panohead::can::Frame;
using panohead::can::Status;

const char* stamp_name(Frame::StampSource s) {
  switch (s) {
    case Frame::StampSource::hardware: return "hardware";
    case Frame::StampSource::kernel: return "kernel";
    case Frame::StampSource::user: return "user";
    case Frame::StampSource::none: return "none";
  }
  return "?";
}

void print_frame(const Frame& f) {
  if (f.error) {
    std::printf("ERROR class=0x%08X\n", f.id);
  } else {
    std::printf(f.extended ? "%08X [%u]" : "%03X [%u]", f.id, f.dlc);
    for (unsigned i = 0; i < f.dlc; ++i) std::printf(i ? " %02X" : " %02X", f.data[i]);
    std::printf(" stamp=%s\n", stamp_name(f.stamp_source));
  }
  std::fflush(stdout);
}

std::uint32_t parse_u32(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  unsigned long v = 0;
  try {
    v = std::stoul(text, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || v > 0x1FFFFFFFul) throw panohead::cli::UsageError(what + " '" + text + "' is not a valid CAN id");
  return static_cast<std::uint32_t>(v);
}

Frame parse_data(const std::string& hex, std::uint32_t id, bool extended) {
  Frame f;
  f.id = id;
  f.extended = extended;
  if (hex.size() % 2 != 0 || hex.size() > 16) throw panohead::cli::UsageError("--data must be 0..8 bytes of hex, got '" + hex + "'");
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    f.data[i / 2] = static_cast<std::uint8_t>(parse_u32("0x" + hex.substr(i, 2), "--data byte"));
  }
  f.dlc = static_cast<std::uint8_t>(hex.size() / 2);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  panohead::cli::Parser cli("can_peer", "SocketCAN test peer: echo, send or receive classic CAN frames.");
  cli.positional("MODE", "echo | send | recv")
      .option("can", "IFACE", "SocketCAN interface", "vcan0")
      .option("count", "N", "frames to handle (0 = forever)", "1")
      .option("timeout-ms", "T", "give up after T ms without a frame", "5000")
      .option("id", "ID", "identifier to send (decimal or 0x hex)")
      .option("data", "HEX", "payload to send, e.g. DEADBEEF", "")
      .option("filter", "ID:MASK", "receive only matching frames")
      .flag("extended", "send 29-bit identifiers");
  try {
    cli.parse(argc, argv);
    if (cli.answer_help_or_version(std::cout)) return 0;
    if (cli.positionals().size() != 1) throw panohead::cli::UsageError("expected one MODE (echo, send or recv)");
    const std::string mode = cli.positionals()[0];
    const long long count = cli.integer("count", 0, 1'000'000'000);
    const std::chrono::milliseconds timeout{cli.integer("timeout-ms", 0, 86'400'000)};
    panohead::can::SocketCanBus bus(cli.value_or("can", "vcan0"));
    if (auto flt = cli.value("filter")) {
      const auto colon = flt->find(':');
      if (colon == std::string::npos) throw panohead::cli::UsageError("--filter must be ID:MASK");
      panohead::can::Filter f{parse_u32(flt->substr(0, colon), "--filter id"), parse_u32(flt->substr(colon + 1), "--filter mask"),
                              cli.is_set("extended")};
      if (bus.set_filters({&f, 1}) != Status::ok) throw std::runtime_error("cannot set filter");
    }
    if (mode == "send") {
      if (!cli.value("id")) throw panohead::cli::UsageError("send needs --id");
      const Frame f = parse_data(cli.value_or("data", ""), parse_u32(*cli.value("id"), "--id"), cli.is_set("extended"));
      for (long long i = 0; i < std::max(count, 1LL); ++i) {
        const Status s = bus.send(f);
        if (s != Status::ok) {
          std::cerr << "can_peer: send on " << bus.name() << " failed: " << panohead::can::to_string(s) << "\n";
          return 2;
        }
      }
      return 0;
    }
    if (mode != "echo" && mode != "recv") throw panohead::cli::UsageError("unknown MODE '" + mode + "'");
    for (long long handled = 0; count == 0 || handled < count;) {
      Frame f;
      const Status s = bus.receive(f, std::chrono::duration_cast<std::chrono::microseconds>(timeout));
      if (s == Status::timeout) {
        std::cerr << "can_peer: no frame on " << bus.name() << " within " << timeout.count() << " ms\n";
        return 1;
      }
      if (s != Status::ok) {
        std::cerr << "can_peer: receive on " << bus.name() << " failed: " << panohead::can::to_string(s) << "\n";
        return 2;
      }
      print_frame(f);
      ++handled;
      if (mode == "echo" && !f.error) {
        Frame reply = f;
        reply.id = (f.id + 1) & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
        if (bus.send(reply) != Status::ok) {
          std::cerr << "can_peer: echo send failed\n";
          return 2;
        }
      }
    }
    return 0;
  } catch (const panohead::cli::UsageError& e) {
    std::cerr << "can_peer: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "can_peer: " << e.what() << "\n";
    return 2;
  }
}
