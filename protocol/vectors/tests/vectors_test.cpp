// C++ side of the shared vectors (protocol/vectors/*.yaml); the Python side is
// protocol/tests/test_vectors.py. CAN: panohead_can_protocol decodes every frame to the listed
// signals or error, and re-encodes valid ones to the same bytes. DDS: Cyclone's own serializer
// (serdata of the idlc-generated type) reads every CDR sample to the listed values and writes
// it back byte for byte; a truncated sample is refused.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "panohead.h"
#include "panohead/can_protocol.hpp"

namespace proto = panohead::can::proto;
using panohead::can::Frame;

namespace {

std::vector<std::uint8_t> unhex(const std::string& s) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < s.size(); i += 2) out.push_back(static_cast<std::uint8_t>(std::stoul(s.substr(i, 2), nullptr, 16)));
  return out;
}

std::string hex(const std::vector<std::uint8_t>& v) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (auto b : v) {
    s += d[b >> 4];
    s += d[b & 15];
  }
  return s;
}

YAML::Node load(const char* file) { return YAML::LoadFile(std::string(PANOHEAD_VECTORS_DIR) + "/" + file); }

using Signals = std::map<std::string, double>;

// Decodes any frame by its id; fills the DBC signal names; re-encodes into `again`.
proto::Result decode_any(const Frame& f, Signals& s, Frame& again) {
  proto::Node node{};
  auto b = [](bool v) { return v ? 1.0 : 0.0; };
  switch (proto::kind_of(f.id, &node)) {
    case proto::Kind::estop: {
      proto::Estop m;
      auto r = proto::decode(f, m);
      if (r != proto::Result::ok) return r;
      s = {{"counter", m.counter}, {"active", b(m.active)}, {"source", static_cast<double>(m.source)}};
      return proto::encode(m, again);
    }
    case proto::Kind::sync: {
      proto::Sync m;
      auto r = proto::decode(f, m);
      if (r != proto::Result::ok) return r;
      s = {{"step", m.step}};
      return proto::encode(m, again);
    }
    case proto::Kind::drive_cmd: {
      proto::DriveCmd m;
      auto r = proto::decode(f, m);
      if (r != proto::Result::ok) return r;
      s = {{"counter", m.counter}, {"enable_yaw", b(m.enable[0])}, {"enable_a", b(m.enable[1])}, {"enable_b", b(m.enable[2])},
           {"clear_fault", b(m.clear_fault)}, {"voltage_yaw", m.voltage_v[0]}, {"voltage_a", m.voltage_v[1]}, {"voltage_b", m.voltage_v[2]}};
      return proto::encode(m, again);
    }
    case proto::Kind::drive_config: {
      proto::DriveConfig m;
      auto r = proto::decode(f, m);
      if (r != proto::Result::ok) return r;
      s = {{"counter", m.counter}, {"mode", static_cast<double>(m.mode)}, {"current_limit", m.current_limit_a}};
      return proto::encode(m, again);
    }
    case proto::Kind::drive_fb: {
      proto::DriveFeedback m;
      auto r = proto::decode(f, m);
      if (r != proto::Result::ok) return r;
      s = {{"counter", m.counter}, {"state", static_cast<double>(m.state)}, {"stop_pos", b(m.stop_pos)}, {"stop_neg", b(m.stop_neg)},
           {"encoder_count", m.encoder_count}};
      return proto::encode(m, again);
    }
    case proto::Kind::drive_status: {
      proto::DriveStatus m;
      auto r = proto::decode(f, m);
      if (r != proto::Result::ok) return r;
      s = {{"counter", m.counter}, {"index_valid", b(m.index_valid)}, {"current", m.current_a}, {"index_latch", m.index_latch},
           {"supply_voltage", m.supply_voltage_v}, {"faults", m.faults}};
      return proto::encode(m, again);
    }
    case proto::Kind::heartbeat: {
      proto::Heartbeat m;
      auto r = proto::decode(f, m);
      if (r != proto::Result::ok) return r;
      s = {{"state", static_cast<double>(m.state)}};
      return proto::encode(m, again);
    }
    case proto::Kind::unknown: break;
  }
  return proto::Result::wrong_id;
}

std::string result_name(proto::Result r) {
  switch (r) {
    case proto::Result::ok: return "ok";
    case proto::Result::not_data_frame: return "not_data_frame";
    case proto::Result::wrong_id: return "wrong_id";
    case proto::Result::wrong_dlc: return "wrong_dlc";
    case proto::Result::bad_crc: return "bad_crc";
    case proto::Result::out_of_range: return "out_of_range";
  }
  return "?";
}

TEST(CanVectors, EveryFrame) {
  const YAML::Node doc = load("can_frames.yaml");
  ASSERT_GT(doc["frames"].size(), 20u);
  for (const auto& v : doc["frames"]) {
    const std::string name = v["name"].as<std::string>();
    SCOPED_TRACE(name);
    const auto data = unhex(v["data"].as<std::string>());
    Frame f;
    f.id = v["id"].as<std::uint32_t>();
    f.dlc = static_cast<std::uint8_t>(data.size());
    std::memcpy(f.data.data(), data.data(), data.size());
    Signals got;
    Frame again;
    const proto::Result r = decode_any(f, got, again);
    ASSERT_EQ(result_name(r), v["result"].as<std::string>());
    if (r != proto::Result::ok) continue;
    for (const auto& kv : v["signals"]) {
      const std::string sig = kv.first.as<std::string>();
      ASSERT_TRUE(got.count(sig)) << sig;
      EXPECT_NEAR(got[sig], kv.second.as<double>(), 1e-9) << sig;
    }
    EXPECT_EQ(got.size(), v["signals"].size());
    EXPECT_EQ(again.id, f.id);
    EXPECT_EQ(hex(std::vector<std::uint8_t>(again.data.begin(), again.data.begin() + again.dlc)), v["data"].as<std::string>());
  }
}

TEST(CanVectors, E2eSequences) {
  const YAML::Node doc = load("can_frames.yaml");
  for (const auto& seq : doc["e2e_sequences"]) {
    SCOPED_TRACE(seq["name"].as<std::string>());
    proto::E2eChecker chk;
    ASSERT_EQ(seq["frames"].size(), seq["expect"].size());
    for (std::size_t i = 0; i < seq["frames"].size(); ++i) {
      const auto data = unhex(seq["frames"][i].as<std::string>());
      Frame f;
      f.id = seq["id"].as<std::uint32_t>();
      f.dlc = static_cast<std::uint8_t>(data.size());
      std::memcpy(f.data.data(), data.data(), data.size());
      const auto st = chk.check(f);
      const std::string want = seq["expect"][i].as<std::string>();
      if (want == "bad_crc") {
        EXPECT_FALSE(st.crc_ok) << i;
        continue;
      }
      ASSERT_TRUE(st.crc_ok) << i;
      const auto colon = want.find(':');
      EXPECT_EQ(proto::to_string(st.counter), want.substr(0, colon)) << i;
      EXPECT_EQ(st.lost_frames, colon == std::string::npos ? 0 : std::stoi(want.substr(colon + 1))) << i;
    }
  }
}

// ---- DDS ----

// Serializer of one generated type through Cyclone's serdata (the code path dds_write uses).
class Cdr {
 public:
  explicit Cdr(const dds_topic_descriptor_t* desc) : desc_(desc) {
    pp_ = dds_create_participant(DDS_DOMAIN_DEFAULT, nullptr, nullptr);
    if (pp_ < 0) return;
    const std::string topic_name = std::string("vectors_") + desc->m_typename;
    std::string safe;
    for (char c : topic_name) safe += (c == ':') ? '_' : c;
    topic_ = dds_create_topic(pp_, desc, safe.c_str(), nullptr, nullptr);
    // One local write/take gives a serdata whose type is the topic's sertype.
    dds_qos_t* q = dds_create_qos();
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    writer_ = dds_create_writer(pp_, topic_, q, nullptr);
    reader_ = dds_create_reader(pp_, topic_, q, nullptr);
    dds_delete_qos(q);
    void* sample = dds_alloc(desc->m_size);
    std::memset(sample, 0, desc->m_size);
    dds_write(writer_, sample);
    dds_sample_free(sample, desc, DDS_FREE_ALL);
    struct ddsi_serdata* sd = nullptr;
    dds_sample_info_t info;
    if (dds_takecdr(reader_, &sd, 1, &info, DDS_ANY_STATE) == 1) {
      type_ = sd->type;
      ddsi_serdata_unref(sd);
    }
  }
  ~Cdr() {
    if (pp_ > 0) dds_delete(pp_);
  }
  bool ready() const { return type_ != nullptr; }

  // Deserializes into a freshly allocated sample (caller frees with free_sample), or nullptr.
  void* read(const std::vector<std::uint8_t>& bytes) const {
    ddsrt_iovec_t iov;
    iov.iov_base = const_cast<std::uint8_t*>(bytes.data());
    iov.iov_len = static_cast<ddsrt_iov_len_t>(bytes.size());
    struct ddsi_serdata* sd = ddsi_serdata_from_ser_iov(type_, SDK_DATA, 1, &iov, bytes.size());
    if (!sd) return nullptr;
    void* sample = dds_alloc(desc_->m_size);
    std::memset(sample, 0, desc_->m_size);
    const bool ok = ddsi_serdata_to_sample(sd, sample, nullptr, nullptr);
    ddsi_serdata_unref(sd);
    if (!ok) {
      free_sample(sample);
      return nullptr;
    }
    return sample;
  }
  std::vector<std::uint8_t> write(const void* sample) const {
    struct ddsi_serdata* sd = ddsi_serdata_from_sample(type_, SDK_DATA, sample);
    std::vector<std::uint8_t> out(ddsi_serdata_size(sd));
    ddsi_serdata_to_ser(sd, 0, out.size(), out.data());
    ddsi_serdata_unref(sd);
    return out;
  }
  void free_sample(void* s) const { dds_sample_free(s, desc_, DDS_FREE_ALL); }

 private:
  const dds_topic_descriptor_t* desc_;
  dds_entity_t pp_ = 0, topic_ = 0, writer_ = 0, reader_ = 0;
  const struct ddsi_sertype* type_ = nullptr;
};

// Cyclone's C serializer pads the payload to a multiple of 4 bytes and records the pad count in the
// encapsulation options (low 2 bits, XTypes 1.3 §7.6.3.1.2); Python's does not. Both decode both;
// byte-exact comparison is of the payload without that padding.
std::string unpadded(std::vector<std::uint8_t> v) {
  if (v.size() >= 4) {
    const std::size_t pad = v[3] & 3u;
    v.resize(v.size() - std::min(pad, v.size() - 4));
    v[2] = v[3] = 0;
  }
  return hex(v);
}

void same(double got, const YAML::Node& want, const std::string& what) {
  const double w = want.as<double>();
  if (std::isnan(w)) EXPECT_TRUE(std::isnan(got)) << what;
  else EXPECT_EQ(got, w) << what;  // exact: the same bits went through both serializers
}
template <class T>
void same_int(T got, const YAML::Node& want, const std::string& what) {
  EXPECT_EQ(got, want.as<T>()) << what;
}
void same_id(const std::uint8_t* got, const YAML::Node& want, const std::string& what) {
  ASSERT_EQ(want.size(), 16u) << what;
  for (std::size_t i = 0; i < 16; ++i) EXPECT_EQ(got[i], want[i].as<unsigned>()) << what << "[" << i << "]";
}
void same_header(const panohead_RequestHeader& h, const YAML::Node& w) {
  same_id(h.client_id, w["client_id"], "header.client_id");
  same_int(h.sequence_number, w["sequence_number"], "header.sequence_number");
  same_int(h.version_major, w["version_major"], "header.version_major");
  same_int(h.version_minor, w["version_minor"], "header.version_minor");
}
void same_gaze(const panohead_GazeTarget& g, const YAML::Node& w) {
  same(g.azimuth_rad, w["azimuth_rad"], "azimuth_rad");
  same(g.elevation_rad, w["elevation_rad"], "elevation_rad");
  same(g.disparity_rad, w["disparity_rad"], "disparity_rad");
  same(g.confidence, w["confidence"], "confidence");
  same_int(g.image_stamp_ns, w["image_stamp_ns"], "image_stamp_ns");
  same_int(g.target_id, w["target_id"], "target_id");
}
void same_params(const dds_sequence_panohead_Parameter& s, const YAML::Node& w) {
  ASSERT_EQ(s._length, w.size());
  for (std::uint32_t i = 0; i < s._length; ++i) {
    EXPECT_EQ(std::string(s._buffer[i].name), w[i]["name"].as<std::string>());
    same(s._buffer[i].value, w[i]["value"], "value");
    same(s._buffer[i].min, w[i]["min"], "min");
    same(s._buffer[i].max, w[i]["max"], "max");
  }
}
const char* const kResult[] = {"OK", "REJECTED_RANGE", "REJECTED_STATE", "BUSY", "VERSION_MISMATCH", "UNKNOWN", "REJECTED_INVALID", "INTERNAL"};
const char* const kMode[] = {"DISABLED", "HOMING", "READY", "TRACKING", "FAULT", "ESTOP"};

void check_value(const std::string& type, const void* p, const YAML::Node& w) {
  if (type == "Request") {
    const auto& r = *static_cast<const panohead_Request*>(p);
    same_id(r.client_id, w["client_id"], "client_id");
    same_header(r.header, w["header"]);
    same_int(r.kind, w["kind"], "kind");
    same_gaze(r.gaze, w["gaze"]);
    for (int i = 0; i < 3; ++i) same(r.joint.position_rad[i], w["joint"]["position_rad"][i], "position_rad");
    same(r.joint.max_velocity_rad_s, w["joint"]["max_velocity_rad_s"], "max_velocity_rad_s");
    same_params(r.parameters, w["parameters"]);
  } else if (type == "Reply") {
    const auto& r = *static_cast<const panohead_Reply*>(p);
    same_id(r.client_id, w["client_id"], "client_id");
    same_int(r.sequence_number, w["sequence_number"], "sequence_number");
    same_int(r.request_kind, w["request_kind"], "request_kind");
    EXPECT_EQ(kResult[r.code], w["code"].as<std::string>());
    EXPECT_EQ(std::string(r.message), w["message"].as<std::string>());
    same_int(r.server_version_major, w["server_version_major"], "server_version_major");
    same_int(r.server_version_minor, w["server_version_minor"], "server_version_minor");
    EXPECT_EQ(kMode[r.mode], w["mode"].as<std::string>());
    same_params(r.parameters, w["parameters"]);
  } else if (type == "GazeStream") {
    const auto& g = *static_cast<const panohead_GazeStream*>(p);
    same_id(g.client_id, w["client_id"], "client_id");
    same_header(g.header, w["header"]);
    EXPECT_EQ(g.has_target, w["has_target"].as<bool>());
    same_gaze(g.target, w["target"]);
  } else if (type == "JointState") {
    const auto& j = *static_cast<const panohead_JointState*>(p);
    same_int(j.stamp_ns, w["stamp_ns"], "stamp_ns");
    same_int(j.sequence_number, w["sequence_number"], "sequence_number");
    for (int i = 0; i < 3; ++i) {
      const auto& wj = w["joints"][i];
      same(j.joints[i].position_rad, wj["position_rad"], "position_rad");
      same(j.joints[i].velocity_rad_s, wj["velocity_rad_s"], "velocity_rad_s");
      same(j.joints[i].target_rad, wj["target_rad"], "target_rad");
      EXPECT_EQ(j.joints[i].limit_flags, wj["limit_flags"].as<unsigned>());
      const auto& wm = w["motors"][i];
      same(j.motors[i].current_a, wm["current_a"], "current_a");
      same(j.motors[i].voltage_v, wm["voltage_v"], "voltage_v");
      same_int(j.motors[i].encoder_count, wm["encoder_count"], "encoder_count");
    }
  } else if (type == "Status") {
    const auto& s = *static_cast<const panohead_Status*>(p);
    same_int(s.stamp_ns, w["stamp_ns"], "stamp_ns");
    EXPECT_EQ(kMode[s.mode], w["mode"].as<std::string>());
    EXPECT_EQ(s.homed, w["homed"].as<bool>());
    ASSERT_EQ(s.faults._length, w["faults"].size());
    for (std::uint32_t i = 0; i < s.faults._length; ++i) {
      same_int(s.faults._buffer[i].code, w["faults"][i]["code"], "fault.code");
      EXPECT_EQ(std::string(s.faults._buffer[i].text), w["faults"][i]["text"].as<std::string>());
      same_int(s.faults._buffer[i].since_ns, w["faults"][i]["since_ns"], "fault.since_ns");
    }
    same_int(s.loop_cycles, w["loop_cycles"], "loop_cycles");
    same_int(s.loop_overruns, w["loop_overruns"], "loop_overruns");
    same_int(s.rejected_stream_samples, w["rejected_stream_samples"], "rejected_stream_samples");
    same_int(s.protocol_version_major, w["protocol_version_major"], "protocol_version_major");
    same_int(s.protocol_version_minor, w["protocol_version_minor"], "protocol_version_minor");
    EXPECT_EQ(std::string(s.software_version), w["software_version"].as<std::string>());
    EXPECT_EQ(s.has_owner, w["has_owner"].as<bool>());
    same_id(s.owner_id, w["owner_id"], "owner_id");
  } else {
    ADD_FAILURE() << "vector of unknown type " << type;
  }
}

TEST(DdsVectors, EverySample) {
  const std::map<std::string, const dds_topic_descriptor_t*> descs = {
      {"Request", &panohead_Request_desc}, {"Reply", &panohead_Reply_desc}, {"GazeStream", &panohead_GazeStream_desc},
      {"JointState", &panohead_JointState_desc}, {"Status", &panohead_Status_desc}};
  std::map<std::string, std::unique_ptr<Cdr>> codecs;
  for (const auto& [n, d] : descs) {
    codecs[n] = std::make_unique<Cdr>(d);
    if (!codecs[n]->ready()) GTEST_SKIP() << "cannot create a local DDS participant/topic for " << n << " (no network interface?)";
  }
  const YAML::Node doc = load("dds_samples.yaml");
  ASSERT_GT(doc["samples"].size(), 10u);
  for (const auto& v : doc["samples"]) {
    SCOPED_TRACE(v["name"].as<std::string>());
    const std::string type = v["type"].as<std::string>();
    const Cdr& cdr = *codecs.at(type);
    const auto bytes = unhex(v["cdr"].as<std::string>());
    void* sample = cdr.read(bytes);
    if (v["invalid"] && v["invalid"].as<bool>()) {
      EXPECT_EQ(sample, nullptr) << "truncated sample accepted";
      if (sample) cdr.free_sample(sample);
      continue;
    }
    ASSERT_NE(sample, nullptr) << "Cyclone refused the vector";
    check_value(type, sample, v["value"]);
    EXPECT_EQ(unpadded(cdr.write(sample)), v["cdr"].as<std::string>());
    cdr.free_sample(sample);
  }
}

}  // namespace
