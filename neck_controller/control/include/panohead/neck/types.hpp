#pragma once
// Shared indices and small value types of the neck controller (docs/frames.md).
#include <array>
#include <cmath>
#include <cstdint>

namespace panohead::neck {

// Motor (drive) index, as on the CAN bus: 0 yaw, 1 motor A, 2 motor B.
inline constexpr int kMotorYaw = 0, kMotorA = 1, kMotorB = 2, kMotors = 3;
// Joint index: 0 yaw, 1 pitch, 2 roll.
inline constexpr int kYaw = 0, kPitch = 1, kRoll = 2, kJoints = 3;

using Vec3 = std::array<double, 3>;

inline constexpr double kPi = 3.14159265358979323846;
constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

inline bool all_finite(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

const char* joint_name(int joint);
const char* motor_name(int motor);

}  // namespace panohead::neck
