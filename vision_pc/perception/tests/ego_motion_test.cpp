#include "panohead/perception/ego_motion.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <numbers>

namespace panohead::perception {
namespace {

TEST(EgoMotion, HeadRotationFollowsFramesMd) {
  const Eigen::Vector3d face(1, 0, 0);
  // Positive yaw turns the face toward +y; positive pitch raises it; positive roll drops the right ear
  // (the head's +y axis, its left, goes up: top tilts toward −y).
  EXPECT_GT((head_rotation({0, 0.3, 0, 0}) * face).y(), 0.2);
  EXPECT_GT((head_rotation({0, 0, 0.3, 0}) * face).z(), 0.2);
  EXPECT_LT((head_rotation({0, 0, 0, 0.3}) * Eigen::Vector3d(0, 0, 1)).y(), -0.2);
}

TEST(EgoMotion, RelativeRotationMapsCurrentToPreviousDirections) {
  const JointSample a{0, 0.1, 0.05, -0.02}, b{1, 0.3, -0.1, 0.04};
  const Eigen::Matrix3d r_hr = head_rotation({0, 0.01, 0.02, 0.03});
  const Eigen::Vector3d world(0.3, -0.8, 0.5);
  // The same base-frame direction seen in the rig frame at a and at b.
  const Eigen::Vector3d da = (head_rotation(a) * r_hr).transpose() * world;
  const Eigen::Vector3d db = (head_rotation(b) * r_hr).transpose() * world;
  EXPECT_LT((relative_rig_rotation(a, b, r_hr) * db - da).norm(), 1e-12);
}

TEST(JointTrack, InterpolatesAndRefusesStaleQueries) {
  JointTrack t(50'000'000);
  ASSERT_TRUE(t.add({0, 0.0, 0.0, 0.0}));
  ASSERT_TRUE(t.add({100'000'000, 1.0, -0.5, 0.2}));
  EXPECT_FALSE(t.add({50'000'000, 0, 0, 0})) << "out of order";
  const auto mid = t.at(25'000'000);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->yaw_rad, 0.25, 1e-12);
  EXPECT_NEAR(mid->pitch_rad, -0.125, 1e-12);
  EXPECT_TRUE(t.at(140'000'000));   // 40 ms after the last sample: within the age limit
  EXPECT_FALSE(t.at(200'000'000));  // 100 ms after: too old
}

std::string write_tmp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(JointTrack, LoadsCsvAndNamesMalformedLines) {
  const auto good = write_tmp("js_good.csv", "stamp_s,yaw_rad,pitch_rad,roll_rad\n0.0,0,0,0\n0.3,0.1,0.2,0.3\n");
  const auto t = JointTrack::from_csv(good);
  EXPECT_EQ(t.size(), 2u);
  const auto mid = t.at(150'000'000);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->roll_rad, 0.15, 1e-12);
  const auto bad = write_tmp("js_bad.csv", "stamp_s,yaw_rad,pitch_rad,roll_rad\n0.0,0,0,0\n0.5,zero,0,0\n");
  try {
    JointTrack::from_csv(bad);
    FAIL() << "accepted a malformed file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(JointTrack::from_csv(write_tmp("js_hdr.csv", "t,yaw\n0,0\n")), std::runtime_error);
  EXPECT_THROW(JointTrack::from_csv(::testing::TempDir() + "does_not_exist.csv"), std::runtime_error);
}

}  // namespace
}  // namespace panohead::perception
