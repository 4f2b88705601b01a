"""Numerical ray tracing through one catadioptric camera (pinhole + hyperbolic mirror).

Independent of vision_pc's closed-form model by design (issue #7): the mirror point of a pixel is
found by bisection + safeguarded Newton on the implicit surface F(p) = 0 along the pixel's ray,
the normal is grad F, and the ray is reflected by the law of reflection. Nothing here assumes the
single-viewpoint property; the tests check it as a consequence.

Conventions (docs/frames.md): rig frame, metres; pixel centres at integers; for a mirror point M
and pinhole P, u = cx + fx (Mx - Px)/(Mz - Pz) (+ skew/distortion on the normalised coordinates).
Mirror, in rig coordinates, with (Fx, Fy) the camera's axis and z_mid the midpoint of its foci:
    F(p) = (pz - z_mid)^2 / a^2 - ((px - Fx)^2 + (py - Fy)^2) / b^2 - 1,   upper sheet pz > z_mid.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .rig import Camera

KIND_MISS = 0      # ray misses the mirror (outside r_max): black
KIND_BODY = 1      # mirror point inside r_min: the camera sees its own body
KIND_MIRROR = 2    # a valid reflected ray into the scene

_CHUNK = 1 << 20   # pixels per vectorised chunk: bounds the temporaries to ~100 MB


@dataclasses.dataclass
class Trace:
    """Per-pixel result. mirror_m and dir_out are NaN where kind == KIND_MISS."""
    kind: np.ndarray      # uint8 (N,)
    mirror_m: np.ndarray  # (N, 3) mirror point M, rig frame [m]
    dir_out: np.ndarray   # (N, 3) unit reflected direction (toward the scene), rig frame
    radius_m: np.ndarray  # (N,) distance of M from the mirror axis [m]


def mirror_implicit(cam: Camera, p: np.ndarray) -> np.ndarray:
    """F(p) for points p (..., 3): zero on the quadric, > 0 above the upper sheet (inside it)."""
    m = cam.mirror
    dz = p[..., 2] - cam.z_mid_m
    dx = p[..., 0] - cam.viewpoint_m[0]
    dy = p[..., 1] - cam.viewpoint_m[1]
    return dz * dz / (m.a_m * m.a_m) - (dx * dx + dy * dy) / (m.b_m * m.b_m) - 1.0


def mirror_gradient(cam: Camera, p: np.ndarray) -> np.ndarray:
    """grad F at p (..., 3); its direction is the surface normal (pointing into the sheet)."""
    m = cam.mirror
    g = np.empty(p.shape, dtype=float)
    g[..., 0] = -2.0 * (p[..., 0] - cam.viewpoint_m[0]) / (m.b_m * m.b_m)
    g[..., 1] = -2.0 * (p[..., 1] - cam.viewpoint_m[1]) / (m.b_m * m.b_m)
    g[..., 2] = 2.0 * (p[..., 2] - cam.z_mid_m) / (m.a_m * m.a_m)
    return g


def pixel_rays(cam: Camera, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit directions (N, 3), camera = rig axes (camera looks up +z, u along +x, v along +y).
    Distortion (OpenCV k1, k2, p1, p2) is removed by fixed-point iteration on the normalised
    coordinates; skew enters as u = fx x + skew y + cx."""
    k = cam.intrinsics
    yd = (np.asarray(v, float) - k.cy_px) / k.fy_px
    xd = (np.asarray(u, float) - k.cx_px - k.skew * yd) / k.fx_px
    x, y = xd.copy(), yd.copy()
    if k.k1 or k.k2 or k.p1 or k.p2:
        for _ in range(30):   # contraction for realistic (small) distortion
            r2 = x * x + y * y
            radial = 1.0 + k.k1 * r2 + k.k2 * r2 * r2
            dx = 2 * k.p1 * x * y + k.p2 * (r2 + 2 * x * x)
            dy = k.p1 * (r2 + 2 * y * y) + 2 * k.p2 * x * y
            x, y = (xd - dx) / radial, (yd - dy) / radial
    d = np.stack([x, y, np.ones_like(x)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _intersect(cam: Camera, d: np.ndarray, r_limit_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance t along unit rays d from the pinhole to the upper sheet, NaN if the ray does not
    meet it within radius r_limit_m. Bracket: at z' = 0 F < 0 (below the sheet); at the height
    z'_lim of the sheet's rim F >= 0 iff the ray is inside the rim there, and the region above the
    sheet is convex, so there is exactly one crossing in between. Then bisection narrows it and
    Newton polishes it to machine precision (never leaving the bracket)."""
    m = cam.mirror
    half_c = 0.5 * m.c_m
    dz = d[:, 2]
    z_lim = m.a_m * np.sqrt(1.0 + (r_limit_m / m.b_m) ** 2)
    P = cam.pinhole_m
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where(dz > 0, half_c / dz, np.nan)
        hi = np.where(dz > 0, (half_c + z_lim) / dz, np.nan)

    def f(t):
        return mirror_implicit(cam, P + t[:, None] * d)

    hit = np.isfinite(hi) & (f(np.nan_to_num(hi)) >= 0)
    lo, hi = lo[hit], hi[hit]
    dh = d[hit]
    for _ in range(30):                       # bracket width -> 1e-9 of its start
        mid = 0.5 * (lo + hi)
        above = mirror_implicit(cam, P + mid[:, None] * dh) >= 0
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
    t = 0.5 * (lo + hi)
    for _ in range(4):                        # quadratic convergence from a 1e-10 m bracket
        p = P + t[:, None] * dh
        fp = mirror_implicit(cam, p)
        dfdt = np.einsum("ij,ij->i", mirror_gradient(cam, p), dh)
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = t - fp / dfdt
        t = np.where(np.isfinite(tn) & (tn >= lo) & (tn <= hi), tn, t)
    out = np.full(d.shape[0], np.nan)
    out[hit] = t
    return out, hit


def reflect(d: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Law of reflection for unit d and unit normal n: d - 2 (d.n) n."""
    return d - 2.0 * np.einsum("ij,ij->i", d, n)[:, None] * n


def trace_directions(cam: Camera, d: np.ndarray, clip: bool = True) -> Trace:
    """Trace unit pinhole rays d (N, 3). clip=False extends the mirror past r_max (used by the
    inverse so Gauss-Newton steps just outside the rim stay defined); kinds still follow the rim."""
    m = cam.mirror
    r_limit = m.r_max_m if clip else 3.0 * m.r_max_m
    n_px = d.shape[0]
    kind = np.zeros(n_px, np.uint8)
    mirror = np.full((n_px, 3), np.nan)
    dir_out = np.full((n_px, 3), np.nan)
    radius = np.full(n_px, np.nan)
    for s in range(0, n_px, _CHUNK):
        ds = d[s:s + _CHUNK]
        t, hit = _intersect(cam, ds, r_limit)
        M = cam.pinhole_m + t[hit, None] * ds[hit]
        g = mirror_gradient(cam, M)
        n = g / np.linalg.norm(g, axis=1, keepdims=True)
        out = reflect(ds[hit], n)
        rad = np.hypot(M[:, 0] - cam.viewpoint_m[0], M[:, 1] - cam.viewpoint_m[1])
        idx = np.nonzero(hit)[0] + s
        mirror[idx], dir_out[idx], radius[idx] = M, out, rad
        k = np.where(rad < m.r_min_m, KIND_BODY, KIND_MIRROR).astype(np.uint8)
        k[rad > m.r_max_m] = KIND_MISS
        kind[idx] = k
    return Trace(kind=kind, mirror_m=mirror, dir_out=dir_out, radius_m=radius)


def trace_pixels(cam: Camera, u: np.ndarray, v: np.ndarray, clip: bool = True) -> Trace:
    return trace_directions(cam, pixel_rays(cam, np.ravel(u), np.ravel(v)), clip=clip)


def trace_image(cam: Camera) -> Trace:
    """Every pixel of the camera, row-major (index = v * width + u)."""
    k = cam.intrinsics
    v, u = np.mgrid[0:k.height_px, 0:k.width_px]
    return trace_pixels(cam, u.astype(float), v.astype(float))


@dataclasses.dataclass
class Projection:
    u_px: np.ndarray
    v_px: np.ndarray
    valid: np.ndarray          # bool: converged, on the usable mirror annulus, inside the image
    residual_rad: np.ndarray   # angle between the traced ray and the direction to the point


def _initial_guess(cam: Camera, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start from the axial symmetry of the optics: trace one radial line of normalised
    coordinates once, tabulate the reflected ray's elevation, and look the point's elevation up."""
    rho = np.linspace(0.0, 1.0, 4001)
    d = np.stack([rho, np.zeros_like(rho), np.ones_like(rho)], axis=1)
    tr = trace_directions(cam, d / np.linalg.norm(d, axis=1, keepdims=True), clip=False)
    ok = np.isfinite(tr.dir_out[:, 0])
    elev = np.arctan2(tr.dir_out[ok, 2], np.hypot(tr.dir_out[ok, 0], tr.dir_out[ok, 1]))
    rho = rho[ok]
    order = np.argsort(elev)
    rel = X - cam.viewpoint_m
    e_x = np.arctan2(rel[:, 2], np.hypot(rel[:, 0], rel[:, 1]))
    phi = np.arctan2(rel[:, 1], rel[:, 0])
    r_n = np.interp(e_x, elev[order], rho[order])
    k = cam.intrinsics
    y = r_n * np.sin(phi)
    return k.cx_px + k.fx_px * r_n * np.cos(phi) + k.skew * y, k.cy_px + k.fy_px * y


def _residual(cam: Camera, X: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """w - d_out (N, 3): unit direction from the mirror point to X minus the traced ray."""
    tr = trace_pixels(cam, u, v, clip=False)
    w = X - tr.mirror_m
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    return w - tr.dir_out


def project_numeric(cam: Camera, X: np.ndarray, iterations: int = 12) -> Projection:
    """Numeric inverse of the tracer: the pixel whose traced ray passes through each rig-frame
    point X (N, 3), by Gauss-Newton on (u, v) with a central-difference Jacobian of the tracer
    (step 1e-3 px; the Jacobian's accuracy only affects the rate, not the converged root)."""
    X = np.atleast_2d(np.asarray(X, float))
    u, v = _initial_guess(cam, X)
    h = 1e-3
    for _ in range(iterations):
        r = _residual(cam, X, u, v)
        ju = (_residual(cam, X, u + h, v) - _residual(cam, X, u - h, v)) / (2 * h)
        jv = (_residual(cam, X, u, v + h) - _residual(cam, X, u, v - h)) / (2 * h)
        a11 = np.einsum("ij,ij->i", ju, ju)
        a12 = np.einsum("ij,ij->i", ju, jv)
        a22 = np.einsum("ij,ij->i", jv, jv)
        b1 = -np.einsum("ij,ij->i", ju, r)
        b2 = -np.einsum("ij,ij->i", jv, r)
        det = a11 * a22 - a12 * a12
        with np.errstate(divide="ignore", invalid="ignore"):
            du = (a22 * b1 - a12 * b2) / det
            dv = (a11 * b2 - a12 * b1) / det
        step_ok = np.isfinite(du) & np.isfinite(dv)
        # Limit steps to 50 px so a poor start cannot jump off the mirror's defined region.
        scale = np.minimum(1.0, 50.0 / np.maximum(np.hypot(du, dv), 1e-300))
        u = np.where(step_ok, u + scale * du, u)
        v = np.where(step_ok, v + scale * dv, v)
        if np.all(~step_ok | (np.hypot(du, dv) < 1e-9)):
            break
    tr = trace_pixels(cam, u, v)
    w = X - np.where(np.isfinite(tr.mirror_m), tr.mirror_m, 0.0)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    # |w x d| = sin(angle): accurate near zero, unlike arccos of the dot product.
    res = np.where(np.einsum("ij,ij->i", w, tr.dir_out) > 0,
                   np.linalg.norm(np.cross(w, tr.dir_out), axis=1), np.inf)
    k = cam.intrinsics
    valid = ((tr.kind == KIND_MIRROR) & np.isfinite(res) & (res < 1e-9) &
             (u >= -0.5) & (u <= k.width_px - 0.5) & (v >= -0.5) & (v <= k.height_px - 0.5))
    return Projection(u_px=u, v_px=v, valid=valid, residual_rad=np.where(np.isfinite(res), res, np.inf))
