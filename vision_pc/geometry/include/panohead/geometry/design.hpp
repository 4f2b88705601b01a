#pragma once
// Mirror design (issue #6 item 1): from the rim radius, the camera focal length and the sensor,
// the hyperbola (a, b, c) whose rim images at a chosen radius and whose rim ray has a chosen
// elevation, its vertical field of view and its resolution curve dP/dω (Benosman–Kang).
// Derivations: docs/geometry.md §Mirror design. Units: m, rad, px.
#include <string>
#include <vector>

#include "panohead/geometry/mirror.hpp"

namespace panohead::geometry {

struct MirrorDesignInput {
  double rim_radius_m = 0.030;
  double focal_px = 2700.0;
  double rim_image_radius_px = 898.6;  // where the rim images (≤ half the short sensor side)
  double rim_elevation_rad = 0.5410;   // elevation of the ray from F through the rim (top of the FOV)
  double r_min_m = 0.005;              // inner radius of the useful ring (camera self view inside)
};

struct ResolutionSample {
  double elevation_rad;
  double mirror_radius_m;
  double image_radius_px;
  double dp_domega_px2_per_sr;  // image area per solid angle
};

struct MirrorDesign {
  Mirror mirror;
  double elevation_min_rad = 0.0, elevation_max_rad = 0.0;  // vertical field of view [ε(r_min), ε(r_max)]
  std::vector<ResolutionSample> curve;                      // from elevation_min to elevation_max
};

// Throws std::invalid_argument naming the input that makes the design impossible.
MirrorDesign design_mirror(const MirrorDesignInput& in, int samples = 40);

// Resolution of the central catadioptric camera at elevation ε (seen from F), focal f (px):
// ρ(ε) = f·η·cos ε/(ξ − sin ε) and dP/dω = ρ·ρ'/cos ε = f²η²(1 − ξ sin ε)/(ξ − sin ε)³ (px²/sr).
double image_radius_px(const Mirror& m, double focal_px, double elevation_rad);
double resolution_px2_per_sr(const Mirror& m, double focal_px, double elevation_rad);

}  // namespace panohead::geometry
