// Strict CSV reader of the CLI contract: header optional, malformed rows named by line number.
#include <sstream>

#include <gtest/gtest.h>

#include "csv.hpp"

namespace csv = panohead::geometry::csv;

namespace {
std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    csv::read(in, {"x", "y", "z"}, "in.csv");
  } catch (const csv::CsvError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Csv, HeaderOptionalBlankLinesSkipped) {
  std::istringstream a("x,y,z\n1,2,3\n\n 4 , 5.5e0 ,-6\r\n");
  const auto t = csv::read(a, {"x", "y", "z"}, "a");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1][1], 5.5);
  EXPECT_EQ(t.rows[1][2], -6.0);
  EXPECT_EQ(t.line_numbers[1], 4);
  std::istringstream b("1,2,3\n");
  EXPECT_EQ(csv::read(b, {"x", "y", "z"}, "b").rows.size(), 1u);
}

TEST(Csv, MalformedRowsNameTheLine) {
  EXPECT_NE(error_of("x,y,z\n1,2,3\n1,2\n").find("in.csv:3:"), std::string::npos);
  EXPECT_NE(error_of("1,2,3\n1,2,abc\n").find("in.csv:2: column 'z'"), std::string::npos);
  EXPECT_NE(error_of("1,2,nan\n").find("in.csv:1:"), std::string::npos);
  EXPECT_NE(error_of("1,2,inf\n").find("in.csv:1:"), std::string::npos);
  EXPECT_NE(error_of("1,,3\n").find("in.csv:1:"), std::string::npos);
  EXPECT_NE(error_of("1,2,3,4\n").find("got 4 field(s)"), std::string::npos);
  EXPECT_NE(error_of("a,b,c\n").find("in.csv:1:"), std::string::npos);  // not the expected header
  EXPECT_NE(error_of("1,2,3\nx,y,z\n").find("in.csv:2:"), std::string::npos);  // header only allowed first
}
