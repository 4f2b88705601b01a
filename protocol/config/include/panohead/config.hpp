#pragma once
// Validating YAML configuration reader shared by all panohead processes (SPEC §7).
//
// Every key is read with its type and allowed range; the first problem raises ConfigError whose
// message names the file, the dotted key, the line and the allowed range. `finish()` rejects keys
// that no reader asked for, so a typo never silently falls back to a default.
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace YAML { class Node; }

namespace panohead::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Document;

// A mapping inside a config document (the root, or a nested section).
class Section {
 public:
  // Required when `fallback` is empty; otherwise the fallback is used when the key is absent.
  double number(std::string_view key, double min, double max, std::optional<double> fallback = {}) const;
  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max,
                       std::optional<std::int64_t> fallback = {}) const;
  bool boolean(std::string_view key, std::optional<bool> fallback = {}) const;
  std::string text(std::string_view key, std::optional<std::string> fallback = {},
                   const std::vector<std::string>& allowed = {}) const;
  // Fixed-length list of numbers, each within [min, max].
  std::vector<double> numbers(std::string_view key, std::size_t count, double min, double max,
                              std::optional<std::vector<double>> fallback = {}) const;
  // Nested mapping; an absent optional section reads as empty (all fallbacks apply).
  Section section(std::string_view key, bool required = false) const;
  bool has(std::string_view key) const;
  std::string path(std::string_view key) const;  // dotted path for messages
  // Throws naming the first problem as "<file>: key '<path>' (line N): <reason>".
  [[noreturn]] void fail(std::string_view key, const std::string& reason) const;

 private:
  friend class Reader;
  Section(std::shared_ptr<Document> doc, std::string prefix, std::shared_ptr<YAML::Node> node);
  std::optional<YAML::Node> child(std::string_view key) const;
  std::shared_ptr<Document> doc_;
  std::string prefix_;
  std::shared_ptr<YAML::Node> node_;
};

// Owns one parsed file. Typical use:
//   auto r = Reader::from_file(path);  auto period = r.root().integer("period_us", 100, 10000, 1000);
//   r.finish();
class Reader {
 public:
  static Reader from_file(const std::string& path);
  static Reader from_string(const std::string& yaml_text, const std::string& name = "<string>");
  Section root() const;
  // Rejects every key present in the file that was never read.
  void finish() const;

 private:
  explicit Reader(std::shared_ptr<Document> doc);
  std::shared_ptr<Document> doc_;
};

}  // namespace panohead::config
