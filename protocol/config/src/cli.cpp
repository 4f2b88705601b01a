#include "panohead/cli.hpp"

#include "panohead/version.hpp"

#include <cctype>
#include <iomanip>
#include <string>

namespace panohead::cli {

Parser::Parser(std::string program, std::string summary) : program_(std::move(program)), summary_(std::move(summary)) {}

Parser& Parser::option(const std::string& name, const std::string& metavar, const std::string& help,
                       std::optional<std::string> fallback) {
  opts_[name] = Opt{metavar, help, true, std::move(fallback)};
  order_.push_back(name);
  return *this;
}

Parser& Parser::flag(const std::string& name, const std::string& help) {
  opts_[name] = Opt{"", help, false, std::nullopt};
  order_.push_back(name);
  return *this;
}

Parser& Parser::positional(const std::string& metavar, const std::string& help) {
  positional_help_.emplace_back(metavar, help);
  return *this;
}

Parser& Parser::epilog(const std::string& text) {
  epilog_ = text;
  return *this;
}

void Parser::parse(int argc, const char* const* argv, int first) {
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      help_ = true;
      continue;
    }
    if (arg == "--version") {
      version_ = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0 || arg == "--") {
      positionals_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::optional<std::string> inline_value;
    if (auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    auto it = opts_.find(name);
    if (it == opts_.end()) throw UsageError("unknown option '--" + name + "' (see " + program_ + " --help)");
    if (!it->second.takes_value) {
      if (inline_value) throw UsageError("option '--" + name + "' takes no value");
      values_[name] = std::string(1, '1');  // not = "1": GCC 12 -O3 reports a false -Wrestrict on it
      continue;
    }
    if (inline_value) {
      values_[name] = *inline_value;
    } else {
      if (i + 1 >= argc) throw UsageError("option '--" + name + "' needs a value " + it->second.metavar);
      values_[name] = argv[++i];
    }
  }
}

std::optional<std::string> Parser::value(const std::string& name) const {
  if (auto it = values_.find(name); it != values_.end()) return it->second;
  if (auto it = opts_.find(name); it != opts_.end()) return it->second.fallback;
  return std::nullopt;
}

std::string Parser::value_or(const std::string& name, const std::string& fallback) const {
  return value(name).value_or(fallback);
}

bool Parser::is_set(const std::string& name) const { return values_.count(name) != 0; }

long long Parser::integer(const std::string& name, long long lo, long long hi) const {
  const std::string text = value_or(name, "");
  std::size_t used = 0;
  long long n = 0;
  try {
    if (!text.empty() && !std::isspace(static_cast<unsigned char>(text.front()))) n = std::stoll(text, &used, 10);
  } catch (const std::exception&) {
    used = 0;  // not a number, or beyond long long: both reported below
  }
  if (text.empty() || used != text.size() || n < lo || n > hi)
    throw UsageError("--" + name + " '" + text + "': expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return n;
}

void Parser::print_help(std::ostream& out) const {
  out << "usage: " << program_;
  for (const auto& [m, h] : positional_help_) out << " " << m;
  out << " [options]\n\n" << summary_ << "\n\n";
  if (!positional_help_.empty()) {
    out << "arguments:\n";
    for (const auto& [m, h] : positional_help_) out << "  " << std::left << std::setw(26) << m << h << "\n";
    out << "\n";
  }
  out << "options:\n";
  for (const auto& name : order_) {
    const Opt& o = opts_.at(name);
    std::string lhs = "--" + name + (o.takes_value ? " " + o.metavar : "");
    out << "  " << std::left << std::setw(26) << lhs << o.help;
    if (o.fallback) out << " (default: " << *o.fallback << ")";
    out << "\n";
  }
  out << "  " << std::left << std::setw(26) << "--help" << "show this help and exit\n";
  out << "  " << std::left << std::setw(26) << "--version" << "show the version and exit\n";
  if (!epilog_.empty()) out << "\n" << epilog_ << "\n";
}

bool Parser::answer_help_or_version(std::ostream& out) const {
  if (help_) {
    print_help(out);
    return true;
  }
  if (version_) {
    print_version(out, program_.substr(0, program_.find(' ')));
    return true;
  }
  return false;
}

void print_version(std::ostream& out, const std::string& program) {
  out << program << " " << kVersion << " (panohead)\n";
}

}  // namespace panohead::cli
