#pragma once
// Loader of protocol/dds/qos.xml (a subset of OMG DDS-XML, documented in that file): one profile
// per topic, each with reliability, durability, history, deadline and liveliness. Cyclone DDS 0.10
// has no XML QoS loader in its C API, so this reads the file (tinyxml2) and builds dds_qos_t.
// Any unknown element or bad value throws QosError naming file, line and element.
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include <dds/dds.h>

namespace panohead::dds {

class QosError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::int64_t kInfinite_ns = INT64_MAX;

struct QosSpec {
  bool reliable = false;
  std::int64_t max_blocking_ns = 100'000'000;
  bool transient_local = false;
  bool keep_all = false;
  std::int32_t depth = 1;
  std::int64_t deadline_ns = kInfinite_ns;
  bool liveliness_manual_by_participant = false;
  std::int64_t lease_ns = kInfinite_ns;
};

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

// The Cyclone QoS of a spec (never null).
QosPtr to_dds_qos(const QosSpec& spec);

class QosProfiles {
 public:
  static QosProfiles from_file(const std::string& path);
  static QosProfiles from_string(const std::string& xml, const std::string& name = "<string>");
  // Throws QosError when the profile is missing.
  const QosSpec& profile(const std::string& name) const;
  const std::map<std::string, QosSpec>& all() const { return profiles_; }

 private:
  std::map<std::string, QosSpec> profiles_;
  std::string source_;
};

// Path of the installed default: $PANOHEAD_QOS_FILE, else <source dir>/protocol/dds/qos.xml.
std::string default_qos_file();

}  // namespace panohead::dds
