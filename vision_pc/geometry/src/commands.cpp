// vision_pc subcommands of the geometry library: geometry (project / triangulate / rectify /
// unwarp), mirror-design and calibrate. The CSV contract of `geometry project|triangulate` is used
// by acceptance tests: keep headers, column order and the valid=0 convention (empty numbers) exactly.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.hpp"
#include "csv.hpp"
#include "panohead/cli.hpp"
#include "panohead/geometry/calibrate.hpp"
#include "panohead/geometry/design.hpp"
#include "panohead/geometry/rig.hpp"
#include "panohead/geometry/stereo.hpp"
#include "panohead/geometry/unwarp.hpp"

namespace panohead::vision {

namespace {

namespace pg = panohead::geometry;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Exit codes: 0 ok, 1 bad input data (file, rig, CSV row), 2 usage.
class DataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

double parse_number(const cli::Parser& p, const std::string& name, double lo, double hi) {
  const std::string s = p.value_or(name, "");
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream m;
    m << "option '--" << name << "': expected a number in [" << lo << ", " << hi << "], got '" << s << "'";
    throw cli::UsageError(m.str());
  }
  return v;
}

std::string required(const cli::Parser& p, const std::string& name) {
  auto v = p.value(name);
  if (!v || v->empty()) throw cli::UsageError("option '--" + name + "' is required (see --help)");
  return *v;
}

pg::csv::Table read_csv(const std::string& path, const std::vector<std::string>& columns) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open for reading");
  return pg::csv::read(in, columns, path);
}

pg::Rig load(const std::string& path) {
  try {
    return pg::load_rig(path);
  } catch (const pg::RigError& e) {
    throw DataError(std::string("calibration: ") + e.what());
  }
}

// Runs `body`, mapping every error to a message on stderr and an exit code, never a crash.
int guarded(const std::string& name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const cli::UsageError& e) {
    std::cerr << "vision_pc " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const pg::csv::CsvError& e) {
    std::cerr << "vision_pc " << name << ": " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "vision_pc " << name << ": " << e.what() << "\n";
    return 1;
  }
}

std::string cell(double v) { return pg::csv::number(v); }

int geometry_project(int argc, char** argv) {
  cli::Parser p("vision_pc geometry project", "Project rig-frame points (x,y,z in m) into the 1-omni and 3-omni images.");
  p.option("calib", "FILE", "rig file (calib/README.md)").option("points", "IN.csv", "rows x,y,z (metres, rig frame); optional header");
  p.epilog("stdout: CSV header u1,v1,u3,v3,valid; valid=0 rows (outside either camera's valid region) have empty numbers.");
  p.parse(argc, argv, 2);
  if (p.answer_help_or_version(std::cout)) return 0;
  const pg::Rig rig = load(required(p, "calib"));
  const auto table = read_csv(required(p, "points"), {"x", "y", "z"});
  const pg::OmniCamera c1 = rig.camera1(), c3 = rig.camera3();
  std::ostringstream out;
  out << "u1,v1,u3,v3,valid\n";
  for (const auto& r : table.rows) {
    const Eigen::Vector3d x(r[0], r[1], r[2]);
    const pg::Projection p1 = c1.project(x), p3 = c3.project(x);
    if (p1.valid() && p3.valid()) {
      out << cell(p1.pixel.x()) << ',' << cell(p1.pixel.y()) << ',' << cell(p3.pixel.x()) << ',' << cell(p3.pixel.y()) << ",1\n";
    } else {
      out << ",,,,0\n";
    }
  }
  std::cout << out.str() << std::flush;
  return 0;
}

pg::StereoOptions stereo_options(const cli::Parser& p) {
  pg::StereoOptions o;
  o.sigma_px = parse_number(p, "sigma-px", 0.0, 100.0);
  o.epipole_band_rad = parse_number(p, "epipole-band-deg", 0.0, 45.0) * kDeg;
  return o;
}

void stereo_cli_options(cli::Parser& p) {
  p.option("calib", "FILE", "rig file (calib/README.md)").option("pairs", "IN.csv", "rows u1,v1,u3,v3 (pixels); optional header");
  p.option("sigma-px", "PX", "pixel noise (1 sigma) for sigma_depth_m, [0, 100]", "0.5");
  p.option("epipole-band-deg", "DEG", "half-width of the singular band at azimuth 0/180 deg (rectify), [0, 45]", "5");
}

int geometry_triangulate(int argc, char** argv) {
  cli::Parser p("vision_pc geometry triangulate", "Triangulate 1-omni/3-omni pixel pairs (least squares, rays from F1 and F3).");
  stereo_cli_options(p);
  p.epilog("stdout: CSV header x,y,z,azimuth_rad,elevation_rad,depth_m,sigma_depth_m,valid (angles seen from F2,\n"
           "depth = horizontal distance from the z axis); valid=0 rows have empty numbers.");
  p.parse(argc, argv, 2);
  if (p.answer_help_or_version(std::cout)) return 0;
  const pg::StereoRig stereo(load(required(p, "calib")), stereo_options(p));
  const auto table = read_csv(required(p, "pairs"), {"u1", "v1", "u3", "v3"});
  std::ostringstream out;
  out << "x,y,z,azimuth_rad,elevation_rad,depth_m,sigma_depth_m,valid\n";
  for (const auto& r : table.rows) {
    const pg::Triangulation t = stereo.triangulate({r[0], r[1]}, {r[2], r[3]});
    if (t.valid()) {
      out << cell(t.point_m.x()) << ',' << cell(t.point_m.y()) << ',' << cell(t.point_m.z()) << ',' << cell(t.azimuth_rad)
          << ',' << cell(t.elevation_rad) << ',' << cell(t.depth_m) << ',' << cell(t.sigma_depth_m) << ",1\n";
    } else {
      out << ",,,,,,,0\n";
    }
  }
  std::cout << out.str() << std::flush;
  return 0;
}

int geometry_rectify(int argc, char** argv) {
  cli::Parser p("vision_pc geometry rectify", "Rectify 1-omni/3-omni pairs to the virtual 1-desired camera (SPEC §2) and apply Eq. 14.");
  stereo_cli_options(p);
  p.epilog("stdout: CSV header u2,v2,azimuth_rad,elevation2_rad,elevation3_rad,depth_eq14_m,valid; valid=0 rows\n"
           "(epipole band, centre disc, outside the valid region) have empty numbers.");
  p.parse(argc, argv, 2);
  if (p.answer_help_or_version(std::cout)) return 0;
  const pg::StereoRig stereo(load(required(p, "calib")), stereo_options(p));
  const auto table = read_csv(required(p, "pairs"), {"u1", "v1", "u3", "v3"});
  std::ostringstream out;
  out << "u2,v2,azimuth_rad,elevation2_rad,elevation3_rad,depth_eq14_m,valid\n";
  for (const auto& r : table.rows) {
    const pg::Rectified1Desired d = stereo.rectify_1desired({r[0], r[1]}, {r[2], r[3]});
    if (d.valid()) {
      out << cell(d.pixel_1desired.x()) << ',' << cell(d.pixel_1desired.y()) << ',' << cell(d.azimuth_rad) << ','
          << cell(d.elevation2_rad) << ',' << cell(d.elevation3_rad) << ',' << cell(d.depth_eq14_m) << ",1\n";
    } else {
      out << ",,,,,,0\n";
    }
  }
  std::cout << out.str() << std::flush;
  return 0;
}

int geometry_unwarp(int argc, char** argv) {
  cli::Parser p("vision_pc geometry unwarp", "Unwarp one omni image to a panorama (cylindrical or equirectangular).");
  p.option("calib", "FILE", "rig file").option("camera", "NAME", "omni1 or omni3", "omni1");
  p.option("in", "IMAGE", "input omni image").option("out", "IMAGE", "output panorama (any cv::imwrite format)");
  p.option("width", "PX", "panorama width", "2048").option("height", "PX", "panorama height", "512");
  p.option("projection", "NAME", "cylindrical or equirectangular", "cylindrical");
  p.parse(argc, argv, 2);
  if (p.answer_help_or_version(std::cout)) return 0;
  const pg::Rig rig = load(required(p, "calib"));
  const std::string cam = p.value_or("camera", "omni1");
  if (cam != "omni1" && cam != "omni3") throw cli::UsageError("option '--camera': expected omni1 or omni3, got '" + cam + "'");
  const std::string proj = p.value_or("projection", "cylindrical");
  if (proj != "cylindrical" && proj != "equirectangular") {
    throw cli::UsageError("option '--projection': expected cylindrical or equirectangular, got '" + proj + "'");
  }
  const pg::OmniCamera camera = cam == "omni1" ? rig.camera1() : rig.camera3();
  const auto spec = pg::PanoramaSpec::for_mirror(
      camera.calibration().mirror, static_cast<int>(parse_number(p, "width", 16, 32768)), static_cast<int>(parse_number(p, "height", 16, 32768)),
      proj == "cylindrical" ? pg::PanoramaProjection::kCylindrical : pg::PanoramaProjection::kEquirectangular);
  const std::string in_path = required(p, "in"), out_path = required(p, "out");
  const cv::Mat src = cv::imread(in_path, cv::IMREAD_UNCHANGED);
  if (src.empty()) throw DataError(in_path + ": cannot read image");
  const auto& k = camera.calibration().intrinsics;
  if (src.cols != k.width_px || src.rows != k.height_px) {
    throw DataError(in_path + ": image is " + std::to_string(src.cols) + "x" + std::to_string(src.rows) + ", calibration expects " +
                    std::to_string(k.width_px) + "x" + std::to_string(k.height_px));
  }
  const pg::PanoramaUnwarper unwarper(camera, spec);
  cv::Mat pano;
  unwarper.apply(src, pano);
  if (!cv::imwrite(out_path, pano)) throw DataError(out_path + ": cannot write image");
  return 0;
}

}  // namespace

int cmd_geometry(int argc, char** argv) {
  const std::string sub = argc >= 2 ? argv[1] : "";
  if (sub.empty() || sub == "--help" || sub == "-h") {
    std::cout << "usage: vision_pc geometry SUBCOMMAND [options]\n\n"
                 "  project       points x,y,z (m, rig frame) -> u1,v1,u3,v3,valid\n"
                 "  triangulate   pixel pairs u1,v1,u3,v3 -> x,y,z,azimuth_rad,elevation_rad,depth_m,sigma_depth_m,valid\n"
                 "  rectify       pixel pairs -> 1-desired pixel, elevations and Eq. 14 depth\n"
                 "  unwarp        omni image -> panorama\n\n"
                 "'vision_pc geometry SUBCOMMAND --help' shows its options.\n";
    return sub.empty() ? 2 : 0;
  }
  return guarded("geometry " + sub, [&] {
    if (sub == "project") return geometry_project(argc, argv);
    if (sub == "triangulate") return geometry_triangulate(argc, argv);
    if (sub == "rectify") return geometry_rectify(argc, argv);
    if (sub == "unwarp") return geometry_unwarp(argc, argv);
    throw cli::UsageError("unknown subcommand '" + sub + "' (project, triangulate, rectify, unwarp)");
  });
}

namespace {

// Two panels: the mirror profile with the rim and inner rays, and dP/dω over elevation.
cv::Mat plot_design(const pg::MirrorDesign& d, double focal_px) {
  const int w = 1200, h = 520, pad = 60;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar black(0, 0, 0), blue(200, 80, 0), red(0, 0, 220), grey(170, 170, 170);
  const auto& m = d.mirror;
  // Left panel: z'(r) in mm, r ∈ [−r_max, r_max], F marked.
  const cv::Rect lp(pad, pad, w / 2 - 2 * pad, h - 2 * pad);
  const double zmin = m.a_m * 0.9, zmax = std::max(m.z_of_r(m.r_max_m), m.e_m()) * 1.05;
  auto to_l = [&](double r, double z) {
    return cv::Point(lp.x + static_cast<int>((r + m.r_max_m) / (2 * m.r_max_m) * lp.width),
                     lp.y + lp.height - static_cast<int>((z - zmin) / (zmax - zmin) * lp.height));
  };
  cv::rectangle(img, lp, grey);
  for (int i = 0; i < 200; ++i) {
    const double r0 = -m.r_max_m + 2 * m.r_max_m * i / 200.0, r1 = -m.r_max_m + 2 * m.r_max_m * (i + 1) / 200.0;
    const bool valid = std::abs(r0) >= m.r_min_m;
    cv::line(img, to_l(r0, m.z_of_r(std::abs(r0))), to_l(r1, m.z_of_r(std::abs(r1))), valid ? blue : grey, 2, cv::LINE_AA);
  }
  cv::circle(img, to_l(0, m.e_m()), 4, red, -1, cv::LINE_AA);
  cv::putText(img, "F", to_l(0, m.e_m()) + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.5, red, 1, cv::LINE_AA);
  char buf[200];
  std::snprintf(buf, sizeof buf, "profile z'(r): a=%.2f mm b=%.2f mm c=%.2f mm", m.a_m * 1e3, m.b_m * 1e3, m.c_m() * 1e3);
  cv::putText(img, buf, cv::Point(lp.x, pad - 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  std::snprintf(buf, sizeof buf, "r: +-%.1f mm", m.r_max_m * 1e3);
  cv::putText(img, buf, cv::Point(lp.x, lp.y + lp.height + 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  // Right panel: dP/dω (px²/sr) against elevation (deg).
  const cv::Rect rp(w / 2 + pad, pad, w / 2 - 2 * pad, h - 2 * pad);
  cv::rectangle(img, rp, grey);
  double vmax = 0.0;
  for (const auto& s : d.curve) vmax = std::max(vmax, s.dp_domega_px2_per_sr);
  auto to_r = [&](double el, double v) {
    return cv::Point(rp.x + static_cast<int>((el - d.elevation_min_rad) / (d.elevation_max_rad - d.elevation_min_rad) * rp.width),
                     rp.y + rp.height - static_cast<int>(v / (vmax * 1.05) * rp.height));
  };
  for (std::size_t i = 1; i < d.curve.size(); ++i) {
    cv::line(img, to_r(d.curve[i - 1].elevation_rad, d.curve[i - 1].dp_domega_px2_per_sr),
             to_r(d.curve[i].elevation_rad, d.curve[i].dp_domega_px2_per_sr), red, 2, cv::LINE_AA);
  }
  std::snprintf(buf, sizeof buf, "resolution dP/domega, max %.3g px^2/sr (f=%.0f px)", vmax, focal_px);
  cv::putText(img, buf, cv::Point(rp.x, pad - 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  std::snprintf(buf, sizeof buf, "elevation %.1f .. %.1f deg", d.elevation_min_rad / kDeg, d.elevation_max_rad / kDeg);
  cv::putText(img, buf, cv::Point(rp.x, rp.y + rp.height + 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  return img;
}

}  // namespace

int cmd_mirror_design(int argc, char** argv) {
  return guarded("mirror-design", [&] {
    cli::Parser p("vision_pc mirror-design", "Design a hyperbolic mirror (a, b, c) for a camera and print its field of view and resolution.");
    p.option("rim-radius-m", "M", "mirror rim radius, (0, 1]", "0.030");
    p.option("focal-px", "PX", "camera focal length in pixels (or give --focal-mm and --pixel-um)", "2700");
    p.option("focal-mm", "MM", "camera focal length in millimetres (with --pixel-um)");
    p.option("pixel-um", "UM", "pixel pitch in micrometres", "2.2");
    p.option("sensor-px", "WxH", "sensor size in pixels", "2560x1920");
    p.option("margin-px", "PX", "gap between the rim image and the short sensor edge", "61");
    p.option("rim-elevation-deg", "DEG", "elevation of the rim ray seen from the viewpoint (top of the FOV), (-80, 80)", "31");
    p.option("r-min-m", "M", "inner radius of the useful ring (self view inside)", "0.005");
    p.option("samples", "N", "resolution curve samples, [2, 10000]", "12");
    p.option("plot", "FILE.png", "write a plot of the profile and the resolution curve");
    p.parse(argc, argv, 1);
    if (p.answer_help_or_version(std::cout)) return 0;
    pg::MirrorDesignInput in;
    in.rim_radius_m = parse_number(p, "rim-radius-m", 1e-4, 1.0);
    in.focal_px = p.is_set("focal-mm") ? parse_number(p, "focal-mm", 0.1, 1000.0) * 1e3 / parse_number(p, "pixel-um", 0.1, 100.0)
                                       : parse_number(p, "focal-px", 1.0, 1e6);
    const std::string sensor = p.value_or("sensor-px", "2560x1920");
    int sw = 0, sh = 0;
    char x = 0, extra = 0;
    if (std::sscanf(sensor.c_str(), "%d%c%d%c", &sw, &x, &sh, &extra) != 3 || x != 'x' || sw < 16 || sh < 16) {
      throw cli::UsageError("option '--sensor-px': expected WxH in pixels, got '" + sensor + "'");
    }
    in.rim_image_radius_px = std::min(sw, sh) / 2.0 - parse_number(p, "margin-px", 0.0, 1e5);
    if (!(in.rim_image_radius_px > 0.0)) throw cli::UsageError("option '--margin-px': leaves no room for the rim image");
    in.rim_elevation_rad = parse_number(p, "rim-elevation-deg", -80.0, 80.0) * kDeg;
    in.r_min_m = parse_number(p, "r-min-m", 0.0, 1.0);
    const int samples = static_cast<int>(parse_number(p, "samples", 2, 10000));
    pg::MirrorDesign d;
    try {
      d = pg::design_mirror(in, samples);
    } catch (const std::invalid_argument& e) {
      throw DataError(std::string("impossible design: ") + e.what());
    }
    std::ostringstream o;
    o.precision(9);
    o << "# mirror design (SPEC §2): z'^2/a^2 - r^2/b^2 = 1, foci at +-c/2\n"
      << "a_m: " << d.mirror.a_m << "\nb_m: " << d.mirror.b_m << "\nc_m: " << d.mirror.c_m() << "\nxi: " << d.mirror.xi()
      << "\nfocal_px: " << in.focal_px << "\nrim_image_radius_px: " << in.rim_image_radius_px
      << "\nelevation_min_deg: " << d.elevation_min_rad / kDeg << "\nelevation_max_deg: " << d.elevation_max_rad / kDeg
      << "\nvertical_fov_deg: " << (d.elevation_max_rad - d.elevation_min_rad) / kDeg << "\nmirror: {a_m: " << d.mirror.a_m
      << ", b_m: " << d.mirror.b_m << ", r_min_m: " << d.mirror.r_min_m << ", r_max_m: " << d.mirror.r_max_m << "}\n"
      << "# resolution curve (Benosman-Kang): image area per solid angle\n"
      << "elevation_deg,mirror_radius_m,image_radius_px,dP_domega_px2_per_sr\n";
    for (const auto& s : d.curve) {
      o << s.elevation_rad / kDeg << ',' << s.mirror_radius_m << ',' << s.image_radius_px << ',' << s.dp_domega_px2_per_sr << '\n';
    }
    if (auto plot = p.value("plot")) {
      if (!cv::imwrite(*plot, plot_design(d, in.focal_px))) throw DataError(*plot + ": cannot write the plot");
    }
    std::cout << o.str() << std::flush;
    return 0;
  });
}

int cmd_calibrate(int argc, char** argv) {
  return guarded("calibrate", [&] {
    cli::Parser p("vision_pc calibrate", "Calibrate one omni camera from checkerboard images with cv::omnidir (docs/geometry.md).");
    p.positional("IMAGE...", "checkerboard images (PNG, JPEG, ...) of one camera");
    p.option("board", "CxR", "inner corners per row x per column", "9x6");
    p.option("square-m", "M", "checkerboard square size in metres", "0.025");
    p.option("mirror-a-m", "M", "mirror a (manufactured)", "0.030").option("mirror-b-m", "M", "mirror b", "0.020");
    p.option("r-min-m", "M", "mirror inner radius", "0.005").option("r-max-m", "M", "mirror rim radius", "0.030");
    p.option("camera", "NAME", "name of the camera block written (omni1, omni3)", "omni1");
    p.parse(argc, argv, 1);
    if (p.answer_help_or_version(std::cout)) return 0;
    pg::BoardSpec board;
    const std::string bs = p.value_or("board", "9x6");
    char x = 0, extra = 0;
    if (std::sscanf(bs.c_str(), "%d%c%d%c", &board.inner_corners.width, &x, &board.inner_corners.height, &extra) != 3 || x != 'x' ||
        board.inner_corners.width < 2 || board.inner_corners.height < 2) {
      throw cli::UsageError("option '--board': expected CxR inner corners, got '" + bs + "'");
    }
    board.square_m = parse_number(p, "square-m", 1e-4, 10.0);
    pg::Mirror mirror;
    mirror.a_m = parse_number(p, "mirror-a-m", 1e-4, 1.0);
    mirror.b_m = parse_number(p, "mirror-b-m", 1e-4, 1.0);
    mirror.r_min_m = parse_number(p, "r-min-m", 0.0, 1.0);
    mirror.r_max_m = parse_number(p, "r-max-m", 1e-4, 1.0);
    if (p.positionals().empty()) throw cli::UsageError("no images given (see --help)");
    std::vector<std::vector<cv::Point3d>> obj;
    std::vector<std::vector<cv::Point2d>> img;
    std::vector<std::string> names;
    cv::Size size;
    for (const auto& path : p.positionals()) {
      const cv::Mat im = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (im.empty()) throw DataError(path + ": cannot read image");
      if (size.area() == 0) size = im.size();
      if (im.size() != size) throw DataError(path + ": image size differs from the first image");
      std::vector<cv::Point2d> corners;
      if (!pg::find_board(im, board, corners)) {
        std::cerr << "vision_pc calibrate: " << path << ": board not found, skipped\n";
        continue;
      }
      obj.push_back(pg::board_points(board));
      img.push_back(corners);
      names.push_back(path);
    }
    const pg::OmnidirResult r = pg::calibrate_omnidir(obj, img, size);
    const pg::CameraCalibration c = pg::to_camera_calibration(r, mirror, size);
    std::ostringstream o;
    o.precision(10);
    o << "# cv::omnidir calibration: " << r.used_views.size() << " of " << names.size() << " detected views used, "
      << p.positionals().size() << " images given\n"
      << "# rms_px: " << r.rms_px << "\n# omnidir: gamma1=" << r.gamma1_px << " gamma2=" << r.gamma2_px << " cx=" << r.cx_px
      << " cy=" << r.cy_px << " xi=" << r.xi << " D=[" << r.k1 << ", " << r.k2 << ", " << r.p1 << ", " << r.p2 << "]\n"
      << "# xi of the given mirror (2ae/(e^2+a^2)): " << mirror.xi() << " (calibrated - mirror: " << r.xi - mirror.xi() << ")\n"
      << "xi: " << r.xi << "\n"
      << p.value_or("camera", "omni1") << ":\n"
      << "  mirror: {a_m: " << mirror.a_m << ", b_m: " << mirror.b_m << ", r_min_m: " << mirror.r_min_m << ", r_max_m: " << mirror.r_max_m << "}\n"
      << "  intrinsics: {width_px: " << size.width << ", height_px: " << size.height << ", fx_px: " << c.intrinsics.fx_px
      << ", fy_px: " << c.intrinsics.fy_px << ", cx_px: " << c.intrinsics.cx_px << ", cy_px: " << c.intrinsics.cy_px
      << ", skew: " << c.intrinsics.skew << "}\n"
      << "  distortion: {k1: " << c.distortion.k1 << ", k2: " << c.distortion.k2 << ", p1: " << c.distortion.p1
      << ", p2: " << c.distortion.p2 << "}\n";
    std::cout << o.str() << std::flush;
    return 0;
  });
}

}  // namespace panohead::vision
