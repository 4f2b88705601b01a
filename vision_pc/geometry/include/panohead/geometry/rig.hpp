#pragma once
// The stereo rig (SPEC §2, docs/frames.md) and its YAML calibration file (calib/README.md).
//
// Rig frame: right-handed, z up, x from the 2-omni axis toward 1-omni, origin at the virtual
// 2-omni pinhole. Viewpoints F1 = (D_H, 0, h), F2 = (0, 0, h) (virtual 2-omni, no camera),
// F3 = (0, 0, h + D_V). The virtual 2-omni ("1-desired") camera is a copy of the 1-omni camera at F2.
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "panohead/geometry/camera.hpp"

namespace panohead::geometry {

struct Mounting {
  Eigen::Vector3d translation_m = Eigen::Vector3d(0.0, 0.0, 0.10);
  Eigen::Vector3d rotation_rpy_rad = Eigen::Vector3d::Zero();  // roll, pitch, yaw
  // R_HR = Rz(yaw)·Ry(pitch)·Rx(roll): p_head = R_HR · p_rig + t_HR.
  Eigen::Matrix3d rotation() const;
};

struct Rig {
  double h_m = 0.0;
  double d_h_m = 0.12;
  double d_v_m = 0.15;
  CameraCalibration omni1;
  CameraCalibration omni3;
  Mounting mounting;

  Eigen::Vector3d f1() const { return {d_h_m, 0.0, h_m}; }
  Eigen::Vector3d f2() const { return {0.0, 0.0, h_m}; }
  Eigen::Vector3d f3() const { return {0.0, 0.0, h_m + d_v_m}; }
  OmniCamera camera1() const { return OmniCamera(omni1, f1()); }
  OmniCamera camera3() const { return OmniCamera(omni3, f3()); }
  // The virtual 2-omni camera (1-desired): the 1-omni mirror and camera moved to F2.
  OmniCamera camera2() const { return OmniCamera(omni1, f2()); }
};

// SPEC §2's default rig (the content of calib/default_rig.yaml).
Rig default_rig();

class RigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads and validates a rig file; throws RigError naming the file, the key, the line and the
// reason (unknown key, out-of-range value, r_min ≥ r_max, rim beyond the image, …).
Rig load_rig(const std::string& path);
Rig parse_rig(const std::string& yaml_text, const std::string& name = "<string>");
// Writes `rig` in the rig-file format (format_version 1) that load_rig reads back.
std::string format_rig(const Rig& rig);

}  // namespace panohead::geometry
