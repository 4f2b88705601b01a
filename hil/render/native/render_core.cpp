// panohead renderer core: analytic ray-scene intersection and shading (see render_core.h).
//
// Hot path: per ray, a bounding-sphere reject per primitive (in the common frame), then the exact
// intersection in the primitive's local frame; only the nearest hit is shaded. No allocation in
// the per-ray loop; rows are handed out to the worker threads in blocks by an atomic counter.
#include "render_core.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <thread>
#include <vector>

namespace {

struct V3 {
  float x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(float s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline float dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kEps = 1e-5f;  // self-intersection guard [m]

// A primitive prepared for the hot loop: float transform, bounding sphere in the common frame.
struct Prim {
  int type, id;
  int mat[6];
  float r[9];
  V3 t;
  float s0, s1, s2;
  V3 bound_c;
  float bound_r2;
  bool bounded;
};

inline V3 rot(const float* r, V3 v) {
  return {r[0] * v.x + r[1] * v.y + r[2] * v.z, r[3] * v.x + r[4] * v.y + r[5] * v.z,
          r[6] * v.x + r[7] * v.y + r[8] * v.z};
}
inline V3 rot_t(const float* r, V3 v) {  // transpose: local -> common frame
  return {r[0] * v.x + r[3] * v.y + r[6] * v.z, r[1] * v.x + r[4] * v.y + r[7] * v.z,
          r[2] * v.x + r[5] * v.y + r[8] * v.z};
}

struct Hit {
  float t = kInf;
  int prim = -1;
  int face = 0;  // box face 0..5 = -x,+x,-y,+y,-z,+z; capsule/sphere/quad 0
};

// Exact intersections in local coordinates (o, d; d unit). Return t > kEps or kInf.
inline float hit_room(const Prim& p, V3 o, V3 d, int& face) {
  const float h[3] = {p.s0, p.s1, p.s2};
  const float oo[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z};
  float best = kInf;
  for (int a = 0; a < 3; ++a) {
    if (dd[a] == 0.0f) continue;
    const float t = ((dd[a] > 0 ? h[a] : -h[a]) - oo[a]) / dd[a];
    if (t > kEps && t < best) {
      best = t;
      face = 2 * a + (dd[a] > 0 ? 1 : 0);
    }
  }
  return best;
}

inline float hit_box(const Prim& p, V3 o, V3 d, int& face) {
  const float h[3] = {p.s0, p.s1, p.s2};
  const float oo[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z};
  float tn = -kInf, tf = kInf;
  int fn = 0;
  for (int a = 0; a < 3; ++a) {
    if (dd[a] == 0.0f) {
      if (oo[a] < -h[a] || oo[a] > h[a]) return kInf;
      continue;
    }
    const float inv = 1.0f / dd[a];
    float t1 = (-h[a] - oo[a]) * inv, t2 = (h[a] - oo[a]) * inv;
    int f1 = 2 * a;  // entering through the -a face when d[a] > 0
    if (t1 > t2) {
      std::swap(t1, t2);
      f1 = 2 * a + 1;
    }
    if (t1 > tn) {
      tn = t1;
      fn = f1;
    }
    tf = std::min(tf, t2);
  }
  if (tn > tf || tn <= kEps) return kInf;  // missed, or the ray starts inside (not rendered)
  face = fn;
  return tn;
}

inline float hit_sphere_at(V3 o, V3 d, float r) {
  const float b = dot(o, d), c = dot(o, o) - r * r;
  const float disc = b * b - c;
  if (disc < 0) return kInf;
  const float t = -b - std::sqrt(disc);
  return t > kEps ? t : kInf;
}

inline float hit_capsule(const Prim& p, V3 o, V3 d) {
  const float r = p.s0, hl = p.s1;
  float best = kInf;
  const float a = d.x * d.x + d.y * d.y;
  if (a > 1e-12f) {
    const float b = o.x * d.x + o.y * d.y, c = o.x * o.x + o.y * o.y - r * r;
    const float disc = b * b - a * c;
    if (disc >= 0) {
      const float t = (-b - std::sqrt(disc)) / a;
      const float z = o.z + t * d.z;
      if (t > kEps && z >= -hl && z <= hl) return t;  // the side is hit before either cap
    }
  }
  best = std::min(hit_sphere_at({o.x, o.y, o.z - hl}, d, r), hit_sphere_at({o.x, o.y, o.z + hl}, d, r));
  return best;
}

inline float hit_quad(const Prim& p, V3 o, V3 d) {
  if (std::fabs(d.z) < 1e-12f) return kInf;
  const float t = -o.z / d.z;
  if (t <= kEps) return kInf;
  const float x = o.x + t * d.x, y = o.y + t * d.y;
  return (std::fabs(x) <= p.s0 && std::fabs(y) <= p.s1) ? t : kInf;
}

// Nearest hit among the candidate primitives cand[0..n_cand).
inline Hit intersect(const std::vector<Prim>& prims, const int* cand, int n_cand, V3 o, V3 d) {
  Hit best;
  for (int ci = 0; ci < n_cand; ++ci) {
    const int i = cand[ci];
    const Prim& p = prims[i];
    if (p.bounded) {  // reject: the ray's line misses the bounding sphere, or it lies behind / farther
      const V3 oc = o - p.bound_c;
      const float b = dot(oc, d), c = dot(oc, oc) - p.bound_r2;
      if (b * b - c < 0 || (b > 0 && c > 0)) continue;
      if (best.t < kInf && -b - std::sqrt(std::max(b * b - c, 0.0f)) > best.t) continue;
    }
    const V3 ol = rot(p.r, o) + p.t, dl = rot(p.r, d);
    int face = 0;
    float t = kInf;
    switch (p.type) {
      case PH_ROOM: t = hit_room(p, ol, dl, face); break;
      case PH_BOX: t = hit_box(p, ol, dl, face); break;
      case PH_SPHERE: t = hit_sphere_at(ol, dl, p.s0); break;
      case PH_CAPSULE: t = hit_capsule(p, ol, dl); break;
      case PH_QUAD: t = hit_quad(p, ol, dl); break;
      default: break;
    }
    if (t < best.t) best = {t, i, face};
  }
  return best;
}

// ---- procedural texture -------------------------------------------------------------------
inline uint32_t hash3(uint32_t a, uint32_t b, uint32_t c) {
  uint32_t h = a * 0x9E3779B1u ^ (b + 0x7F4A7C15u) * 0x85EBCA77u ^ (c + 0x165667B1u) * 0xC2B2AE3Du;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h;
}
// floor() without a libm call on baseline x86-64 (no SSE4.1 round instruction); |x| < 2^31.
inline int ifloor(float x) {
  const int i = static_cast<int>(x);
  return i - (static_cast<float>(i) > x ? 1 : 0);
}
// Lattice values of the value noise from two table lookups instead of a full hash per corner:
// a 1024-periodic pseudo-random field (period 1024 cells, e.g. 20 m for the 2 cm detail texture).
struct LatticeTables {
  uint16_t perm[1024];
  float value[1024];
  LatticeTables() {
    for (uint32_t i = 0; i < 1024; ++i) {
      perm[i] = static_cast<uint16_t>(i);
      value[i] = static_cast<float>(hash3(i, 7, 11) >> 8) * (1.0f / 16777216.0f);
    }
    for (uint32_t i = 1023; i > 0; --i) std::swap(perm[i], perm[hash3(i, 3, 5) % (i + 1)]);
  }
};
const LatticeTables kLattice;
inline float lattice(int x, int y, uint32_t salt) {
  const uint32_t a = kLattice.perm[(static_cast<uint32_t>(x) + salt * 97u) & 1023u];
  return kLattice.value[kLattice.perm[(a + static_cast<uint32_t>(y)) & 1023u]];
}
// Smooth value noise in [0, 1] (bilinear lattice values with smoothstep weights).
inline float value_noise(float u, float v, uint32_t salt) {
  const int iu = ifloor(u), iv = ifloor(v);
  float a = u - static_cast<float>(iu), b = v - static_cast<float>(iv);
  a = a * a * (3 - 2 * a);
  b = b * b * (3 - 2 * b);
  const float l00 = lattice(iu, iv, salt), l10 = lattice(iu + 1, iv, salt);
  const float l01 = lattice(iu, iv + 1, salt), l11 = lattice(iu + 1, iv + 1, salt);
  return (l00 * (1 - a) + l10 * a) * (1 - b) + (l01 * (1 - a) + l11 * a) * b;
}

inline V3 albedo(const ph_material& m, float u, float v, uint32_t salt) {
  const V3 ca{m.color_a[0], m.color_a[1], m.color_a[2]}, cb{m.color_b[0], m.color_b[1], m.color_b[2]};
  const float su = u / m.scale_m, sv = v / m.scale_m;
  float w = 0.0f;  // weight of color_b
  switch (m.pattern) {
    case PH_CHECKER: w = ((ifloor(su) + ifloor(sv)) & 1) ? 1.0f : 0.0f; break;
    case PH_STRIPES: w = (ifloor(sv) & 1) ? 1.0f : 0.0f; break;
    case PH_BRICK: {  // bricks 1 x 0.5 periods, alternate rows offset by half a brick; mortar = b
      const int row = ifloor(sv * 2.0f);
      const float x = su + ((row & 1) ? 0.5f : 0.0f);
      const float fx = x - static_cast<float>(ifloor(x)), fy = sv * 2.0f - static_cast<float>(row);
      w = (fx < 0.04f || fy < 0.08f) ? 1.0f : 0.0f;
      break;
    }
    case PH_NOISE: w = 0.65f * value_noise(su, sv, salt) + 0.35f * value_noise(3.1f * su, 3.1f * sv, salt + 7); break;
    default: break;
  }
  V3 c = ca + w * (cb - ca);
  if (m.detail > 0) {  // fine texture (~2 cm) so that motion of any surface is visible
    const float n = value_noise(u * 50.0f, v * 50.0f, salt + 13) - 0.5f;
    c = (1.0f + m.detail * 2.0f * n) * c;
  }
  return c;
}

inline V3 shade(const ph_scene& sc, const std::vector<Prim>& prims, V3 o, V3 d, const Hit& h) {
  const Prim& p = prims[h.prim];
  const V3 x = o + h.t * d;
  const V3 xl = rot(p.r, x) + p.t;
  V3 nl{0, 0, 1};
  float tu = 0, tv = 0;
  int mi = p.mat[0];
  switch (p.type) {
    case PH_ROOM:
    case PH_BOX: {
      const int axis = h.face / 2;
      const float sgn = (h.face & 1) ? 1.0f : -1.0f;
      // Room: the hit is on the face the ray exits through, the normal points back inside.
      const float ns = p.type == PH_ROOM ? -sgn : sgn;
      nl = {axis == 0 ? ns : 0.f, axis == 1 ? ns : 0.f, axis == 2 ? ns : 0.f};
      if (axis == 0) { tu = xl.y; tv = xl.z; }
      else if (axis == 1) { tu = xl.x; tv = xl.z; }
      else { tu = xl.x; tv = xl.y; }
      mi = p.mat[h.face];
      break;
    }
    case PH_SPHERE: {
      const float inv = 1.0f / p.s0;
      nl = inv * xl;
      tu = std::atan2(xl.y, xl.x) * p.s0;
      tv = xl.z;
      break;
    }
    case PH_CAPSULE: {
      const float zc = std::clamp(xl.z, -p.s1, p.s1);
      const V3 rel{xl.x, xl.y, xl.z - zc};
      nl = (1.0f / p.s0) * rel;
      tu = std::atan2(xl.y, xl.x) * p.s0;
      tv = xl.z;
      break;
    }
    case PH_QUAD:
      nl = {0, 0, dot(rot(p.r, d), V3{0, 0, 1}) < 0 ? 1.0f : -1.0f};
      tu = xl.x;
      tv = xl.y;
      break;
    default: break;
  }
  const ph_material& m = sc.materials[mi];
  const V3 n = rot_t(p.r, nl);
  const V3 alb = albedo(m, tu, tv, static_cast<uint32_t>(p.id * 131 + mi));
  V3 irr{sc.ambient[0], sc.ambient[1], sc.ambient[2]};
  for (int i = 0; i < sc.n_lights; ++i) {
    const ph_light& L = sc.lights[i];
    const V3 to = V3{L.pos_m[0], L.pos_m[1], L.pos_m[2]} - x;
    const float d2 = std::max(dot(to, to), 0.01f);
    const float cosv = dot(n, to) / std::sqrt(d2);
    if (cosv <= 0) continue;
    const float g = cosv / d2;
    irr = irr + V3{g * L.intensity[0], g * L.intensity[1], g * L.intensity[2]};
  }
  return {alb.x * irr.x + m.emissive[0], alb.y * irr.y + m.emissive[1], alb.z * irr.z + m.emissive[2]};
}

// Sensor noise for the three channels of one pixel from one 64-bit hash (splitmix64 finaliser):
// each channel is a sum of three 7-bit uniforms (Irwin-Hall, close to Gaussian), zero mean, unit
// variance. A pure function of (seed, pixel): deterministic whatever the thread split.
inline void noise_rgb(uint64_t seed, uint64_t pixel, float out[3]) {
  uint64_t z = seed * 0x9E3779B97F4A7C15ull + pixel * 0xD1B54A32D192ED03ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  for (int c = 0; c < 3; ++c) {
    const uint64_t b = z >> (21 * c);
    const float s = static_cast<float>((b & 127) + ((b >> 7) & 127) + ((b >> 14) & 127));
    // Sum of 3 uniforms on {0..127}: mean 190.5, variance 3 * (128^2 - 1) / 12 = 4095.75.
    out[c] = (s - 190.5f) * (1.0f / 63.998f);
  }
}

// Display gamma 1/2.2 without a pow() per channel: 255 v^(1/2.2) = 255 s^(1/1.1) with s = sqrt(v)
// is nearly linear in s, so a 1024-entry table in s with linear interpolation is exact to ~0.01 DN.
struct GammaLut {
  float t[1026];
  GammaLut() {
    for (int i = 0; i < 1026; ++i) t[i] = 255.0f * std::pow(std::min(i / 1024.0f, 1.0f), 2.0f / 2.2f);
  }
};
const GammaLut kGamma;
inline float gamma_dn(float v) {
  const float x = std::sqrt(std::clamp(v, 0.0f, 1.0f)) * 1024.0f;
  const int i = static_cast<int>(x);
  return kGamma.t[i] + (x - static_cast<float>(i)) * (kGamma.t[i + 1] - kGamma.t[i]);
}

inline uint8_t to_dn(float v) {
  return static_cast<uint8_t>(std::clamp(v + 0.5f, 0.0f, 255.0f));
}

// The camera seen in its own mirror: a dark grey barrel with rings and a little mottling.
inline V3 body_dn(float x, float y) {
  const float r = std::sqrt(x * x + y * y);
  const float ring = (static_cast<int>(r / 9.0f) & 1) ? 10.0f : 0.0f;
  const float mottle = 12.0f * value_noise(x * 0.15f, y * 0.15f, 99);
  const float g = 30.0f + ring + mottle;
  return {g, g, g + 3.0f};
}

struct Job {
  const ph_scene* sc;
  const std::vector<Prim>* prims;
  const float* o;
  const float* d;
  const uint8_t* kind;
  int64_t n;
  const ph_post* post;
  uint8_t* rgb;
  uint16_t* ids;
  float* dist;
};

void run_range(const Job& j, int64_t begin, int64_t end, const int* cand, int n_cand) {
  const ph_post* pp = j.post;
  // Pixel column/row kept incrementally: a 64-bit division per pixel costs more than shading.
  int64_t col = pp ? begin % pp->width_px : 0, row = pp ? begin / pp->width_px : 0;
  const float inv_r2 = pp ? 1.0f / (pp->vignette_radius_px * pp->vignette_radius_px) : 0.0f;
  for (int64_t i = begin; i < end; ++i) {
    const uint8_t k = j.kind ? j.kind[i] : static_cast<uint8_t>(PH_KIND_MIRROR);
    Hit h;
    V3 o{0, 0, 0}, d{0, 0, 1};
    if (k == PH_KIND_MIRROR) {
      o = {j.o[3 * i], j.o[3 * i + 1], j.o[3 * i + 2]};
      d = {j.d[3 * i], j.d[3 * i + 1], j.d[3 * i + 2]};
      h = intersect(*j.prims, cand, n_cand, o, d);
    }
    if (j.ids) j.ids[i] = h.prim >= 0 ? static_cast<uint16_t>((*j.prims)[h.prim].id) : 0;
    if (j.dist) j.dist[i] = h.t;
    if (!j.rgb) continue;
    const float px = static_cast<float>(col) - pp->cx_px;
    const float py = static_cast<float>(row) - pp->cy_px;
    if (++col == pp->width_px) {
      col = 0;
      ++row;
    }
    V3 dn{0, 0, 0};
    if (k == PH_KIND_MIRROR && h.prim >= 0) {
      const float rr = (px * px + py * py) * inv_r2;
      const float gain = pp->exposure * std::max(0.0f, 1.0f - pp->vignette * rr);
      const V3 L = shade(*j.sc, *j.prims, o, d, h);
      dn = {gamma_dn(gain * L.x), gamma_dn(gain * L.y), gamma_dn(gain * L.z)};
    } else if (k == PH_KIND_BODY) {
      dn = body_dn(px, py);
    }
    float nz[3] = {0, 0, 0};
    const float s = pp->noise_sigma_dn;
    if (s > 0) noise_rgb(pp->seed, static_cast<uint64_t>(i), nz);
    j.rgb[3 * i] = to_dn(dn.x + s * nz[0]);
    j.rgb[3 * i + 1] = to_dn(dn.y + s * nz[1]);
    j.rgb[3 * i + 2] = to_dn(dn.z + s * nz[2]);
  }
}

// Image tiles: the rays of a tile form a narrow bundle, so most primitives can be rejected once
// per tile instead of once per ray. Conservative test: a primitive's bounding sphere (c, R) can
// be hit only if the angle between the bundle axis and c - o_c is within the bundle's half-angle
// plus the angle the sphere, grown by the spread of the ray origins rho, subtends from o_c.
constexpr int kTileW = 16, kTileH = 16;

void run_tile(const Job& j, int tile, std::vector<int>& cand) {
  const ph_post* pp = j.post;
  const int tiles_x = (pp->width_px + kTileW - 1) / kTileW;
  const int x0 = (tile % tiles_x) * kTileW, y0 = (tile / tiles_x) * kTileH;
  const int x1 = std::min(x0 + kTileW, static_cast<int>(pp->width_px));
  const int y1 = std::min(y0 + kTileH, static_cast<int>(pp->height_px));
  const std::vector<Prim>& prims = *j.prims;
  V3 axis{0, 0, 0}, oc{0, 0, 0};
  int n_rays = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const int64_t i = static_cast<int64_t>(y) * pp->width_px + x;
      if (j.kind && j.kind[i] != PH_KIND_MIRROR) continue;
      axis = axis + V3{j.d[3 * i], j.d[3 * i + 1], j.d[3 * i + 2]};
      oc = oc + V3{j.o[3 * i], j.o[3 * i + 1], j.o[3 * i + 2]};
      ++n_rays;
    }
  cand.clear();
  if (n_rays > 0) {
    const float an = std::sqrt(dot(axis, axis));
    oc = (1.0f / static_cast<float>(n_rays)) * oc;
    float cos_half = 1.0f, rho2 = 0.0f;
    if (an > 1e-6f) {
      axis = (1.0f / an) * axis;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const int64_t i = static_cast<int64_t>(y) * pp->width_px + x;
          if (j.kind && j.kind[i] != PH_KIND_MIRROR) continue;
          cos_half = std::min(cos_half, dot(axis, V3{j.d[3 * i], j.d[3 * i + 1], j.d[3 * i + 2]}));
          const V3 r = V3{j.o[3 * i], j.o[3 * i + 1], j.o[3 * i + 2]} - oc;
          rho2 = std::max(rho2, dot(r, r));
        }
    }
    const bool narrow = an > 1e-6f && cos_half > 0.5f;   // bundles wider than 60 deg: no culling
    const float half = narrow ? std::acos(std::min(cos_half, 1.0f)) : 0.0f;
    const float rho = std::sqrt(rho2);
    for (int i = 0; i < static_cast<int>(prims.size()); ++i) {
      const Prim& p = prims[i];
      if (p.bounded && narrow) {
        const V3 w = p.bound_c - oc;
        const float dist = std::sqrt(dot(w, w));
        const float grown = std::sqrt(p.bound_r2) + rho;
        if (dist > grown) {
          const float ang = std::acos(std::clamp(dot(axis, w) / dist, -1.0f, 1.0f));
          if (ang > half + std::asin(grown / dist) + 1e-3f) continue;
        }
      }
      cand.push_back(i);
    }
  }
  for (int y = y0; y < y1; ++y) {
    const int64_t row = static_cast<int64_t>(y) * pp->width_px;
    run_range(j, row + x0, row + x1, cand.data(), static_cast<int>(cand.size()));
  }
}

int fail(char* err, int32_t len, const char* msg) {
  if (err && len > 0) std::snprintf(err, static_cast<size_t>(len), "%s", msg);
  return -1;
}

}  // namespace

extern "C" int32_t ph_abi_version(void) { return PH_RENDER_ABI_VERSION; }

extern "C" int32_t ph_render(const ph_scene* scene, const float* origins, const float* dirs,
                             const uint8_t* kind, int64_t n, const ph_post* post, uint8_t* rgb,
                             uint16_t* ids, float* dist_m, int32_t n_threads, char* err,
                             int32_t err_len) {
  char msg[256];
  if (!scene || !origins || !dirs || n < 0) return fail(err, err_len, "ph_render: null scene/rays or n < 0");
  if (rgb && !post) return fail(err, err_len, "ph_render: rgb output needs post parameters");
  if (post && (post->width_px <= 0 || post->height_px <= 0 ||
               static_cast<int64_t>(post->width_px) * post->height_px != n))
    return fail(err, err_len, "ph_render: post width*height does not match the number of rays");
  if (post && !(post->vignette_radius_px > 0)) return fail(err, err_len, "ph_render: vignette_radius_px must be > 0");
  if (scene->n_prims < 0 || scene->n_prims > 65535 || (scene->n_prims > 0 && !scene->prims))
    return fail(err, err_len, "ph_render: bad primitive list");
  if (scene->n_lights < 0 || (scene->n_lights > 0 && !scene->lights))
    return fail(err, err_len, "ph_render: bad light list");
  std::vector<Prim> prims;
  prims.reserve(static_cast<size_t>(scene->n_prims));
  for (int i = 0; i < scene->n_prims; ++i) {
    const ph_prim& s = scene->prims[i];
    Prim p{};
    p.type = s.type;
    p.id = s.id;
    if (s.type < PH_ROOM || s.type > PH_QUAD) {
      std::snprintf(msg, sizeof msg, "ph_render: primitive %d has unknown type %d", i, s.type);
      return fail(err, err_len, msg);
    }
    if (s.id < 0 || s.id > 65535) {
      std::snprintf(msg, sizeof msg, "ph_render: primitive %d id %d outside 0..65535", i, s.id);
      return fail(err, err_len, msg);
    }
    const int n_mat = (s.type == PH_ROOM || s.type == PH_BOX) ? 6 : 1;
    for (int f = 0; f < 6; ++f) {
      p.mat[f] = f < n_mat ? s.material[f] : s.material[0];
      if (p.mat[f] < 0 || p.mat[f] >= scene->n_materials || !scene->materials) {
        std::snprintf(msg, sizeof msg, "ph_render: primitive %d material %d out of range", i, p.mat[f]);
        return fail(err, err_len, msg);
      }
      if (!(scene->materials[p.mat[f]].scale_m > 0)) {
        std::snprintf(msg, sizeof msg, "ph_render: material %d scale_m must be > 0", p.mat[f]);
        return fail(err, err_len, msg);
      }
    }
    for (int k = 0; k < 9; ++k) p.r[k] = static_cast<float>(s.rot[k]);
    p.t = {static_cast<float>(s.trans[0]), static_cast<float>(s.trans[1]), static_cast<float>(s.trans[2])};
    p.s0 = static_cast<float>(s.size[0]);
    p.s1 = static_cast<float>(s.size[1]);
    p.s2 = static_cast<float>(s.size[2]);
    if (!(p.s0 > 0) || (s.type != PH_SPHERE && !(p.s1 > 0)) || ((s.type == PH_ROOM || s.type == PH_BOX) && !(p.s2 > 0))) {
      std::snprintf(msg, sizeof msg, "ph_render: primitive %d has a non-positive size", i);
      return fail(err, err_len, msg);
    }
    // Bounding sphere about the local origin, expressed in the common frame: c = -R^T t.
    p.bound_c = -1.0f * rot_t(p.r, p.t);
    float br = 0;
    switch (s.type) {
      case PH_BOX: br = std::sqrt(p.s0 * p.s0 + p.s1 * p.s1 + p.s2 * p.s2); break;
      case PH_SPHERE: br = p.s0; break;
      case PH_CAPSULE: br = p.s0 + p.s1; break;
      case PH_QUAD: br = std::sqrt(p.s0 * p.s0 + p.s1 * p.s1); break;
      default: break;
    }
    p.bounded = s.type != PH_ROOM;
    p.bound_r2 = br * br * 1.0001f + 1e-8f;
    prims.push_back(p);
  }
  Job job{scene, &prims, origins, dirs, kind, n, post, rgb, ids, dist_m};
  const int nt = std::clamp(n_threads, 1, 64);
  std::atomic<int64_t> next{0};
  auto worker = [&]() {
    std::vector<int> cand;
    cand.reserve(prims.size());
    if (post) {  // an image: tiles with per-tile culling
      const int64_t n_tiles = static_cast<int64_t>((post->width_px + kTileW - 1) / kTileW) *
                              ((post->height_px + kTileH - 1) / kTileH);
      for (;;) {
        const int64_t t = next.fetch_add(4);
        if (t >= n_tiles) return;
        for (int64_t k = t; k < std::min(n_tiles, t + 4); ++k) run_tile(job, static_cast<int>(k), cand);
      }
    }
    for (int i = 0; i < static_cast<int>(prims.size()); ++i) cand.push_back(i);
    const int64_t block = 8192;
    for (;;) {
      const int64_t b = next.fetch_add(block);
      if (b >= n) return;
      run_range(job, b, std::min(n, b + block), cand.data(), static_cast<int>(cand.size()));
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < nt; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  return 0;
}
