#pragma once
// Unwarping and dense rectification with precomputed cv::remap maps (SPEC §2, issue #6 items 3, 4).
//
// Maps are built once per calibration (O(output pixels) closed-form projections) and reused for
// every frame: apply() is one cv::remap with CV_16SC2 fixed-point maps (the fast path) and bilinear
// interpolation. Pixels with no valid source (outside the mirror's valid ring or the image) are
// black and 0 in mask().
#include <opencv2/core.hpp>

#include "panohead/geometry/camera.hpp"
#include "panohead/geometry/rig.hpp"

namespace panohead::geometry {

enum class PanoramaProjection { kCylindrical, kEquirectangular };

// Panorama seen from the camera's viewpoint F. Column j ↔ azimuth
// α = azimuth0 + 2π·(j + 0.5)/width (increasing to the left in the image, i.e. with +y);
// row i ↔ elevation from elevation_max (top) to elevation_min (bottom): linear in ε
// (equirectangular) or in tan ε (cylindrical, a pinhole-like vertical axis).
struct PanoramaSpec {
  int width_px = 2048;
  int height_px = 512;
  double elevation_min_rad = -0.7;
  double elevation_max_rad = 0.5;
  double azimuth0_rad = -3.14159265358979323846;
  PanoramaProjection projection = PanoramaProjection::kCylindrical;
  // Spec covering the mirror's whole valid ring [ε(r_min), ε(r_max)].
  static PanoramaSpec for_mirror(const Mirror& m, int width_px, int height_px, PanoramaProjection p);
};

class Remapper {
 public:
  // Applies the maps: dst = src sampled at the map (bilinear, black outside). Any channel count.
  void apply(const cv::Mat& src, cv::Mat& dst) const;
  const cv::Mat& mask() const { return mask_; }    // CV_8UC1, 255 where valid
  const cv::Mat& map_x() const { return map_x_; }  // CV_32FC1 source u (px), −1 where invalid
  const cv::Mat& map_y() const { return map_y_; }  // CV_32FC1 source v (px), −1 where invalid
  cv::Size size() const { return map_x_.size(); }

 protected:
  void finalise();  // converts the float maps to the fixed-point maps
  cv::Mat map_x_, map_y_, mask_;
  cv::Mat fixed_xy_, fixed_frac_;
};

class PanoramaUnwarper : public Remapper {
 public:
  PanoramaUnwarper(const OmniCamera& camera, const PanoramaSpec& spec);
  const PanoramaSpec& spec() const { return spec_; }
  double azimuth_of_col(double col) const;
  double elevation_of_row(double row) const;
  double col_of_azimuth(double azimuth_rad) const;  // in [0, width)
  double row_of_elevation(double elevation_rad) const;

 private:
  PanoramaSpec spec_;
};

// Dense longitude–latitude rectification of the physical pair along the true baseline F1 → F3.
// Rectified frame R = [e1 e2 e3]: pole e3 = (F3 − F1)/|F3 − F1|, e2 = ŷ (⟂ e3, the baseline has no
// y), e1 = e2 × e3. A direction is d = R·(sin θ cos φ, sin θ sin φ, cos θ);
// column ↔ φ ∈ [−π, π) (the epipolar plane: epipolar lines are columns), row ↔ θ ∈ [0, π] (angle
// from the baseline). A scene point has the same column in both images; its disparity is θ1 − θ3 > 0
// rows. Rows within epipole_band_rad of θ = 0 or π are masked (the epipoles), as are directions a
// camera cannot see.
struct LonLatSpec {
  int width_px = 1024;   // φ samples
  int height_px = 1024;  // θ samples
  double epipole_band_rad = 0.0872664626;
};

class LonLatRectifier {
 public:
  LonLatRectifier(const Rig& rig, const LonLatSpec& spec);
  const Remapper& omni1() const { return r1_; }
  const Remapper& omni3() const { return r3_; }
  const LonLatSpec& spec() const { return spec_; }
  const Eigen::Matrix3d& rotation() const { return r_; }  // rectified frame → rig frame
  double phi_of_col(double col) const;
  double theta_of_row(double row) const;
  Eigen::Vector3d direction(double phi_rad, double theta_rad) const;  // rig frame, unit
  // Triangulates from one column: θ1 seen from F1, θ3 from F3 (law of sines, |F1X| = B sin θ3 / sin(θ3 − θ1)).
  // Returns false when θ3 − θ1 ≤ 0 (no positive disparity).
  bool point(double phi_rad, double theta1_rad, double theta3_rad, Eigen::Vector3d& x_rig_m) const;

 private:
  class Maps : public Remapper {
   public:
    Maps() = default;
    void build(const OmniCamera& cam, const LonLatRectifier& owner);
  };
  LonLatSpec spec_;
  Eigen::Vector3d f1_, f3_;
  Eigen::Matrix3d r_;
  Maps r1_, r3_;
};

}  // namespace panohead::geometry
