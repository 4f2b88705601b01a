#include "csv.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace panohead::geometry::csv {

namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(trim(cur));
  return out;
}

std::string lower(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
  return s;
}

}  // namespace

Table read(std::istream& in, const std::vector<std::string>& columns, const std::string& source) {
  Table t;
  std::string line;
  int line_no = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    const auto fields = split(line);
    if (first) {
      first = false;
      bool is_header = fields.size() == columns.size();
      for (std::size_t i = 0; is_header && i < fields.size(); ++i) is_header = lower(fields[i]) == columns[i];
      if (is_header) continue;
    }
    std::ostringstream err;
    err << source << ":" << line_no << ": ";
    if (fields.size() != columns.size()) {
      err << "expected " << columns.size() << " comma-separated numbers (" << join(columns) << "), got "
          << fields.size() << " field(s): '" << line << "'";
      throw CsvError(err.str());
    }
    std::vector<double> row(fields.size());
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const char* s = fields[i].c_str();
      char* end = nullptr;
      const double v = fields[i].empty() ? 0.0 : std::strtod(s, &end);
      if (fields[i].empty() || end == s || *end != '\0' || !std::isfinite(v)) {
        err << "column '" << columns[i] << "' is not a finite number: '" << fields[i] << "'";
        throw CsvError(err.str());
      }
      row[i] = v;
    }
    t.rows.push_back(std::move(row));
    t.line_numbers.push_back(line_no);
  }
  if (in.bad()) throw CsvError(source + ": read error");
  return t;
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

}  // namespace panohead::geometry::csv
