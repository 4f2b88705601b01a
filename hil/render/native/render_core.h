/* panohead renderer core (issue #7): scene intersection and shading for precomputed rays.
 *
 * Plain C ABI, loaded from Python with ctypes (hil/render/native.py). The optics (pinhole ray,
 * numerical mirror intersection, reflection) are done once per rig in Python; this core only
 * intersects the per-pixel reflected rays with the scene of one instant and shades them.
 *
 * Frames: all ray origins/directions and light positions are in ONE frame (the renderer uses the
 * rig frame, metres); each primitive carries the rigid transform p_local = rot * p + trans from that
 * frame to its own local frame, in which its shape is canonical (see ph_prim_type).
 */
#ifndef PANOHEAD_RENDER_CORE_H
#define PANOHEAD_RENDER_CORE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PH_RENDER_ABI_VERSION 1

/* Only the functions below are exported from the shared library (hidden visibility otherwise). */
#define PH_API __attribute__((visibility("default")))

/* Ray kinds, per pixel (hil/render/optics.py KIND_*). */
enum { PH_KIND_MISS = 0, PH_KIND_BODY = 1, PH_KIND_MIRROR = 2 };

/* Canonical shapes in the primitive's local frame. */
enum ph_prim_type {
  PH_ROOM = 0,     /* box seen from inside, centred, half extents size[0..2]; 6 face materials */
  PH_BOX = 1,      /* solid box, centred, half extents size[0..2]; 6 face materials (-x,+x,-y,+y,-z,+z) */
  PH_SPHERE = 2,   /* sphere at the origin, radius size[0] */
  PH_CAPSULE = 3,  /* segment (0,0,-size[1])..(0,0,+size[1]) swept by radius size[0] */
  PH_QUAD = 4      /* two-sided rectangle in z = 0, |x| <= size[0], |y| <= size[1] */
};

enum ph_pattern { PH_FLAT = 0, PH_CHECKER = 1, PH_STRIPES = 2, PH_BRICK = 3, PH_NOISE = 4 };

typedef struct {
  int32_t type;         /* ph_prim_type */
  int32_t id;           /* value written to the id mask (0 = background) */
  int32_t material[6];  /* indices into ph_scene.materials; non-box shapes use material[0] */
  double rot[9];        /* row-major rotation, frame -> local */
  double trans[3];      /* p_local = rot * p + trans [m] */
  double size[3];       /* see ph_prim_type [m] */
} ph_prim;

typedef struct {
  int32_t pattern;      /* ph_pattern */
  float color_a[3];     /* linear albedo in [0, 1] */
  float color_b[3];
  float scale_m;        /* pattern period [m] */
  float detail;         /* amplitude of fine value-noise texture on the albedo (0..1) */
  float emissive[3];    /* linear radiance added regardless of lights (window) */
} ph_material;

typedef struct {
  float pos_m[3];       /* position, same frame as the rays */
  float intensity[3];   /* irradiance at 1 m on a facing surface (linear units) */
} ph_light;

typedef struct {
  const ph_prim* prims;
  int32_t n_prims;
  const ph_material* materials;
  int32_t n_materials;
  const ph_light* lights;
  int32_t n_lights;
  float ambient[3];     /* linear irradiance from everywhere */
} ph_scene;

typedef struct {
  int32_t width_px, height_px;  /* image layout of the rays (row-major, n = width * height) */
  float cx_px, cy_px;           /* image centre: vignetting and the camera-body texture */
  float vignette;               /* gain = 1 - vignette * (r / vignette_radius_px)^2, clamped >= 0 */
  float vignette_radius_px;
  float exposure;               /* linear radiance -> [0, 1] before the gamma 1/2.2 */
  float noise_sigma_dn;         /* sensor noise (approx. Gaussian, Irwin-Hall of 4) in 8-bit DN */
  uint64_t seed;                /* noise seed; the noise is a pure function of (seed, pixel, channel) */
} ph_post;

PH_API int32_t ph_abi_version(void);

/* Intersects n rays (origins, unit directions: n x 3 floats) with the scene.
 * kind (n, may be NULL = all PH_KIND_MIRROR) selects which rays are traced.
 * Outputs (each may be NULL): rgb (n x 3 uint8; needs post), ids (n uint16), dist_m (n floats,
 * distance along the ray, +inf where nothing is hit).
 * Returns 0, or -1 with a message in err (NUL-terminated, err_len bytes) on bad input. */
PH_API int32_t ph_render(const ph_scene* scene, const float* origins, const float* dirs,
                  const uint8_t* kind, int64_t n, const ph_post* post, uint8_t* rgb,
                  uint16_t* ids, float* dist_m, int32_t n_threads, char* err, int32_t err_len);

#ifdef __cplusplus
}
#endif
#endif
