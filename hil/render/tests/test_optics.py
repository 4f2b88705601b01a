"""Self checks of the numerical tracer: the mirror point is on the quadric, the pixel convention of
docs/frames.md holds, the law of reflection sends every ray through the viewpoint, and the numeric
inverse agrees with an independent construction (the line from the point to the viewpoint)."""
import numpy as np
import pytest

from hil.render import optics


def _disc_pixels(cam, n, seed, r_lo=0.0, r_hi=1.0):
    """Random pixels over the annulus of the mirror image (radii in units of the rim radius)."""
    rng = np.random.default_rng(seed)
    k = cam.intrinsics
    rim_px = _rim_radius_px(cam)
    r = rim_px * np.sqrt(rng.uniform(r_lo ** 2, r_hi ** 2, n))
    a = rng.uniform(-np.pi, np.pi, n)
    return k.cx_px + r * np.cos(a), k.cy_px + r * np.sin(a)


def _rim_radius_px(cam):
    # The rim r = r_max at z' = a sqrt(1 + r^2/b^2) seen from the pinhole c/2 below the midpoint.
    m = cam.mirror
    z = m.a_m * np.sqrt(1 + (m.r_max_m / m.b_m) ** 2)
    return cam.intrinsics.fx_px * m.r_max_m / (z + m.c_m / 2)


@pytest.mark.parametrize("name", ["omni1", "omni3"])
def test_mirror_point_on_quadric_and_pixel_convention(rig, name):
    cam = rig.cameras[name]
    u, v = _disc_pixels(cam, 5000, seed=1)
    tr = optics.trace_pixels(cam, u, v)
    hit = tr.kind != optics.KIND_MISS
    assert hit.mean() > 0.99   # strictly inside the rim (up to rounding at the edge)
    M = tr.mirror_m[hit]
    # On the surface, to machine precision (F is O(1) across the mirror).
    assert np.max(np.abs(optics.mirror_implicit(cam, M))) < 1e-12
    assert np.all(M[:, 2] > cam.z_mid_m)                # upper sheet
    # docs/frames.md: u = cx + fx (Mx - Px)/(Mz - Pz), v = cy + fy (My - Py)/(Mz - Pz).
    k, P = cam.intrinsics, cam.pinhole_m
    np.testing.assert_allclose(k.cx_px + k.fx_px * (M[:, 0] - P[0]) / (M[:, 2] - P[2]), u[hit], atol=1e-9)
    np.testing.assert_allclose(k.cy_px + k.fy_px * (M[:, 1] - P[1]) / (M[:, 2] - P[2]), v[hit], atol=1e-9)


@pytest.mark.parametrize("name", ["omni1", "omni3"])
def test_reflected_rays_pass_through_viewpoint(rig, name):
    # The single-viewpoint property is not built into the tracer; it must come out of the
    # reflection law on the hyperboloid (SPEC §2: rays toward Fi reflect through Fii).
    cam = rig.cameras[name]
    u, v = _disc_pixels(cam, 5000, seed=2)
    tr = optics.trace_pixels(cam, u, v)
    ok = tr.kind == optics.KIND_MIRROR
    M, d = tr.mirror_m[ok], tr.dir_out[ok]
    dist_to_line = np.linalg.norm(np.cross(cam.viewpoint_m - M, d), axis=1)
    assert np.max(dist_to_line) < 1e-12
    # ... and the reflected ray leaves the mirror away from the viewpoint (toward the scene).
    assert np.all(np.einsum("ij,ij->i", M - cam.viewpoint_m, d) > 0)
    # Equal angles about the normal, incident/normal/reflected coplanar.
    g = optics.mirror_gradient(cam, M)
    n = g / np.linalg.norm(g, axis=1, keepdims=True)
    d_in = M - cam.pinhole_m
    d_in /= np.linalg.norm(d_in, axis=1, keepdims=True)
    np.testing.assert_allclose(np.einsum("ij,ij->i", d_in, n), -np.einsum("ij,ij->i", d, n), atol=1e-12)
    assert np.max(np.abs(np.einsum("ij,ij->i", np.cross(d_in, n), d))) < 1e-12


def test_kinds_follow_the_mirror_annulus(rig):
    cam = rig.cameras["omni1"]
    rim = _rim_radius_px(cam)
    k = cam.intrinsics
    tr = optics.trace_pixels(cam, k.cx_px + np.array([0.0, 20.0, 0.98 * rim, 1.02 * rim, 1200.0]),
                             np.full(5, k.cy_px))
    assert list(tr.kind) == [optics.KIND_BODY, optics.KIND_BODY, optics.KIND_MIRROR,
                             optics.KIND_MISS, optics.KIND_MISS]
    assert np.isnan(tr.dir_out[3]).all()
    # Elevation band of the default mirror seen from F: about -46 deg (r_min) to +31 deg (r_max).
    full = optics.trace_image(cam.with_size(320, 240))
    d = full.dir_out[full.kind == optics.KIND_MIRROR]
    elev = np.degrees(np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1])))
    assert -47 < elev.min() < -44 and 29 < elev.max() < 31.1


def _project_via_viewpoint(cam, X):
    """Independent reference for the inverse: SPEC §2's definition, M is where the line from X
    toward the viewpoint F first meets the mirror (bisection on F along that segment), then the
    pinhole formula of docs/frames.md."""
    F = cam.viewpoint_m
    lo, hi = np.zeros(len(X)), np.ones(len(X))     # s: p = X + s (F - X); F(X) < 0 < F(F)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        inside = optics.mirror_implicit(cam, X + mid[:, None] * (F - X)) > 0
        hi, lo = np.where(inside, mid, hi), np.where(inside, lo, mid)
    M = X + hi[:, None] * (F - X)
    k, P = cam.intrinsics, cam.pinhole_m
    return (k.cx_px + k.fx_px * (M[:, 0] - P[0]) / (M[:, 2] - P[2]),
            k.cy_px + k.fy_px * (M[:, 1] - P[1]) / (M[:, 2] - P[2]))


@pytest.mark.parametrize("name", ["omni1", "omni3"])
def test_numeric_inverse_round_trip_and_reference(rig, name):
    cam = rig.cameras[name]
    u, v = _disc_pixels(cam, 3000, seed=3, r_lo=0.1, r_hi=0.995)
    tr = optics.trace_pixels(cam, u, v)
    ok = tr.kind == optics.KIND_MIRROR
    s = np.random.default_rng(4).uniform(0.5, 6.0, ok.sum())
    X = tr.mirror_m[ok] + s[:, None] * tr.dir_out[ok]
    p = optics.project_numeric(cam, X)
    assert p.valid.all()
    assert np.max(np.hypot(p.u_px - u[ok], p.v_px - v[ok])) < 1e-6
    ur, vr = _project_via_viewpoint(cam, X)
    assert np.max(np.hypot(p.u_px - ur, p.v_px - vr)) < 1e-6


def test_numeric_inverse_rejects_unseen_points(rig):
    cam = rig.cameras["omni1"]
    F = cam.viewpoint_m
    # Straight up (+60 deg, above the +31 deg rim), straight down (-80 deg, the camera body's
    # reflection), and one inside the usable band as a control.
    X = F + np.array([[1.0, 0.3, np.tan(np.radians(60))], [0.2, 0.1, -np.tan(np.radians(80)) * 0.22],
                      [2.0, 1.0, 0.0]])
    p = optics.project_numeric(cam, X)
    assert list(p.valid) == [False, False, True]


def test_distortion_and_skew_are_inverted(rig):
    # With non-zero distortion, pixel_rays must undo it: re-distorting the ray gives the pixel.
    import dataclasses
    cam = rig.cameras["omni1"]
    k = dataclasses.replace(cam.intrinsics, k1=-0.08, k2=0.01, p1=1e-3, p2=-5e-4, skew=0.7)
    cam = dataclasses.replace(cam, intrinsics=k)
    u, v = _disc_pixels(cam, 500, seed=5)
    d = optics.pixel_rays(cam, u, v)
    x, y = d[:, 0] / d[:, 2], d[:, 1] / d[:, 2]
    r2 = x * x + y * y
    radial = 1 + k.k1 * r2 + k.k2 * r2 * r2
    xd = x * radial + 2 * k.p1 * x * y + k.p2 * (r2 + 2 * x * x)
    yd = y * radial + k.p1 * (r2 + 2 * y * y) + 2 * k.p2 * x * y
    np.testing.assert_allclose(k.fx_px * xd + k.skew * yd + k.cx_px, u, atol=1e-8)
    np.testing.assert_allclose(k.fy_px * yd + k.cy_px, v, atol=1e-8)
    # The numeric inverse still round-trips through the distorted camera.
    tr = optics.trace_pixels(cam, u, v)
    ok = tr.kind == optics.KIND_MIRROR
    p = optics.project_numeric(cam, tr.mirror_m[ok] + 2.0 * tr.dir_out[ok])
    assert p.valid.all() and np.max(np.hypot(p.u_px - u[ok], p.v_px - v[ok])) < 1e-6
