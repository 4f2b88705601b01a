// Model tests against analytic solutions (issue #4 "Must show"): electrical and mechanical
// first-order step responses and no-load speed within 2 %, the differential, stops, gravity,
// current limit, drive modes and integrator stability at the default parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "panohead/sim/differential.hpp"
#include "panohead/sim/plant.hpp"
#include "panohead/sim/rng.hpp"

namespace panohead::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

PlantInputs all_on(double va, double vb, double vy, double limit_a = 5.0) {
  PlantInputs in;
  const double v[3] = {vy, va, vb};
  for (int i = 0; i < kMotorCount; ++i) in.bridge[i] = {true, BridgeMode::voltage, v[i], limit_a};
  return in;
}

TEST(Motor, LockedRotorCurrentIsFirstOrderWithTauLOverR) {
  auto p = PlantParams::defaults();
  p.period_us = 20;  // sample the 0.1 ms electrical transient finely
  p.substeps = 1;
  Plant plant(p);
  PlantInputs in;
  in.rotor_locked = {true, true, true};
  in.bridge[kMotorA] = {true, BridgeMode::voltage, 2.0, 100.0};
  const auto& m = p.motor[kMotorA];
  const double tau_e = m.inductance_h / m.resistance_ohm, i_ss = 2.0 / m.resistance_ohm;
  for (int k = 1; k <= 50; ++k) {
    plant.step(in);
    const double t = k * 20e-6;
    const double expected = i_ss * (1.0 - std::exp(-t / tau_e));
    EXPECT_NEAR(plant.state().motor[kMotorA].current_a, expected, 0.02 * i_ss) << "t = " << t;
  }
  EXPECT_NEAR(plant.state().motor[kMotorA].current_a, i_ss, 0.02 * i_ss);
}

// A bare motor (no gearbox load) through the same current/mechanics functions the plant uses.
TEST(Motor, NoLoadSpeedAndMechanicalStepMatchFirstOrderModel) {
  MotorParams m;
  m.viscous_nm_s_per_rad = 0.0;
  m.coulomb_nm = 0.0;
  const double v = 12.0, h = 10e-6;
  const double decay = std::exp(-h * m.resistance_ohm / m.inductance_h);
  const double w_ss = v / m.back_emf_v_s_per_rad;  // no-load speed V/Ke
  const double tau_m = m.rotor_inertia_kg_m2 * m.resistance_ohm / (m.torque_constant_nm_per_a * m.back_emf_v_s_per_rad);
  ASSERT_GT(tau_m, 10 * m.inductance_h / m.resistance_ohm) << "first-order mechanical model needs τm ≫ τe";
  MotorState s;
  double t = 0.0;
  for (int k = 1; t < 8 * tau_m; ++k) {
    s.current_a = current_step(m, s.current_a, s.speed_rad_s, v, 24.0, 100.0, decay, &s.applied_v);
    motor_mech_step(m, s, 0.0, h, false);
    t = k * h;
    if (k % 50 == 0 && t > tau_m / 2) {
      EXPECT_NEAR(s.speed_rad_s, w_ss * (1.0 - std::exp(-t / tau_m)), 0.02 * w_ss) << "t = " << t;
    }
  }
  EXPECT_NEAR(s.speed_rad_s, w_ss, 0.02 * w_ss);
  EXPECT_NEAR(s.current_a, 0.0, 0.02 * v / m.resistance_ohm) << "no-load current vanishes without friction";
}

TEST(Plant, NoLoadJointSpeedIsVoverKeThroughGearWithFriction) {
  const auto p = PlantParams::defaults();
  Plant plant(p);
  const double v = 12.0;
  PlantInputs in;
  in.bridge[kYaw] = {true, BridgeMode::voltage, v, 10.0};
  for (int k = 0; k < 3000; ++k) plant.step(in);
  const auto& m = p.motor[kYaw];
  const double n = m.gear_ratio;
  // Steady state: Kt (V − Ke ω)/R = B ω + τc + b_joint ω / N²
  const double b_total = m.viscous_nm_s_per_rad + p.joint[kJointYaw].viscous_nm_s_per_rad / (n * n);
  const double w_motor = (m.torque_constant_nm_per_a * v / m.resistance_ohm - m.coulomb_nm) /
                         (m.torque_constant_nm_per_a * m.back_emf_v_s_per_rad / m.resistance_ohm + b_total);
  EXPECT_NEAR(plant.state().joint[kJointYaw].speed_rad_s, w_motor / n, 0.02 * w_motor / n);
  EXPECT_NEAR(plant.state().motor[kYaw].speed_rad_s, w_motor, 0.02 * w_motor);
  // and close to the ideal V/Ke (friction is a few per cent at most for this motor)
  EXPECT_NEAR(w_motor, v / m.back_emf_v_s_per_rad, 0.05 * v / m.back_emf_v_s_per_rad);
}

TEST(Plant, YawMechanicalStepIsFirstOrderWithReflectedInertia) {
  auto p = PlantParams::defaults();
  p.motor[kYaw].coulomb_nm = 0.0;
  p.motor[kYaw].backlash_rad = 0.0;
  Plant plant(p);
  const auto& m = p.motor[kYaw];
  const double n = m.gear_ratio, v = 6.0;
  const double j_eff = m.rotor_inertia_kg_m2 + p.joint[kJointYaw].inertia_kg_m2 / (n * n);
  const double b_eff = m.viscous_nm_s_per_rad + p.joint[kJointYaw].viscous_nm_s_per_rad / (n * n);
  const double kk = m.torque_constant_nm_per_a * m.back_emf_v_s_per_rad / m.resistance_ohm;
  const double tau_m = j_eff / (kk + b_eff);
  const double w_ss = m.torque_constant_nm_per_a * v / m.resistance_ohm / (kk + b_eff);
  PlantInputs in;
  in.bridge[kYaw] = {true, BridgeMode::voltage, v, 100.0};
  const double dt = p.period_us * 1e-6;
  for (int k = 1; k * dt < 6 * tau_m; ++k) {
    plant.step(in);
    const double t = k * dt;
    if (t > tau_m / 2) {
      EXPECT_NEAR(plant.state().motor[kYaw].speed_rad_s, w_ss * (1.0 - std::exp(-t / tau_m)), 0.02 * w_ss) << "t = " << t;
    }
  }
}

TEST(Plant, YawHomeFlagIsClosedExactlyPastItsEdge) {
  PlantParams p = PlantParams::defaults();
  p.yaw_home_flag.edge_rad = 0.2;
  for (const double yaw_rad : {-1.5, 0.19, 0.21, 1.5}) {
    p.initial_joint_rad[kJointYaw] = yaw_rad;
    EXPECT_EQ(Plant(p).yaw_home_flag_closed(), yaw_rad > 0.2) << yaw_rad;
  }
  p.yaw_home_flag.fitted = false;
  EXPECT_FALSE(Plant(p).yaw_home_flag_closed());
}

TEST(Differential, MapsAndInvertsExactly) {
  Rng rng(7);
  for (int k = 0; k < 1000; ++k) {
    const double a = (rng.uniform() - 0.5) * 2.0, b = (rng.uniform() - 0.5) * 2.0;
    const auto q = differential::joints_from_outputs({a, b});
    EXPECT_DOUBLE_EQ(q.pitch, (a + b) / 2.0);
    EXPECT_DOUBLE_EQ(q.roll, (a - b) / 2.0);
    const auto back = differential::outputs_from_joints(q);
    EXPECT_DOUBLE_EQ(back.a, a);
    EXPECT_DOUBLE_EQ(back.b, b);
    // Energy consistency: joint power equals gear-output power for any torques and velocities.
    const double ta = rng.uniform() - 0.5, tb = rng.uniform() - 0.5, wa = rng.uniform(), wb = rng.uniform() - 1.0;
    const auto tj = differential::joint_torques_from_outputs({ta, tb});
    const auto wj = differential::joints_from_outputs({wa, wb});
    EXPECT_NEAR(tj.pitch * wj.pitch + tj.roll * wj.roll, ta * wa + tb * wb, 1e-15);
    const auto t_back = differential::output_torques_from_joints(tj);
    EXPECT_DOUBLE_EQ(t_back.a, ta);
    EXPECT_DOUBLE_EQ(t_back.b, tb);
  }
}

TEST(Differential, PlantPitchAndRollFollowMotorAnglesOverGearRatio) {
  auto p = PlantParams::defaults();
  p.gravity.head_mass_kg = 0.0;
  Plant plant(p);
  // Equal voltages: pure pitch; opposite: pure roll.
  auto in = all_on(3.0, 3.0, 0.0);
  for (int k = 0; k < 100; ++k) plant.step(in);
  EXPECT_NEAR(plant.state().joint[kJointRoll].angle_rad, 0.0, 1e-9);
  EXPECT_GT(plant.state().joint[kJointPitch].angle_rad, 2 * kDeg);
  for (int k = 0; k < 300; ++k) plant.step(all_on(0.0, 0.0, 0.0));  // settle
  const auto& s = plant.state();
  const double na = p.motor[kMotorA].gear_ratio, nb = p.motor[kMotorB].gear_ratio;
  const auto q = differential::joints_from_outputs({s.motor[kMotorA].angle_rad / na, s.motor[kMotorB].angle_rad / nb});
  // Joint and motor sides agree up to the gear play (backlash + elastic deflection).
  const double play = p.motor[kMotorA].backlash_rad;
  EXPECT_NEAR(s.joint[kJointPitch].angle_rad, q.pitch, play);
  EXPECT_NEAR(s.joint[kJointRoll].angle_rad, q.roll, play);
  Plant roll_plant(p);
  for (int k = 0; k < 100; ++k) roll_plant.step(all_on(3.0, -3.0, 0.0));
  EXPECT_NEAR(roll_plant.state().joint[kJointPitch].angle_rad, 0.0, 1e-9);
  EXPECT_GT(roll_plant.state().joint[kJointRoll].angle_rad, 2 * kDeg);
}

TEST(Stops, PitchAndRollStopsHoldAtFullTorqueYawHasNone) {
  const auto p = PlantParams::defaults();
  const double limit_a = 5.0;
  // Joint torque available: both motors (pitch) at the current limit through 138:1.
  const double tau_max = 2 * p.motor[kMotorA].torque_constant_nm_per_a * limit_a * p.motor[kMotorA].gear_ratio;
  const double allowed = tau_max / p.stop.stiffness_nm_per_rad * 1.2 + 1e-4;
  {
    Plant plant(p);
    const auto in = all_on(24.0, 24.0, 0.0, limit_a);
    double max_pitch = -1.0;
    for (int k = 0; k < 3000; ++k) {
      plant.step(in);
      max_pitch = std::max(max_pitch, plant.state().joint[kJointPitch].angle_rad);
    }
    // Impact at full speed overshoots elastically (bounded), then the stop holds the static load.
    EXPECT_LT(max_pitch, 41 * kDeg);
    EXPECT_LT(plant.state().joint[kJointPitch].angle_rad, 40 * kDeg + allowed);
    EXPECT_GT(plant.state().joint[kJointPitch].angle_rad, 40 * kDeg);
    EXPECT_TRUE(plant.state().stop_max[kJointPitch]);
    EXPECT_NEAR(plant.state().joint[kJointPitch].speed_rad_s, 0.0, 1e-3);
  }
  {
    Plant plant(p);
    const auto in = all_on(-24.0, 24.0, 0.0, limit_a);
    for (int k = 0; k < 3000; ++k) plant.step(in);
    EXPECT_LT(plant.state().joint[kJointRoll].angle_rad, -30 * kDeg);
    EXPECT_GT(plant.state().joint[kJointRoll].angle_rad, -30 * kDeg - allowed);
    EXPECT_TRUE(plant.state().stop_min[kJointRoll]);
  }
  {
    Plant plant(p);
    const auto in = all_on(0.0, 0.0, 24.0, limit_a);
    for (int k = 0; k < 3000; ++k) plant.step(in);
    EXPECT_GT(plant.state().joint[kJointYaw].angle_rad, 100 * kDeg) << "yaw must not be stopped mechanically";
  }
}

TEST(Gravity, TorqueIsMinusGradientOfPotentialAndHeadFallsOntoStop) {
  const auto p = PlantParams::defaults();
  const auto& g = p.gravity;
  auto potential = [&](double pitch, double roll) {
    return g.head_mass_kg * g.g_m_s2 * (g.com_forward_m * std::sin(pitch) + g.com_up_m * std::cos(pitch) * std::cos(roll));
  };
  for (double pitch : {-0.6, -0.1, 0.0, 0.3, 0.69})
    for (double roll : {-0.5, 0.0, 0.2}) {
      const double e = 1e-6;
      const auto t = gravity_torque(g, pitch, roll);
      EXPECT_NEAR(t.pitch_nm, -(potential(pitch + e, roll) - potential(pitch - e, roll)) / (2 * e), 1e-6);
      EXPECT_NEAR(t.roll_nm, -(potential(pitch, roll + e) - potential(pitch, roll - e)) / (2 * e), 1e-6);
    }
  // Drives off: the forward centre of mass tips the face down onto the −40° stop.
  Plant plant(p);
  for (int k = 0; k < 5000; ++k) plant.step(PlantInputs{});
  EXPECT_LT(plant.state().joint[kJointPitch].angle_rad, -39.9 * kDeg);
  EXPECT_TRUE(plant.state().stop_min[kJointPitch]);
}

TEST(Brake, HoldsTheUnpoweredHeadReleasesWhenPoweredOrByHand) {
  auto p = PlantParams::defaults();
  p.motor[kMotorA].brake_holding_nm = p.motor[kMotorB].brake_holding_nm = 0.05;
  // Drives off, brakes engaged: the head only settles into the gears' play and compliance
  // (backlash 0.1° total) instead of falling onto the −40° stop.
  Plant braked(p);
  for (int k = 0; k < 5000; ++k) braked.step(PlantInputs{});
  EXPECT_GT(braked.state().joint[kJointPitch].angle_rad, -0.1 * kDeg);
  EXPECT_FALSE(braked.state().stop_min[kJointPitch]);
  EXPECT_TRUE(braked.state().brake_engaged[kMotorA]);
  EXPECT_TRUE(braked.state().brake_engaged[kMotorB]);
  EXPECT_FALSE(braked.state().brake_engaged[kYaw]) << "no brake fitted on yaw";
  EXPECT_EQ(braked.state().motor[kMotorA].speed_rad_s, 0.0) << "the brake sticks the shaft";
  // The manual release lever frees the unpowered head: it falls onto its stop as without brakes.
  PlantInputs lever;
  lever.brakes_released_by_hand = true;
  for (int k = 0; k < 5000; ++k) braked.step(lever);
  EXPECT_LT(braked.state().joint[kJointPitch].angle_rad, -39.9 * kDeg);
  EXPECT_FALSE(braked.state().brake_engaged[kMotorA]);
  // A powered bridge releases its brake (power-off brake): the shaft is driven.
  Plant driven(p);
  const auto in = all_on(2.0, 2.0, 0.0, 2.0);
  for (int k = 0; k < 200; ++k) driven.step(in);
  EXPECT_FALSE(driven.state().brake_engaged[kMotorA]);
  EXPECT_GT(driven.state().motor[kMotorA].speed_rad_s, 10.0);
  // Load above the holding torque: the brake slips (it is a friction clutch, not a lock).
  auto weak = p;
  weak.motor[kMotorA].brake_holding_nm = weak.motor[kMotorB].brake_holding_nm = 1e-4;
  Plant slipping(weak);
  for (int k = 0; k < 5000; ++k) slipping.step(PlantInputs{});
  EXPECT_LT(slipping.state().joint[kJointPitch].angle_rad, -1.0 * kDeg);
}

TEST(Drive, CurrentLimitChopsVoltageAndModesHandleSag) {
  const auto p = PlantParams::defaults();
  Plant plant(p);
  PlantInputs in;
  in.rotor_locked[kMotorA] = true;
  in.bridge[kMotorA] = {true, BridgeMode::voltage, 24.0, 2.0};
  for (int k = 0; k < 50; ++k) {
    plant.step(in);
    EXPECT_LE(std::abs(plant.state().motor[kMotorA].current_a), 2.0 + 1e-9);
  }
  EXPECT_NEAR(plant.state().motor[kMotorA].current_a, 2.0, 1e-6);
  EXPECT_NEAR(plant.state().motor[kMotorA].applied_v, 2.0 * p.motor[kMotorA].resistance_ohm, 1e-3);
  // Voltage mode compensates a sagging bus; duty mode scales with it.
  BridgeCommand c{true, BridgeMode::voltage, 12.0, 2.0};
  EXPECT_DOUBLE_EQ(bridge_voltage(c, 20.0, 24.0), 12.0);
  EXPECT_DOUBLE_EQ(bridge_voltage(c, 10.0, 24.0), 10.0);
  c.mode = BridgeMode::duty;
  EXPECT_DOUBLE_EQ(bridge_voltage(c, 20.0, 24.0), 10.0);
  c.output_on = false;
  EXPECT_DOUBLE_EQ(bridge_voltage(c, 20.0, 24.0), 0.0);
  // Injected sag lowers the bus seen by the plant.
  in.supply_sag_v = 5.0;
  plant.step(in);
  EXPECT_NEAR(plant.state().bus_voltage_v, 19.0, 1e-12);
}

TEST(Backlash, MotorCrossesHalfThePlayBeforeTheJointMoves) {
  auto p = PlantParams::defaults();
  Plant plant(p);  // starts with the gear centred in its play
  PlantInputs in;
  in.bridge[kYaw] = {true, BridgeMode::voltage, 0.5, 5.0};
  const auto& s = plant.state();
  const double n = p.motor[kYaw].gear_ratio, half_play = p.motor[kYaw].backlash_rad / 2.0;
  double out_prev = 0.0, out_at_contact = -1.0;
  for (int k = 0; k < 200 && out_at_contact < 0; ++k) {
    out_prev = s.motor[kYaw].angle_rad / n;
    plant.step(in);
    if (s.joint[kJointYaw].angle_rad > 1e-12) out_at_contact = s.motor[kYaw].angle_rad / n;
    else EXPECT_EQ(s.gear_torque_nm[kYaw], 0.0) << "no torque inside the dead band";
  }
  ASSERT_GT(out_at_contact, 0.0) << "joint never moved";
  EXPECT_GE(out_at_contact, half_play);
  EXPECT_LE(out_prev, half_play + 1e-12) << "joint moved before the play was taken up";
}

TEST(Integrator, StableAndConvergedAtDefaultParameters) {
  auto fine = PlantParams::defaults();
  fine.substeps = 200;
  const auto coarse = PlantParams::defaults();
  ASSERT_EQ(validate(coarse), "");
  Rng rng(3);
  double max_diff = 0.0;
  // Bang-bang into the stops and back (the hardest case for the stiff contacts), 20 vs 200 sub-steps.
  Plant c(coarse), d(fine);
  PlantInputs in = all_on(0, 0, 0, 4.0);
  for (int k = 0; k < 4000; ++k) {
    if (k % 250 == 0) in = all_on((rng.uniform() - 0.5) * 48, (rng.uniform() - 0.5) * 48, (rng.uniform() - 0.5) * 48, 4.0);
    c.step(in);
    d.step(in);
    for (int j = 0; j < kJointCount; ++j) {
      ASSERT_TRUE(std::isfinite(c.state().joint[j].angle_rad));
      max_diff = std::max(max_diff, std::abs(c.state().joint[j].angle_rad - d.state().joint[j].angle_rad));
    }
    for (int m = 0; m < kMotorCount; ++m) ASSERT_LE(std::abs(c.state().motor[m].current_a), 4.0 + 1e-9);
  }
  EXPECT_LT(max_diff, 0.2 * kDeg) << "20 sub-steps must agree with 200 sub-steps";
  EXPECT_LE(c.state().joint[kJointPitch].angle_rad, 41 * kDeg);
  EXPECT_GE(c.state().joint[kJointPitch].angle_rad, -41 * kDeg);
}

TEST(Params, ValidateRejectsTooStiffContactsForTheSubstep) {
  auto p = PlantParams::defaults();
  EXPECT_EQ(validate(p), "");
  p.substeps = 1;
  EXPECT_NE(validate(p).find("too stiff"), std::string::npos) << validate(p);
  p = PlantParams::defaults();
  p.initial_joint_rad[kJointPitch] = 50 * kDeg;
  EXPECT_NE(validate(p), "");
}

}  // namespace
}  // namespace panohead::sim
