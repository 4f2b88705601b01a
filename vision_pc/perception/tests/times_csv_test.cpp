// The one parser of `times.csv` lines (parse_times_line), used by `vision_pc detect`'s read_times_csv
// (which throws on a bad line) and by the spool source of `vision_pc run` (which logs and skips it).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "panohead/perception/detect_io.hpp"

namespace pp = panohead::perception;
using Kind = pp::TimesLine::Kind;

TEST(TimesLine, GoodLinesGiveNameAndStamp) {
  auto t = pp::parse_times_line("000012,2.0");
  ASSERT_EQ(t.kind, Kind::kEntry) << t.error;
  EXPECT_EQ(t.name, "000012");
  EXPECT_EQ(t.stamp_ns, 2'000'000'000);
  t = pp::parse_times_line(" 000013.png , 2.166666667\r");  // spaces, CR, the file name
  ASSERT_EQ(t.kind, Kind::kEntry) << t.error;
  EXPECT_EQ(t.name, "000013");
  EXPECT_EQ(t.stamp_ns, 2'166'666'667);
  t = pp::parse_times_line("a,1e-3");
  ASSERT_EQ(t.kind, Kind::kEntry) << t.error;
  EXPECT_EQ(t.stamp_ns, 1'000'000);
  EXPECT_EQ(pp::parse_times_line("x,0").stamp_ns, 0);
}

TEST(TimesLine, HeaderAndBlankAreNotEntries) {
  EXPECT_EQ(pp::parse_times_line("frame,stamp_s").kind, Kind::kHeader);
  EXPECT_EQ(pp::parse_times_line("frame,stamp_s\r").kind, Kind::kHeader);
  EXPECT_EQ(pp::parse_times_line("").kind, Kind::kBlank);
  EXPECT_EQ(pp::parse_times_line(" \t\r").kind, Kind::kBlank);
}

TEST(TimesLine, BadLinesSayWhy) {
  const struct {
    const char* line;
    const char* why;
  } bad[] = {
      {"000012 2.0", "expected 'frame,stamp_s'"},   // missing comma
      {",2.0", "empty frame name"},
      {"000012,", "stamp '' is not a number"},
      {"000012,abc", "stamp 'abc' is not a number"},
      {"000012,2.0s", "stamp '2.0s' is not a number"},  // trailing text
      {"000012,2.0,3", "stamp '2.0,3' is not a number"},
      {"000012,nan", "stamp 'nan' is not a number"},
      {"000012,inf", "stamp 'inf' is not a number"},
      {"000012,-0.5", "stamp '-0.5' is negative"},
      {"000012,1e300", "stamp '1e300' is out of range"},
      {"frame,stamp", "stamp 'stamp' is not a number"},  // a misspelt header
  };
  for (const auto& b : bad) {
    const auto t = pp::parse_times_line(b.line);
    EXPECT_EQ(t.kind, Kind::kBad) << b.line;
    EXPECT_EQ(t.error, b.why) << b.line;
  }
}

TEST(TimesCsv, ReadSkipsBlankLinesAndThrowsNamingTheBadLine) {
  const auto dir = std::filesystem::temp_directory_path() / ("times_csv_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "times.csv").string();
  auto write = [&](const std::string& text) { std::ofstream(path) << text; };
  write("frame,stamp_s\n000000,0.0\n\n000001.png,0.5\n");
  const auto times = pp::read_times_csv(path);
  ASSERT_EQ(times.size(), 2u);
  EXPECT_EQ(times.at("000000"), 0);
  EXPECT_EQ(times.at("000001"), 500'000'000);
  write("frame,stamp_s\n000000,0.0\n000001,-1\n");
  try {
    pp::read_times_csv(path);
    ADD_FAILURE() << "a negative stamp was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": line 3: stamp '-1' is negative");
  }
  write("000000,0.0\n");
  EXPECT_THROW(pp::read_times_csv(path), std::runtime_error) << "no header";
  std::filesystem::remove_all(dir);
}
