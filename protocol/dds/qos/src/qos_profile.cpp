#include "panohead/dds/qos_profile.hpp"

#include <tinyxml2.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string_view>

namespace panohead::dds {
namespace {

using tinyxml2::XMLElement;

struct Ctx {
  std::string file;
  [[noreturn]] void fail(const XMLElement* e, const std::string& why) const {
    throw QosError(file + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": <" + (e ? e->Name() : "?") + ">: " + why);
  }
};

std::string text_of(const Ctx& c, const XMLElement* e) {
  const char* t = e->GetText();
  if (!t) c.fail(e, "empty element");
  std::string s(t);
  const auto b = s.find_first_not_of(" \t\r\n"), en = s.find_last_not_of(" \t\r\n");
  if (b == std::string::npos) c.fail(e, "empty element");
  return s.substr(b, en - b + 1);
}

std::int64_t integer_of(const Ctx& c, const XMLElement* e, std::int64_t lo, std::int64_t hi) {
  const std::string s = text_of(c, e);
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || end == s.c_str() || *end != '\0') c.fail(e, "'" + s + "' is not an integer");
  if (v < lo || v > hi) c.fail(e, std::to_string(v) + " outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

// <x><sec>S</sec><nanosec>N</nanosec></x> or <x>DURATION_INFINITY</x>.
std::int64_t duration_of(const Ctx& c, const XMLElement* e) {
  if (!e->FirstChildElement()) {
    const std::string s = text_of(c, e);
    if (s == "DURATION_INFINITY" || s == "DURATION_INFINITE_SEC") return kInfinite_ns;
    c.fail(e, "expected <sec>/<nanosec> or DURATION_INFINITY, got '" + s + "'");
  }
  std::int64_t sec = 0, nsec = 0;
  for (const XMLElement* ch = e->FirstChildElement(); ch; ch = ch->NextSiblingElement()) {
    const std::string_view n = ch->Name();
    if (n == "sec") sec = integer_of(c, ch, 0, 1'000'000'000);
    else if (n == "nanosec") nsec = integer_of(c, ch, 0, 999'999'999);
    else c.fail(ch, "unknown element (expected sec, nanosec)");
  }
  return sec * 1'000'000'000 + nsec;
}

std::string kind_of(const Ctx& c, const XMLElement* policy, std::initializer_list<const char*> allowed) {
  const XMLElement* k = policy->FirstChildElement("kind");
  if (!k) c.fail(policy, "missing <kind>");
  const std::string v = text_of(c, k);
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return v;
    list += std::string(list.empty() ? "" : ", ") + a;
  }
  c.fail(k, "'" + v + "' not one of: " + list);
}

void only_children(const Ctx& c, const XMLElement* e, std::initializer_list<std::string_view> names) {
  for (const XMLElement* ch = e->FirstChildElement(); ch; ch = ch->NextSiblingElement()) {
    bool ok = false;
    for (auto n : names) ok = ok || n == ch->Name();
    if (!ok) c.fail(ch, "unknown element");
  }
}

QosSpec parse_topic_qos(const Ctx& c, const XMLElement* tq) {
  QosSpec s;
  for (const XMLElement* p = tq->FirstChildElement(); p; p = p->NextSiblingElement()) {
    const std::string_view n = p->Name();
    if (n == "reliability") {
      only_children(c, p, {"kind", "max_blocking_time"});
      s.reliable = kind_of(c, p, {"RELIABLE_RELIABILITY_QOS", "BEST_EFFORT_RELIABILITY_QOS"}) == "RELIABLE_RELIABILITY_QOS";
      if (const XMLElement* mb = p->FirstChildElement("max_blocking_time")) s.max_blocking_ns = duration_of(c, mb);
    } else if (n == "durability") {
      only_children(c, p, {"kind"});
      s.transient_local = kind_of(c, p, {"VOLATILE_DURABILITY_QOS", "TRANSIENT_LOCAL_DURABILITY_QOS"}) ==
                          "TRANSIENT_LOCAL_DURABILITY_QOS";
    } else if (n == "history") {
      only_children(c, p, {"kind", "depth"});
      s.keep_all = kind_of(c, p, {"KEEP_LAST_HISTORY_QOS", "KEEP_ALL_HISTORY_QOS"}) == "KEEP_ALL_HISTORY_QOS";
      if (const XMLElement* d = p->FirstChildElement("depth")) s.depth = static_cast<std::int32_t>(integer_of(c, d, 1, 1000));
    } else if (n == "deadline") {
      only_children(c, p, {"period"});
      const XMLElement* per = p->FirstChildElement("period");
      if (!per) c.fail(p, "missing <period>");
      s.deadline_ns = duration_of(c, per);
      if (s.deadline_ns <= 0) c.fail(per, "deadline period must be > 0");
    } else if (n == "liveliness") {
      only_children(c, p, {"kind", "lease_duration"});
      s.liveliness_manual_by_participant =
          kind_of(c, p, {"AUTOMATIC_LIVELINESS_QOS", "MANUAL_BY_PARTICIPANT_LIVELINESS_QOS"}) ==
          "MANUAL_BY_PARTICIPANT_LIVELINESS_QOS";
      if (const XMLElement* l = p->FirstChildElement("lease_duration")) s.lease_ns = duration_of(c, l);
      if (s.lease_ns <= 0) c.fail(p, "lease_duration must be > 0");
    } else {
      c.fail(p, "unsupported policy (supported: reliability, durability, history, deadline, liveliness)");
    }
  }
  return s;
}

dds_duration_t to_duration(std::int64_t ns) { return ns == kInfinite_ns ? DDS_INFINITY : ns; }

}  // namespace

QosPtr to_dds_qos(const QosSpec& s) {
  QosPtr q(dds_create_qos());
  if (!q) throw QosError("dds_create_qos failed");
  dds_qset_reliability(q.get(), s.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, to_duration(s.max_blocking_ns));
  dds_qset_durability(q.get(), s.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), s.keep_all ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST, s.depth);
  dds_qset_deadline(q.get(), to_duration(s.deadline_ns));
  dds_qset_liveliness(q.get(), s.liveliness_manual_by_participant ? DDS_LIVELINESS_MANUAL_BY_PARTICIPANT : DDS_LIVELINESS_AUTOMATIC,
                      to_duration(s.lease_ns));
  return q;
}

QosProfiles QosProfiles::from_string(const std::string& xml, const std::string& name) {
  Ctx c{name};
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw QosError(name + ":" + std::to_string(doc.ErrorLineNum()) + ": XML error: " + doc.ErrorStr());
  const XMLElement* root = doc.RootElement();
  if (!root || std::string_view(root->Name()) != "dds") c.fail(root, "root element must be <dds>");
  QosProfiles out;
  out.source_ = name;
  only_children(c, root, {"qos_library"});
  for (const XMLElement* lib = root->FirstChildElement(); lib; lib = lib->NextSiblingElement()) {
    only_children(c, lib, {"qos_profile"});
    for (const XMLElement* prof = lib->FirstChildElement(); prof; prof = prof->NextSiblingElement()) {
      const char* pname = prof->Attribute("name");
      if (!pname || !*pname) c.fail(prof, "missing name attribute");
      only_children(c, prof, {"topic_qos"});
      const XMLElement* tq = prof->FirstChildElement("topic_qos");
      if (!tq) c.fail(prof, "missing <topic_qos>");
      if (tq->NextSiblingElement("topic_qos")) c.fail(tq->NextSiblingElement("topic_qos"), "duplicate <topic_qos>");
      if (!out.profiles_.emplace(pname, parse_topic_qos(c, tq)).second) c.fail(prof, std::string("duplicate profile '") + pname + "'");
    }
  }
  if (out.profiles_.empty()) c.fail(root, "no qos_profile");
  return out;
}

QosProfiles QosProfiles::from_file(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw QosError(path + ": cannot open QoS profile file: " + std::strerror(errno));
  std::string text;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  return from_string(text, path);
}

const QosSpec& QosProfiles::profile(const std::string& name) const {
  auto it = profiles_.find(name);
  if (it == profiles_.end()) throw QosError(source_ + ": no qos_profile named '" + name + "'");
  return it->second;
}

std::string default_qos_file() {
  if (const char* env = std::getenv("PANOHEAD_QOS_FILE"); env && *env) return env;
  return PANOHEAD_SOURCE_DIR "/protocol/dds/qos.xml";
}

}  // namespace panohead::dds
