// bench_dds_request [N]: round-trip latency of N requests (default 2000), printed as JSON. Client,
// server and echo live in one process (Cyclone delivers between local participants without the
// network stack), so this is the protocol + DDS cost, not the Ethernet latency.
//   server:   client -> panohead_request -> Server (validate, dispatch, reply) -> panohead_reply
//   baseline: the same Request/Reply types and QoS through a bare echo thread (take, write) —
//             the DDS transport cost alone, measured in the same run.
#include <dds/dds.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "panohead.h"
#include "panohead/dds/qos_profile.hpp"
#include "panohead/dds/server.hpp"

namespace pd = panohead::dds;

namespace {

class NullHandler final : public pd::RequestHandler {
 public:
  pd::Limits limits() const override { return {}; }
  pd::Mode mode() const override { return pd::Mode::ready; }
  pd::Result enable() override { return pd::Result::ok(); }
  pd::Result disable() override { return pd::Result::ok(); }
  pd::Result home() override { return pd::Result::ok(); }
  pd::Result reset_fault() override { return pd::Result::ok(); }
  pd::Result stop() override { return pd::Result::ok(); }
  pd::Result gaze_target(const pd::GazeCommand&) override { return pd::Result::ok(); }
  pd::Result joint_target(const pd::JointCommand&) override { return pd::Result::ok(); }
  std::vector<pd::Parameter> parameters() const override { return {}; }
  pd::Result set_parameters(std::span<const pd::Parameter>) override { return pd::Result::ok(); }
  void gaze_stream(const std::optional<pd::GazeCommand>&) override {}
  void gaze_stream_deadline_missed() override {}
  void on_owner_lost(const pd::ClientId&) override {}
  pd::JointStateSample joint_state() override { return {}; }
  pd::StatusSample status() override { return {}; }
};

struct Endpoint {
  dds_entity_t writer = 0, reader = 0, waitset = 0;
};

// Writer of `wtopic`, reader of `rtopic` (with a waitset on its data).
Endpoint make_endpoint(dds_entity_t pp, const pd::QosProfiles& q, const dds_topic_descriptor_t* wdesc, const char* wtopic,
                       const dds_topic_descriptor_t* rdesc, const char* rtopic, const char* wprofile, const char* rprofile) {
  auto wq = pd::to_dds_qos(q.profile(wprofile));
  auto rq = pd::to_dds_qos(q.profile(rprofile));
  Endpoint e;
  e.writer = dds_create_writer(pp, dds_create_topic(pp, wdesc, wtopic, wq.get(), nullptr), wq.get(), nullptr);
  e.reader = dds_create_reader(pp, dds_create_topic(pp, rdesc, rtopic, rq.get(), nullptr), rq.get(), nullptr);
  e.waitset = dds_create_waitset(pp);
  dds_waitset_attach(e.waitset, dds_create_readcondition(e.reader, DDS_ANY_STATE), 0);
  if (e.writer < 0 || e.reader < 0 || e.waitset < 0) {
    std::fprintf(stderr, "bench_dds_request: entity creation failed\n");
    std::exit(1);
  }
  return e;
}

bool wait_matched(dds_entity_t writer) {
  for (int i = 0; i < 500; ++i) {
    dds_publication_matched_status_t st;
    if (dds_get_publication_matched_status(writer, &st) == DDS_RETCODE_OK && st.current_count > 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// One request -> reply round trip in ns, or -1 on timeout.
std::int64_t round_trip(const Endpoint& c, panohead_Request& rq) {
  ++rq.header.sequence_number;
  const auto t0 = std::chrono::steady_clock::now();
  if (dds_write(c.writer, &rq) != DDS_RETCODE_OK) return -1;
  for (int tries = 0; tries < 100; ++tries) {
    dds_waitset_wait(c.waitset, nullptr, 0, DDS_MSECS(50));
    void* samples[4] = {};
    dds_sample_info_t infos[4];
    const int n = dds_take(c.reader, samples, infos, 4, 4);
    bool got = false;
    for (int i = 0; i < n; ++i)
      got = got || (infos[i].valid_data && static_cast<panohead_Reply*>(samples[i])->sequence_number == rq.header.sequence_number);
    if (n > 0) dds_return_loan(c.reader, samples, n);
    if (got) return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
  }
  return -1;
}

struct Summary {
  double median_us, p99_us, max_us;
};
Summary summarize(std::vector<std::int64_t> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return static_cast<double>(v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]) / 1e3; };
  return {at(0.5), at(0.99), static_cast<double>(v.back()) / 1e3};
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::max(10, std::atoi(argv[1])) : 2000;
  setenv("CYCLONEDDS_URI", "file://" PANOHEAD_SOURCE_DIR "/protocol/dds/cyclonedds-localhost.xml", 0);
  const auto domain = static_cast<std::uint32_t>(1 + getpid() % 200);
  const auto q = pd::QosProfiles::from_file(pd::default_qos_file());

  NullHandler handler;
  pd::ServerConfig cfg;
  cfg.domain_id = domain;
  cfg.joint_state_period_ns = 10'000'000;
  pd::Server server(cfg, handler);
  std::thread spin([&] { server.spin(); });

  const dds_entity_t pp = dds_create_participant(domain, nullptr, nullptr);
  const Endpoint client = make_endpoint(pp, q, &panohead_Request_desc, panohead_TOPIC_REQUEST, &panohead_Reply_desc,
                                        panohead_TOPIC_REPLY, panohead_TOPIC_REQUEST, panohead_TOPIC_REPLY);
  // Baseline: bare echo on other topic names with the same types and QoS.
  const Endpoint bclient = make_endpoint(pp, q, &panohead_Request_desc, "bench_ping", &panohead_Reply_desc, "bench_pong",
                                         panohead_TOPIC_REQUEST, panohead_TOPIC_REPLY);
  const dds_entity_t epp = dds_create_participant(domain, nullptr, nullptr);
  const Endpoint echo = make_endpoint(epp, q, &panohead_Reply_desc, "bench_pong", &panohead_Request_desc, "bench_ping",
                                      panohead_TOPIC_REPLY, panohead_TOPIC_REQUEST);
  std::atomic<bool> stop{false};
  std::thread echo_thread([&] {
    while (!stop) {
      dds_waitset_wait(echo.waitset, nullptr, 0, DDS_MSECS(50));
      void* samples[4] = {};
      dds_sample_info_t infos[4];
      const int k = dds_take(echo.reader, samples, infos, 4, 4);
      for (int i = 0; i < k; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* rq = static_cast<const panohead_Request*>(samples[i]);
        panohead_Reply rep{};
        std::memcpy(rep.client_id, rq->client_id, 16);
        rep.sequence_number = rq->header.sequence_number;
        rep.request_kind = rq->kind;
        dds_write(echo.writer, &rep);
      }
      if (k > 0) dds_return_loan(echo.reader, samples, k);
    }
  });

  if (!wait_matched(client.writer) || !wait_matched(bclient.writer) || !wait_matched(echo.writer)) {
    std::fprintf(stderr, "bench_dds_request: no match within 5 s\n");
    return 1;
  }
  panohead_Request rq{};
  std::memset(rq.client_id, 0x5A, 16);
  std::memcpy(rq.header.client_id, rq.client_id, 16);
  rq.header.version_major = panohead_PROTOCOL_VERSION_MAJOR;
  rq.kind = panohead_REQ_STOP;

  std::vector<std::int64_t> srv, base;
  srv.reserve(static_cast<std::size_t>(n));
  base.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < 50; ++i) {  // warm-up
    round_trip(client, rq);
    round_trip(bclient, rq);
  }
  int timeouts = 0;
  for (int i = 0; i < n; ++i) {  // interleaved so both see the same host noise
    const auto a = round_trip(client, rq);
    const auto b = round_trip(bclient, rq);
    if (a < 0 || b < 0) {
      ++timeouts;
      continue;
    }
    srv.push_back(a);
    base.push_back(b);
  }
  stop = true;
  echo_thread.join();
  server.stop();
  spin.join();
  dds_delete(pp);
  dds_delete(epp);
  if (srv.empty()) {
    std::fprintf(stderr, "bench_dds_request: every request timed out\n");
    return 1;
  }
  const Summary s = summarize(srv), b = summarize(base);
  std::printf(
      "{\"bench\": \"dds_request_round_trip\", \"unit\": \"us\", \"samples\": %zu, \"timeouts\": %d,\n"
      " \"server\": {\"median\": %.1f, \"p99\": %.1f, \"max\": %.1f},\n"
      " \"baseline_bare_dds_echo\": {\"median\": %.1f, \"p99\": %.1f, \"max\": %.1f},\n"
      " \"median\": %.1f, \"p99\": %.1f, \"max\": %.1f, \"baseline\": %.1f}\n",
      srv.size(), timeouts, s.median_us, s.p99_us, s.max_us, b.median_us, b.p99_us, b.max_us, s.median_us, s.p99_us, s.max_us,
      b.median_us);
  return timeouts == 0 ? 0 : 1;
}
