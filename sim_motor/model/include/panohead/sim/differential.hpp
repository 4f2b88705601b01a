#pragma once
// The pitch/roll differential (SPEC §1, docs/frames.md): two gear outputs φA, φB (motor angle /
// gear ratio) drive pitch = (φA + φB)/2 and roll = (φA − φB)/2. Its inverse is φA = pitch + roll,
// φB = pitch − roll. Torques follow from virtual work, τ_p δp + τ_r δr = τA δφA + τB δφB for all
// δ, with δφA = δp + δr and δφB = δp − δr:
//   τ_pitch = τA + τB,  τ_roll = τA − τB    (gear output torques → joint torques)
//   τA = (τ_pitch + τ_roll)/2,  τB = (τ_pitch − τ_roll)/2   (joint torques → gear outputs)
// Units: radians and N·m at the gear outputs / joints.
namespace panohead::sim::differential {

struct PitchRoll {
  double pitch = 0.0;
  double roll = 0.0;
};
struct AB {
  double a = 0.0;
  double b = 0.0;
};

constexpr PitchRoll joints_from_outputs(AB phi) { return {(phi.a + phi.b) / 2.0, (phi.a - phi.b) / 2.0}; }
constexpr AB outputs_from_joints(PitchRoll q) { return {q.pitch + q.roll, q.pitch - q.roll}; }
constexpr PitchRoll joint_torques_from_outputs(AB tau) { return {tau.a + tau.b, tau.a - tau.b}; }
constexpr AB output_torques_from_joints(PitchRoll tau) { return {(tau.pitch + tau.roll) / 2.0, (tau.pitch - tau.roll) / 2.0}; }

}  // namespace panohead::sim::differential
