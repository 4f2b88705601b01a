#include "panohead/config.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

using panohead::config::ConfigError;
using panohead::config::Reader;

namespace {

std::string error_of(const std::string& yaml, auto&& read) {
  try {
    auto r = Reader::from_string(yaml, "test.yaml");
    read(r);
    r.finish();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Config, ReadsTypedValuesAndDefaults) {
  auto r = Reader::from_string("period_us: 500\nname: vcan1\nscale: 2.5\non: true\nnested: {x_m: 1.5}\n", "t.yaml");
  auto root = r.root();
  EXPECT_EQ(root.integer("period_us", 100, 10000), 500);
  EXPECT_EQ(root.text("name"), "vcan1");
  EXPECT_DOUBLE_EQ(root.number("scale", 0, 10), 2.5);
  EXPECT_TRUE(root.boolean("on"));
  EXPECT_DOUBLE_EQ(root.section("nested").number("x_m", 0, 2), 1.5);
  EXPECT_DOUBLE_EQ(root.number("absent_s", 0, 1, 0.25), 0.25);
  EXPECT_DOUBLE_EQ(root.section("absent_section").number("k", 0, 1, 0.5), 0.5);
  EXPECT_NO_THROW(r.finish());
}

TEST(Config, UnknownKeyIsNamedWithLine) {
  const auto msg = error_of("period_us: 500\nperiod_usec: 3\n", [](Reader& r) { r.root().integer("period_us", 100, 10000); });
  EXPECT_NE(msg.find("test.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key 'period_usec'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;
}

TEST(Config, UnknownNestedKeyIsNamedWithItsPath) {
  const auto msg = error_of("can: {interface: vcan0, bitrate: 5}\n", [](Reader& r) { r.root().section("can").text("interface"); });
  EXPECT_NE(msg.find("unknown key 'can.bitrate'"), std::string::npos) << msg;
}

TEST(Config, OutOfRangeNamesKeyAndRange) {
  const auto msg = error_of("period_us: 50\n", [](Reader& r) { r.root().integer("period_us", 100, 10000); });
  EXPECT_NE(msg.find("key 'period_us'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range [100, 10000]"), std::string::npos) << msg;
}

TEST(Config, WrongTypesAreRejected) {
  EXPECT_NE(error_of("period_us: fast\n", [](Reader& r) { r.root().integer("period_us", 1, 2); }).find("must be an integer"), std::string::npos);
  EXPECT_NE(error_of("period_us: 1.5\n", [](Reader& r) { r.root().integer("period_us", 1, 2); }).find("must be an integer"), std::string::npos);
  EXPECT_NE(error_of("gain: [1, 2]\n", [](Reader& r) { r.root().number("gain", 0, 5); }).find("must be a number"), std::string::npos);
  EXPECT_NE(error_of("gain: .nan\n", [](Reader& r) { r.root().number("gain", 0, 5); }).find("finite"), std::string::npos);
  EXPECT_NE(error_of("on: maybe\n", [](Reader& r) { r.root().boolean("on"); }).find("true or false"), std::string::npos);
  EXPECT_NE(error_of("clock: fast\n", [](Reader& r) { r.root().text("clock", {}, {"realtime", "lockstep"}); }).find("not one of: realtime, lockstep"),
            std::string::npos);
  EXPECT_NE(error_of("v: [1, 2]\n", [](Reader& r) { r.root().numbers("v", 3, 0, 5); }).find("list of 3 numbers"), std::string::npos);
  EXPECT_NE(error_of("s: 3\n", [](Reader& r) { r.root().section("s"); }).find("must be a mapping"), std::string::npos);
}

TEST(Config, MissingRequiredKeyAndBadSyntax) {
  EXPECT_NE(error_of("{}\n", [](Reader& r) { r.root().number("a_m", 0, 1); }).find("key 'a_m': is required"), std::string::npos);
  EXPECT_NE(error_of("a: [1, 2\n", [](Reader&) {}).find("invalid YAML at line"), std::string::npos);
  EXPECT_NE(error_of("- 1\n- 2\n", [](Reader&) {}).find("top level must be a mapping"), std::string::npos);
}

TEST(Config, MissingFileIsNamed) {
  try {
    Reader::from_file("/nonexistent/dir/neck.yaml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/neck.yaml: cannot open"), std::string::npos);
  }
}
