// Rig file loader (format: calib/README.md). All validation lives here so a bad file is refused
// with the key, line and reason before any maths runs on it.
#include "panohead/geometry/rig.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include <Eigen/Geometry>

#include "panohead/config.hpp"

namespace panohead::geometry {

Eigen::Matrix3d Mounting::rotation() const {
  using Eigen::AngleAxisd;
  return (AngleAxisd(rotation_rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
          AngleAxisd(rotation_rpy_rad.y(), Eigen::Vector3d::UnitY()) *
          AngleAxisd(rotation_rpy_rad.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Rig default_rig() {
  Rig rig;
  rig.omni1 = CameraCalibration{};
  rig.omni3 = CameraCalibration{};
  rig.h_m = rig.omni1.mirror.c_m();
  rig.d_h_m = 0.12;
  rig.d_v_m = 0.15;
  return rig;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

CameraCalibration read_camera(const config::Section& cam) {
  CameraCalibration c;
  const auto m = cam.section("mirror", true);
  c.mirror.a_m = m.number("a_m", 1e-4, 1.0);
  c.mirror.b_m = m.number("b_m", 1e-4, 1.0);
  c.mirror.r_min_m = m.number("r_min_m", 0.0, 1.0);
  c.mirror.r_max_m = m.number("r_max_m", 1e-4, 1.0);
  if (c.mirror.r_min_m >= c.mirror.r_max_m) {
    m.fail("r_min_m", "must be smaller than r_max_m (" + std::to_string(c.mirror.r_max_m) + " m)");
  }
  const auto k = cam.section("intrinsics", true);
  c.intrinsics.width_px = static_cast<int>(k.integer("width_px", 16, 65536));
  c.intrinsics.height_px = static_cast<int>(k.integer("height_px", 16, 65536));
  c.intrinsics.fx_px = k.number("fx_px", 1.0, 1e6);
  c.intrinsics.fy_px = k.number("fy_px", 1.0, 1e6);
  c.intrinsics.cx_px = k.number("cx_px", -0.5, c.intrinsics.width_px - 0.5);
  c.intrinsics.cy_px = k.number("cy_px", -0.5, c.intrinsics.height_px - 0.5);
  c.intrinsics.skew = k.number("skew", -1e4, 1e4, 0.0);
  const auto d = cam.section("distortion");
  c.distortion.k1 = d.number("k1", -10.0, 10.0, 0.0);
  c.distortion.k2 = d.number("k2", -10.0, 10.0, 0.0);
  c.distortion.p1 = d.number("p1", -1.0, 1.0, 0.0);
  c.distortion.p2 = d.number("p2", -1.0, 1.0, 0.0);

  // The rim must image inside the sensor, otherwise the outer band of the calibrated region is lost.
  const OmniCamera camera(c, Eigen::Vector3d::Zero());
  const double r = c.mirror.r_max_m, z = c.mirror.z_of_r(r) - c.mirror.e_m();
  for (int i = 0; i < 360; ++i) {
    const double phi = 2.0 * kPi * i / 360.0;
    const Eigen::Vector3d dir(r * std::cos(phi), r * std::sin(phi), z);
    const Projection p = camera.project_direction(dir);
    if (p.status == Status::kUnreachable || p.status == Status::kDegenerate || !camera.in_image(p.pixel)) {
      std::ostringstream s;
      s << "rim beyond the image: the mirror rim (r = " << r << " m) images at pixel (" << p.pixel.x() << ", "
        << p.pixel.y() << "), outside the " << c.intrinsics.width_px << "x" << c.intrinsics.height_px << " image";
      m.fail("r_max_m", s.str());
    }
  }
  return c;
}

Rig read_rig(const config::Reader& reader) {
  const auto root = reader.root();
  root.integer("format_version", 1, 1);
  Rig rig;
  const auto g = root.section("rig", true);
  rig.h_m = g.number("h_m", 1e-3, 10.0);
  rig.d_h_m = g.number("d_h_m", 1e-3, 10.0);
  rig.d_v_m = g.number("d_v_m", 1e-3, 10.0);
  const auto cams = root.section("cameras", true);
  rig.omni1 = read_camera(cams.section("omni1", true));
  rig.omni3 = read_camera(cams.section("omni3", true));
  const auto mnt = root.section("mounting");
  const auto t = mnt.numbers("translation_m", 3, -10.0, 10.0, std::vector<double>{0.0, 0.0, 0.10});
  const auto rpy = mnt.numbers("rotation_rpy_rad", 3, -kPi, kPi, std::vector<double>{0.0, 0.0, 0.0});
  rig.mounting.translation_m = {t[0], t[1], t[2]};
  rig.mounting.rotation_rpy_rad = {rpy[0], rpy[1], rpy[2]};
  reader.finish();
  return rig;
}

}  // namespace

Rig load_rig(const std::string& path) {
  try {
    return read_rig(config::Reader::from_file(path));
  } catch (const config::ConfigError& e) {
    throw RigError(e.what());
  }
}

Rig parse_rig(const std::string& yaml_text, const std::string& name) {
  try {
    return read_rig(config::Reader::from_string(yaml_text, name));
  } catch (const config::ConfigError& e) {
    throw RigError(e.what());
  }
}

namespace {
std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string camera_block(const std::string& name, const CameraCalibration& c) {
  std::ostringstream s;
  s << "  " << name << ":\n"
    << "    mirror: {a_m: " << num(c.mirror.a_m) << ", b_m: " << num(c.mirror.b_m) << ", r_min_m: " << num(c.mirror.r_min_m)
    << ", r_max_m: " << num(c.mirror.r_max_m) << "}\n"
    << "    intrinsics: {width_px: " << c.intrinsics.width_px << ", height_px: " << c.intrinsics.height_px
    << ", fx_px: " << num(c.intrinsics.fx_px) << ", fy_px: " << num(c.intrinsics.fy_px) << ", cx_px: " << num(c.intrinsics.cx_px)
    << ", cy_px: " << num(c.intrinsics.cy_px) << ", skew: " << num(c.intrinsics.skew) << "}\n"
    << "    distortion: {k1: " << num(c.distortion.k1) << ", k2: " << num(c.distortion.k2) << ", p1: " << num(c.distortion.p1)
    << ", p2: " << num(c.distortion.p2) << "}\n";
  return s.str();
}
}  // namespace

std::string format_rig(const Rig& rig) {
  std::ostringstream s;
  s << "format_version: 1\n"
    << "rig:\n  h_m: " << num(rig.h_m) << "\n  d_h_m: " << num(rig.d_h_m) << "\n  d_v_m: " << num(rig.d_v_m) << "\n"
    << "cameras:\n"
    << camera_block("omni1", rig.omni1) << camera_block("omni3", rig.omni3) << "mounting:\n  translation_m: ["
    << num(rig.mounting.translation_m.x()) << ", " << num(rig.mounting.translation_m.y()) << ", "
    << num(rig.mounting.translation_m.z()) << "]\n  rotation_rpy_rad: [" << num(rig.mounting.rotation_rpy_rad.x()) << ", "
    << num(rig.mounting.rotation_rpy_rad.y()) << ", " << num(rig.mounting.rotation_rpy_rad.z()) << "]\n";
  return s.str();
}

}  // namespace panohead::geometry
