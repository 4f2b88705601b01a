#pragma once
// Tiny command-line parser shared by the panohead binaries: long options only (`--name VALUE`,
// `--name=VALUE`, `--flag`), positional arguments kept in order, `--help` and `--version` built in.
#include <map>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace panohead::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Parser {
 public:
  Parser(std::string program, std::string summary);
  // An option taking a value; `fallback` empty means "not given" (query with value()).
  Parser& option(const std::string& name, const std::string& metavar, const std::string& help,
                 std::optional<std::string> fallback = {});
  Parser& flag(const std::string& name, const std::string& help);
  Parser& positional(const std::string& metavar, const std::string& help);
  Parser& epilog(const std::string& text);

  // Parses argv[first..argc). Throws UsageError naming the offending argument.
  void parse(int argc, const char* const* argv, int first = 1);
  // After parse(): prints the help, or the version (named by the program's first word), to `out`
  // when --help or --version was given, and returns true so the caller exits with 0.
  bool answer_help_or_version(std::ostream& out) const;
  bool help_requested() const { return help_; }
  bool version_requested() const { return version_; }
  std::optional<std::string> value(const std::string& name) const;
  std::string value_or(const std::string& name, const std::string& fallback) const;
  bool is_set(const std::string& name) const;
  // The option's value (given or fallback) as a decimal integer in [lo, hi]; throws UsageError
  // naming the option, the text and the range when it is missing, not a whole integer, or outside.
  long long integer(const std::string& name, long long lo, long long hi) const;
  const std::vector<std::string>& positionals() const { return positionals_; }
  void print_help(std::ostream& out) const;

 private:
  struct Opt {
    std::string metavar, help;
    bool takes_value = true;
    std::optional<std::string> fallback;
  };
  std::string program_, summary_, epilog_;
  std::map<std::string, Opt> opts_;
  std::vector<std::string> order_;
  std::vector<std::pair<std::string, std::string>> positional_help_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positionals_;
  bool help_ = false, version_ = false;
};

// Prints "<program> <version>" (project version and build info) to out.
void print_version(std::ostream& out, const std::string& program);

}  // namespace panohead::cli
