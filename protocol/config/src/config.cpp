#include "panohead/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace panohead::config {

struct Document {
  std::string file;
  YAML::Node root;
  std::set<std::string> used;  // dotted paths that a reader asked for
};

namespace {

std::string join(const std::string& prefix, std::string_view key) {
  return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
}

std::string range_text(double lo, double hi) {
  std::ostringstream s;
  s << "[" << lo << ", " << hi << "]";
  return s.str();
}

// Walks every key of `node` and reports the first one whose dotted path is not in `used`.
void find_unknown(const Document& doc, const YAML::Node& node, const std::string& prefix) {
  if (!node.IsMap()) return;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const std::string p = join(prefix, key);
    if (!doc.used.count(p)) {
      std::ostringstream s;
      s << doc.file << ": unknown key '" << p << "' (line " << kv.first.Mark().line + 1 << ")";
      throw ConfigError(s.str());
    }
    find_unknown(doc, kv.second, p);
  }
}

}  // namespace

Section::Section(std::shared_ptr<Document> doc, std::string prefix, std::shared_ptr<YAML::Node> node)
    : doc_(std::move(doc)), prefix_(std::move(prefix)), node_(std::move(node)) {}

std::string Section::path(std::string_view key) const { return join(prefix_, key); }

void Section::fail(std::string_view key, const std::string& reason) const {
  std::ostringstream s;
  s << doc_->file << ": key '" << path(key) << "'";
  if (auto c = child(key)) s << " (line " << c->Mark().line + 1 << ")";
  s << ": " << reason;
  throw ConfigError(s.str());
}

std::optional<YAML::Node> Section::child(std::string_view key) const {
  if (!node_ || !node_->IsMap()) return std::nullopt;
  // Const lookup: yaml-cpp's non-const operator[] inserts a placeholder pair for a missing key, so
  // every optional key read would grow the document that find_unknown later walks.
  const YAML::Node& map = *node_;
  YAML::Node c = map[std::string(key)];
  if (!c.IsDefined() || c.IsNull()) return std::nullopt;
  return c;
}

bool Section::has(std::string_view key) const { return child(key).has_value(); }

double Section::number(std::string_view key, double min, double max, std::optional<double> fallback) const {
  doc_->used.insert(path(key));
  auto c = child(key);
  if (!c) {
    if (fallback) return *fallback;
    fail(key, "is required (a number in " + range_text(min, max) + ")");
  }
  double v = 0;
  if (!c->IsScalar() || !YAML::convert<double>::decode(*c, v)) {
    fail(key, "must be a number in " + range_text(min, max) + ", got '" + (c->IsScalar() ? c->Scalar() : "a non-scalar") + "'");
  }
  // yaml-cpp decodes "true" as not-a-number, but accepts ".nan"/".inf": reject non-finite values.
  if (!std::isfinite(v)) fail(key, "must be finite, got '" + c->Scalar() + "'");
  if (v < min || v > max) fail(key, "value " + c->Scalar() + " is out of range " + range_text(min, max));
  return v;
}

std::int64_t Section::integer(std::string_view key, std::int64_t min, std::int64_t max,
                              std::optional<std::int64_t> fallback) const {
  doc_->used.insert(path(key));
  auto c = child(key);
  const std::string range = range_text(static_cast<double>(min), static_cast<double>(max));
  if (!c) {
    if (fallback) return *fallback;
    fail(key, "is required (an integer in " + range + ")");
  }
  long long v = 0;
  if (!c->IsScalar() || !YAML::convert<long long>::decode(*c, v)) {
    fail(key, "must be an integer in " + range + ", got '" + (c->IsScalar() ? c->Scalar() : "a non-scalar") + "'");
  }
  if (v < min || v > max) fail(key, "value " + c->Scalar() + " is out of range " + range);
  return v;
}

bool Section::boolean(std::string_view key, std::optional<bool> fallback) const {
  doc_->used.insert(path(key));
  auto c = child(key);
  if (!c) {
    if (fallback) return *fallback;
    fail(key, "is required (true or false)");
  }
  bool v = false;
  if (!c->IsScalar() || !YAML::convert<bool>::decode(*c, v)) {
    fail(key, "must be true or false, got '" + (c->IsScalar() ? c->Scalar() : "a non-scalar") + "'");
  }
  return v;
}

std::string Section::text(std::string_view key, std::optional<std::string> fallback,
                          const std::vector<std::string>& allowed) const {
  doc_->used.insert(path(key));
  auto c = child(key);
  std::string allowed_text;
  for (const auto& a : allowed) allowed_text += (allowed_text.empty() ? "" : ", ") + a;
  if (!c) {
    if (fallback) return *fallback;
    fail(key, allowed.empty() ? "is required (a string)" : "is required (one of: " + allowed_text + ")");
  }
  if (!c->IsScalar()) fail(key, "must be a string");
  const std::string v = c->Scalar();
  if (!allowed.empty()) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || (a == v);
    if (!ok) fail(key, "'" + v + "' is not one of: " + allowed_text);
  }
  return v;
}

std::vector<double> Section::numbers(std::string_view key, std::size_t count, double min, double max,
                                     std::optional<std::vector<double>> fallback) const {
  doc_->used.insert(path(key));
  auto c = child(key);
  const std::string what = "a list of " + std::to_string(count) + " numbers in " + range_text(min, max);
  if (!c) {
    if (fallback) return *fallback;
    fail(key, "is required (" + what + ")");
  }
  if (!c->IsSequence() || c->size() != count) fail(key, "must be " + what);
  std::vector<double> out;
  out.reserve(count);
  for (const auto& e : *c) {
    double v = 0;
    if (!e.IsScalar() || !YAML::convert<double>::decode(e, v) || !std::isfinite(v) || v < min || v > max) {
      fail(key, "must be " + what + ", got element '" + (e.IsScalar() ? e.Scalar() : "?") + "'");
    }
    out.push_back(v);
  }
  return out;
}

Section Section::section(std::string_view key, bool required) const {
  doc_->used.insert(path(key));
  auto c = child(key);
  if (!c) {
    if (required) fail(key, "is required (a mapping)");
    return Section(doc_, path(key), nullptr);
  }
  if (!c->IsMap()) fail(key, "must be a mapping of keys");
  return Section(doc_, path(key), std::make_shared<YAML::Node>(*c));
}

Reader::Reader(std::shared_ptr<Document> doc) : doc_(std::move(doc)) {}

Reader Reader::from_string(const std::string& yaml_text, const std::string& name) {
  auto doc = std::make_shared<Document>();
  doc->file = name;
  try {
    doc->root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    std::ostringstream s;
    s << name << ": invalid YAML at line " << e.mark.line + 1 << ", column " << e.mark.column + 1 << ": " << e.msg;
    throw ConfigError(s.str());
  }
  if (doc->root.IsNull()) doc->root = YAML::Node(YAML::NodeType::Map);  // an empty file means all defaults
  if (!doc->root.IsMap()) throw ConfigError(name + ": top level must be a mapping of keys");
  return Reader(std::move(doc));
}

Reader Reader::from_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::stringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": read error");
  return from_string(buf.str(), path);
}

Section Reader::root() const { return Section(doc_, "", std::make_shared<YAML::Node>(doc_->root)); }

void Reader::finish() const { find_unknown(*doc_, doc_->root, ""); }

}  // namespace panohead::config
