// Rig loader: the default rig file, round trip through format_rig, and a clear error per bad value.
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "panohead/geometry/rig.hpp"

namespace pg = panohead::geometry;

namespace {
std::string default_text() {
  std::ifstream in(std::string(PANOHEAD_SOURCE_DIR) + "/calib/default_rig.yaml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Replaces the first match of `from` in the default rig text; the test fails if nothing matched.
std::string edited(const std::string& from, const std::string& to) {
  std::string t = default_text();
  const auto pos = t.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) t.replace(pos, from.size(), to);
  return t;
}

std::string error_of(const std::string& text) {
  try {
    pg::parse_rig(text, "rig.yaml");
  } catch (const pg::RigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Rig, DefaultFileMatchesSpec) {
  const pg::Rig r = pg::load_rig(std::string(PANOHEAD_SOURCE_DIR) + "/calib/default_rig.yaml");
  const pg::Rig d = pg::default_rig();
  EXPECT_NEAR(r.h_m, d.h_m, 1e-15);
  EXPECT_NEAR(r.h_m, 0.07211102550927978, 1e-15);  // h = c
  EXPECT_EQ(r.d_h_m, 0.12);
  EXPECT_EQ(r.d_v_m, 0.15);
  for (const auto* c : {&r.omni1, &r.omni3}) {
    EXPECT_EQ(c->mirror.a_m, 0.030);
    EXPECT_EQ(c->mirror.b_m, 0.020);
    EXPECT_EQ(c->mirror.r_min_m, 0.005);
    EXPECT_EQ(c->mirror.r_max_m, 0.030);
    EXPECT_EQ(c->intrinsics.width_px, 2560);
    EXPECT_EQ(c->intrinsics.height_px, 1920);
    EXPECT_EQ(c->intrinsics.fx_px, 2700.0);
    EXPECT_EQ(c->intrinsics.cx_px, 1279.5);
    EXPECT_EQ(c->intrinsics.cy_px, 959.5);
    EXPECT_TRUE(c->distortion.is_zero());
  }
  EXPECT_EQ(r.mounting.translation_m, Eigen::Vector3d(0, 0, 0.10));
  EXPECT_TRUE(r.mounting.rotation().isIdentity(1e-15));
  EXPECT_EQ(r.f1(), Eigen::Vector3d(0.12, 0, r.h_m));
  EXPECT_EQ(r.f3(), Eigen::Vector3d(0, 0, r.h_m + 0.15));
  // Each pinhole is c below its viewpoint.
  EXPECT_NEAR(r.camera1().pinhole().z(), 0.0, 1e-15);
}

TEST(Rig, FormatRoundTrips) {
  pg::Rig r = pg::default_rig();
  r.omni3.distortion = {0.01, -0.002, 1e-4, -2e-4};
  r.omni3.intrinsics.fx_px = 2711.25;
  r.mounting.rotation_rpy_rad = {0.01, -0.02, 0.3};
  const pg::Rig back = pg::parse_rig(pg::format_rig(r));
  EXPECT_EQ(back.omni3.distortion.k2, -0.002);
  EXPECT_EQ(back.omni3.intrinsics.fx_px, 2711.25);
  EXPECT_EQ(back.h_m, r.h_m);
  EXPECT_EQ(back.mounting.rotation_rpy_rad, r.mounting.rotation_rpy_rad);
  // R = Rz(yaw)·Ry(pitch)·Rx(roll): yaw alone rotates x toward y.
  pg::Mounting m;
  m.rotation_rpy_rad = {0, 0, M_PI / 2};
  EXPECT_LT((m.rotation() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

struct BadCase {
  const char* from;
  const char* to;
  const char* key;     // the dotted key the message must name
  const char* reason;  // a fragment of the reason
};

class RigErrors : public ::testing::TestWithParam<BadCase> {};

TEST_P(RigErrors, NamesKeyLineAndReason) {
  const BadCase& c = GetParam();
  const std::string msg = error_of(edited(c.from, c.to));
  ASSERT_FALSE(msg.empty()) << "accepted: " << c.to;
  EXPECT_NE(msg.find("rig.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find(c.key), std::string::npos) << msg;
  EXPECT_NE(msg.find(c.reason), std::string::npos) << msg;
  EXPECT_TRUE(std::regex_search(msg, std::regex("line [0-9]+"))) << msg;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, RigErrors,
    ::testing::Values(BadCase{"a_m: 0.030", "a_m: -0.030", "cameras.omni1.mirror.a_m", "out of range"},
                      BadCase{"b_m: 0.020", "b_m: abc", "cameras.omni1.mirror.b_m", "must be a number"},
                      BadCase{"r_min_m: 0.005", "r_min_m: 0.031", "cameras.omni1.mirror.r_min_m", "smaller than r_max_m"},
                      BadCase{"r_max_m: 0.030}", "r_max_m: 0.060}", "cameras.omni1.mirror.r_max_m", "rim beyond the image"},
                      BadCase{"fx_px: 2700.0", "fx_px: 5000.0", "cameras.omni1.mirror.r_max_m", "rim beyond the image"},
                      BadCase{"cx_px: 1279.5", "cx_px: 3000", "cameras.omni1.intrinsics.cx_px", "out of range"},
                      BadCase{"width_px: 2560", "width_px: 2560.5", "cameras.omni1.intrinsics.width_px", "integer"},
                      BadCase{"d_v_m: 0.15", "d_v_m: .nan", "rig.d_v_m", "finite"},
                      BadCase{"d_h_m: 0.12", "d_h_m: 0.12\n  d_hh_m: 0.1", "rig.d_hh_m", "unknown key"},
                      BadCase{"k1: 0.0", "k1: 0.0, k7: 1", "cameras.omni1.distortion.k7", "unknown key"},
                      BadCase{"format_version: 1", "format_version: 2", "format_version", "out of range"},
                      BadCase{"translation_m: [0.0, 0.0, 0.10]", "translation_m: [0.0, 0.10]", "mounting.translation_m", ""}));

TEST(Rig, MissingSectionAndFileAreNamed) {
  EXPECT_NE(error_of("format_version: 1\nrig: {h_m: 0.07, d_h_m: 0.12, d_v_m: 0.15}\n").find("cameras"), std::string::npos);
  try {
    pg::load_rig("/nonexistent/rig.yaml");
    FAIL() << "no error";
  } catch (const pg::RigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rig.yaml"), std::string::npos) << e.what();
  }
}
