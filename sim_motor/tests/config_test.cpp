// config/sim_motor.yaml: the shipped file loads and matches the model defaults; bad values are
// refused naming the key.
#include <gtest/gtest.h>

#include <numbers>

#include "panohead/config.hpp"
#include "panohead/sim/sim_config.hpp"

#ifndef PANOHEAD_SOURCE_DIR
#error "PANOHEAD_SOURCE_DIR must point at the repository"
#endif

namespace panohead::sim {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    load_sim_config_text(yaml, "test.yaml");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(SimConfig, ShippedFileLoadsWithSpecValues) {
  const auto c = load_sim_config_file(std::string(PANOHEAD_SOURCE_DIR) + "/config/sim_motor.yaml");
  const auto& p = c.plant;
  EXPECT_EQ(p.period_us, 1000);
  EXPECT_DOUBLE_EQ(p.motor[kMotorA].gear_ratio, 138.0);
  EXPECT_DOUBLE_EQ(p.motor[kMotorB].gear_ratio, 138.0);
  EXPECT_LT(p.motor[kYaw].gear_ratio, 138.0);
  EXPECT_NEAR(p.motor[kMotorA].inductance_h, 0.24e-3, 1e-12);
  EXPECT_NEAR(p.motor[kMotorA].rotor_inertia_kg_m2, 1.08e-6, 1e-15);
  EXPECT_NEAR(p.joint[kJointPitch].stop_max_rad, 40.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_NEAR(p.joint[kJointRoll].stop_min_rad, -30.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_FALSE(p.joint[kJointYaw].has_stops);
  EXPECT_EQ(p.encoder.counts_per_rev(), 2000);
  EXPECT_DOUBLE_EQ(p.drive.command_timeout_s, 0.010);
  EXPECT_EQ(validate(p), "");
}

TEST(SimConfig, YawHomeFlagIsFittedByDefaultAndConfigurable) {
  const auto shipped = load_sim_config_file(std::string(PANOHEAD_SOURCE_DIR) + "/config/sim_motor.yaml").plant;
  EXPECT_TRUE(shipped.yaw_home_flag.fitted);
  EXPECT_DOUBLE_EQ(shipped.yaw_home_flag.edge_rad, 0.0);
  const auto p = load_sim_config_text("joints:\n  yaw:\n    home_flag: false\n    home_flag_edge_deg: 12.5\n").plant;
  EXPECT_FALSE(p.yaw_home_flag.fitted);
  EXPECT_NEAR(p.yaw_home_flag.edge_rad, 12.5 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_NE(error_of("joints:\n  yaw:\n    home_flag_edge_deg: 95\n").find("joints.yaw.home_flag_edge_deg"), std::string::npos);
}

TEST(SimConfig, EmptyFileGivesDefaults) {
  const auto c = load_sim_config_text("{}\n");
  EXPECT_EQ(c.plant.motor[kMotorA].gear_ratio, PlantParams::defaults().motor[kMotorA].gear_ratio);
}

TEST(SimConfig, BadValuesAreRefusedNamingTheKey) {
  EXPECT_NE(error_of("plant:\n  period_us: 50\n").find("plant.period_us"), std::string::npos);
  EXPECT_NE(error_of("pitch_roll_motor:\n  resistance_ohm: -1\n").find("pitch_roll_motor.resistance_ohm"), std::string::npos);
  EXPECT_NE(error_of("plant:\n  perod_us: 1000\n").find("unknown key 'plant.perod_us'"), std::string::npos);
  EXPECT_NE(error_of("joints:\n  pitch:\n    initial_deg: 45\n").find("joints.pitch.initial_deg"), std::string::npos);
  EXPECT_NE(error_of("supply:\n  undervoltage_v: 30\n").find("supply.undervoltage_v"), std::string::npos);
  EXPECT_NE(error_of("plant:\n  substeps: 1\n").find("too stiff"), std::string::npos);
  EXPECT_NE(error_of("encoder:\n  index_deg: 360\n").find("encoder.index_deg"), std::string::npos);
  EXPECT_NE(error_of("gravity: [1, 2]\n"), "");
}

}  // namespace
}  // namespace panohead::sim
