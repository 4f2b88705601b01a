// panohead_dds_server in-process: a raw C client (generated types, qos.xml) against the Server
// with a recording handler. Checks every error code and that the handler is never called with an
// invalid request.
#include <gtest/gtest.h>

#include <dds/dds.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>
#include <tuple>
#include <vector>

#include "panohead.h"
#include "panohead/dds/qos_profile.hpp"
#include "panohead/dds/server.hpp"

namespace pd = panohead::dds;

namespace {

class Recorder final : public pd::RequestHandler {
 public:
  std::atomic<int> enables{0}, joint_targets{0}, gaze_targets{0}, sets{0}, owner_lost{0};
  std::atomic<bool> throw_on_home{false};
  double k_roll = 0.3;
  pd::Limits limits() const override { return {}; }
  pd::Mode mode() const override { return pd::Mode::ready; }
  pd::Result enable() override {
    ++enables;
    return pd::Result::ok();
  }
  pd::Result disable() override { return pd::Result::ok(); }
  pd::Result home() override {
    if (throw_on_home) throw std::runtime_error("boom");
    return pd::Result::ok();
  }
  pd::Result reset_fault() override { return pd::Result::state("no fault"); }
  pd::Result stop() override { return pd::Result::ok(); }
  pd::Result gaze_target(const pd::GazeCommand&) override {
    ++gaze_targets;
    return pd::Result::ok();
  }
  pd::Result joint_target(const pd::JointCommand& j) override {
    for (double v : j.position_rad) EXPECT_TRUE(std::isfinite(v));
    ++joint_targets;
    return pd::Result::ok();
  }
  std::vector<pd::Parameter> parameters() const override { return {{"k_roll", k_roll, 0.0, 1.0}}; }
  pd::Result set_parameters(std::span<const pd::Parameter> v) override {
    ++sets;
    k_roll = v[0].value;
    return pd::Result::ok();
  }
  void gaze_stream(const std::optional<pd::GazeCommand>&) override {}
  void gaze_stream_deadline_missed() override {}
  void on_owner_lost(const pd::ClientId&) override { ++owner_lost; }
  pd::JointStateSample joint_state() override { return {}; }
  // What status() reports (the StatusChange test switches it while the server spins).
  std::atomic<int> status_mode{static_cast<int>(pd::Mode::ready)};
  std::atomic<bool> status_homed{false};
  std::atomic<std::int64_t> status_stamp_ns{0};
  pd::StatusSample status() override {
    pd::StatusSample s;
    s.stamp_ns = status_stamp_ns;
    s.mode = static_cast<pd::Mode>(status_mode.load());
    s.homed = status_homed;
    return s;
  }
};

// Minimal C client on the generated types.
class RawClient {
 public:
  RawClient(std::uint32_t domain, std::uint8_t id_byte) {
    std::memset(id_, id_byte, sizeof id_);
    const auto q = pd::QosProfiles::from_file(pd::default_qos_file());
    pp_ = dds_create_participant(domain, nullptr, nullptr);
    auto qreq = pd::to_dds_qos(q.profile(panohead_TOPIC_REQUEST));
    auto qrep = pd::to_dds_qos(q.profile(panohead_TOPIC_REPLY));
    const dds_entity_t treq = dds_create_topic(pp_, &panohead_Request_desc, panohead_TOPIC_REQUEST, qreq.get(), nullptr);
    const dds_entity_t trep = dds_create_topic(pp_, &panohead_Reply_desc, panohead_TOPIC_REPLY, qrep.get(), nullptr);
    w_ = dds_create_writer(pp_, treq, qreq.get(), nullptr);
    r_ = dds_create_reader(pp_, trep, qrep.get(), nullptr);
    ws_ = dds_create_waitset(pp_);
    dds_waitset_attach(ws_, dds_create_readcondition(r_, DDS_ANY_STATE), 0);
  }
  ~RawClient() { dds_delete(pp_); }
  bool wait_matched(int timeout_ms) {
    for (int i = 0; i < timeout_ms / 10; ++i) {
      dds_publication_matched_status_t st;
      if (dds_get_publication_matched_status(w_, &st) == DDS_RETCODE_OK && st.current_count > 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  panohead_Request make(std::uint16_t kind) {
    panohead_Request r{};
    std::memcpy(r.client_id, id_, 16);
    std::memcpy(r.header.client_id, id_, 16);
    r.header.sequence_number = ++seq_;
    r.header.version_major = panohead_PROTOCOL_VERSION_MAJOR;
    r.kind = kind;
    return r;
  }
  // Sends and waits for the correlated reply; code -1 on timeout.
  int call(const panohead_Request& rq, std::string* message = nullptr) {
    if (dds_write(w_, &rq) != DDS_RETCODE_OK) return -2;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (std::chrono::steady_clock::now() < end) {
      dds_waitset_wait(ws_, nullptr, 0, DDS_MSECS(100));
      void* samples[8] = {};
      dds_sample_info_t infos[8];
      const int n = dds_take(r_, samples, infos, 8, 8);
      int code = -1;
      for (int i = 0; i < n; ++i) {
        const auto* rep = static_cast<const panohead_Reply*>(samples[i]);
        if (infos[i].valid_data && std::memcmp(rep->client_id, rq.header.client_id, 16) == 0 &&
            rep->sequence_number == rq.header.sequence_number) {
          code = rep->code;
          if (message) *message = rep->message;
        }
      }
      if (n > 0) dds_return_loan(r_, samples, n);
      if (code >= 0) return code;
    }
    return -1;
  }
  int call(std::uint16_t kind) { return call(make(kind)); }

 private:
  std::uint8_t id_[16];
  std::uint32_t seq_ = 0;
  dds_entity_t pp_, w_, r_, ws_;
};

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("CYCLONEDDS_URI", "file://" PANOHEAD_SOURCE_DIR "/protocol/dds/cyclonedds-localhost.xml", 1);
    domain_ = static_cast<std::uint32_t>(1 + getpid() % 200);
    pd::ServerConfig cfg;
    cfg.domain_id = domain_;
    server_ = std::make_unique<pd::Server>(cfg, handler_);
    thread_ = std::thread([this] { server_->spin(); });
  }
  void TearDown() override {
    server_->stop();
    thread_.join();
  }
  Recorder handler_;
  std::uint32_t domain_ = 0;
  std::unique_ptr<pd::Server> server_;
  std::thread thread_;
};

TEST_F(ServerTest, EveryErrorCodeAndNoInvalidCallReachesTheHandler) {
  RawClient a(domain_, 0xA1), b(domain_, 0xB2);
  ASSERT_TRUE(a.wait_matched(5000));
  ASSERT_TRUE(b.wait_matched(5000));

  EXPECT_EQ(a.call(panohead_REQ_ENABLE), panohead_REJECTED_STATE);  // nobody owns control
  auto v2 = a.make(panohead_REQ_ENABLE);
  v2.header.version_major = 2;
  std::string msg;
  EXPECT_EQ(a.call(v2, &msg), panohead_VERSION_MISMATCH);
  EXPECT_NE(msg.find("1.0"), std::string::npos) << msg;
  EXPECT_EQ(a.call(999), panohead_UNKNOWN);
  auto nil = a.make(panohead_REQ_TAKE_CONTROL);
  std::memset(nil.header.client_id, 0, 16);
  std::memset(nil.client_id, 0, 16);
  EXPECT_EQ(a.call(nil), panohead_REJECTED_INVALID);

  EXPECT_EQ(a.call(panohead_REQ_TAKE_CONTROL), panohead_OK);
  EXPECT_EQ(server_->owner().value()[0], 0xA1);
  EXPECT_EQ(b.call(panohead_REQ_TAKE_CONTROL), panohead_BUSY);
  EXPECT_EQ(b.call(panohead_REQ_ENABLE), panohead_BUSY);
  EXPECT_EQ(b.call(panohead_REQ_STOP), panohead_OK);           // safety: any client
  EXPECT_EQ(b.call(panohead_REQ_GET_PARAMETERS), panohead_OK);  // monitoring: any client
  EXPECT_EQ(a.call(panohead_REQ_ENABLE), panohead_OK);

  auto j = a.make(panohead_REQ_JOINT_TARGET);
  j.joint.position_rad[1] = 0.8;  // pitch beyond 40 deg
  EXPECT_EQ(a.call(j, &msg), panohead_REJECTED_RANGE);
  EXPECT_NE(msg.find("pitch"), std::string::npos) << msg;
  j = a.make(panohead_REQ_JOINT_TARGET);
  j.joint.position_rad[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(a.call(j), panohead_REJECTED_RANGE);
  j = a.make(panohead_REQ_JOINT_TARGET);
  j.joint.position_rad[2] = 0.5;
  EXPECT_EQ(a.call(j), panohead_OK);
  auto g = a.make(panohead_REQ_GAZE_TARGET);
  g.gaze.elevation_rad = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(a.call(g), panohead_REJECTED_RANGE);

  panohead_Parameter p{};
  std::strcpy(p.name, "k_roll");
  p.value = 1.5;
  auto s = a.make(panohead_REQ_SET_PARAMETERS);
  s.parameters._buffer = &p;
  s.parameters._length = s.parameters._maximum = 1;
  EXPECT_EQ(a.call(s), panohead_REJECTED_RANGE);
  std::strcpy(p.name, "k_rol");
  s = a.make(panohead_REQ_SET_PARAMETERS);
  s.parameters._buffer = &p;
  s.parameters._length = s.parameters._maximum = 1;
  EXPECT_EQ(a.call(s), panohead_REJECTED_INVALID);
  std::strcpy(p.name, "k_roll");
  p.value = 0.75;
  s = a.make(panohead_REQ_SET_PARAMETERS);
  s.parameters._buffer = &p;
  s.parameters._length = s.parameters._maximum = 1;
  EXPECT_EQ(a.call(s), panohead_OK);

  handler_.throw_on_home = true;
  EXPECT_EQ(a.call(a.make(panohead_REQ_HOME), &msg), panohead_INTERNAL);
  EXPECT_NE(msg.find("boom"), std::string::npos) << msg;

  EXPECT_EQ(b.call(panohead_REQ_RELEASE_CONTROL), panohead_REJECTED_STATE);
  EXPECT_EQ(a.call(panohead_REQ_RELEASE_CONTROL), panohead_OK);
  EXPECT_FALSE(server_->owner().has_value());

  EXPECT_EQ(handler_.enables, 1);
  EXPECT_EQ(handler_.joint_targets, 1);
  EXPECT_EQ(handler_.gaze_targets, 0);
  EXPECT_EQ(handler_.sets, 1);
  EXPECT_EQ(handler_.k_roll, 0.75);
  // Counters are bumped just after dds_write, so the last reply can overtake its own count.
  for (int i = 0; i < 100 && server_->stats().replies < server_->stats().requests; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(server_->stats().requests, 20u);
  EXPECT_EQ(server_->stats().replies, 20u);
}

TEST_F(ServerTest, OwnerVanishingIsReported) {
  {
    RawClient a(domain_, 0xC3);
    ASSERT_TRUE(a.wait_matched(5000));
    ASSERT_EQ(a.call(panohead_REQ_TAKE_CONTROL), panohead_OK);
  }  // participant deleted without RELEASE_CONTROL
  for (int i = 0; i < 300 && handler_.owner_lost == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(handler_.owner_lost, 1);
  EXPECT_FALSE(server_->owner().has_value());
}

TEST(ServerStatusTest, AChangeIsPublishedWithTheNextJointStateNotAtTheStatusPeriod) {
  setenv("CYCLONEDDS_URI", "file://" PANOHEAD_SOURCE_DIR "/protocol/dds/cyclonedds-localhost.xml", 1);
  Recorder h;
  pd::ServerConfig cfg;
  cfg.domain_id = static_cast<std::uint32_t>(1 + (getpid() + 101) % 200);
  cfg.status_period_ns = 60'000'000'000;  // a minute: only the first status and changes arrive here
  pd::Server server(cfg, h);
  std::thread spin([&] { server.spin(); });
  const auto q = pd::QosProfiles::from_file(pd::default_qos_file());
  const dds_entity_t pp = dds_create_participant(cfg.domain_id, nullptr, nullptr);
  ASSERT_GT(pp, 0);
  auto qs = pd::to_dds_qos(q.profile(panohead_TOPIC_STATUS));
  const dds_entity_t topic = dds_create_topic(pp, &panohead_Status_desc, panohead_TOPIC_STATUS, qs.get(), nullptr);
  ASSERT_GT(topic, 0);
  const dds_entity_t reader = dds_create_reader(pp, topic, qs.get(), nullptr);
  ASSERT_GT(reader, 0);
  // Statuses taken within `ms`: (mode, homed, stamp) of each.
  auto take_for = [&](int ms) {
    std::vector<std::tuple<int, bool, std::int64_t>> got;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < end) {
      void* samples[4] = {};
      dds_sample_info_t infos[4];
      const int n = dds_take(reader, samples, infos, 4, 4);
      for (int i = 0; i < n; ++i)
        if (infos[i].valid_data) {
          const auto* st = static_cast<const panohead_Status*>(samples[i]);
          got.emplace_back(static_cast<int>(st->mode), st->homed, st->stamp_ns);
        }
      if (n > 0) dds_return_loan(reader, samples, n);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return got;
  };
  const auto first = take_for(2000);  // the one published at start (transient local)
  ASSERT_FALSE(first.empty());
  EXPECT_EQ(std::get<0>(first.back()), panohead_READY);
  EXPECT_TRUE(take_for(300).empty()) << "nothing changed: nothing published";
  h.status_stamp_ns = 4242;
  h.status_mode = static_cast<int>(pd::Mode::fault);
  const auto after = take_for(1000);  // well inside the minute
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(std::get<0>(after[0]), panohead_FAULT);
  EXPECT_EQ(std::get<2>(after[0]), 4242);
  h.status_homed = true;
  const auto homed = take_for(1000);
  ASSERT_EQ(homed.size(), 1u);
  EXPECT_TRUE(std::get<1>(homed[0]));
  server.stop();
  spin.join();
  dds_delete(pp);
}

TEST(ServerConfigTest, RejectsBadConfig) {
  Recorder h;
  pd::ServerConfig cfg;
  cfg.domain_id = 500;
  EXPECT_THROW(pd::Server(cfg, h), pd::ServerError);
  cfg.domain_id = 0;
  cfg.qos_file = "/nonexistent/qos.xml";
  try {
    pd::Server s(cfg, h);
    ADD_FAILURE() << "accepted a missing QoS file";
  } catch (const pd::ServerError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/qos.xml"), std::string::npos);
  }
}

}  // namespace
