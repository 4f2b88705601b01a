#pragma once
// Strict numeric CSV reader for the geometry CLI contract: every data row has exactly the expected
// number of finite numbers; an optional first line equal to the expected header is skipped; blank
// lines are ignored. Any other line is an error naming its 1-based line number.
#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

namespace panohead::geometry::csv {

class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Table {
  std::vector<std::vector<double>> rows;
  std::vector<int> line_numbers;  // source line of each row
};

// `columns` are the expected names (e.g. {"x", "y", "z"}); `source` names the input in messages.
Table read(std::istream& in, const std::vector<std::string>& columns, const std::string& source);

// Formats a finite number with enough digits to round-trip at the precision the contract needs.
std::string number(double v);

}  // namespace panohead::geometry::csv
