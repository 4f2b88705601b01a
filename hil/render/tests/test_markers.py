"""Marker test: small spheres rendered at known 3-D points appear where the numeric inverse of
the tracer says (the same check the cross-check runs against vision_pc's closed form)."""
import math

import numpy as np
import pytest

from hil.render import optics
from hil.render.renderer import StereoRenderer
from hil.render.scene import load_scenario

from .conftest import REPO

MARKER_R_M = 0.03


def _markers():
    pts = []
    for i, (az_deg, el_deg, d_m) in enumerate([(20, -30, 1.5), (75, -10, 2.0), (140, 5, 2.5), (-160, -20, 1.8),
                                               (-100, 15, 3.0), (-35, 0, 2.2), (100, -38, 1.4), (-60, 20, 1.6)]):
        az, el = math.radians(az_deg), math.radians(el_deg)
        pts.append((i + 101, d_m * math.cos(az), d_m * math.sin(az), d_m * math.tan(el)))
    return pts


@pytest.fixture(scope="module")
def rendered(core, rig, tmp_path_factory):
    # Head at zero pose, default mounting: rig = base - (0, 0, 0.10); markers given relative to F2.
    objs = "\n".join(
        f"  - {{id: {i}, name: m{i}, shape: {{type: sphere, radius_m: {MARKER_R_M}, material: lit}}, "
        f"motion: {{type: static, position_m: [{x}, {y}, {z + rig.h_m + 0.10}]}}}}" for i, x, y, z in _markers())
    p = tmp_path_factory.mktemp("markers") / "markers.yaml"
    p.write_text(f"base: {REPO / 'hil/scenarios/_room.yaml'}\nname: markers\nframes: 1\n"
                 f"materials: {{lit: {{pattern: flat, color_a: [1, 1, 1], emissive: [3, 3, 3]}}}}\n"
                 f"objects:\n{objs}\n")
    sc = load_scenario(p)
    sc.objects = [o for o in sc.objects if o.name.startswith("m")]   # no furniture in the way
    r = StereoRenderer(rig, size=(1280, 960))
    return r, r.render_frame(sc, 0)


def test_marker_centroids_match_numeric_inverse(rendered):
    r, frame = rendered
    pts = {i: np.array([x, y, z + r.rig.h_m]) for i, x, y, z in _markers()}
    checked = 0
    for cam in ("omni1", "omni3"):
        c = r.rig.cameras[cam]
        ids = sorted(pts)
        proj = optics.project_numeric(c, np.array([pts[i] for i in ids]))
        mask = frame.masks[cam]
        for i, u, v, ok in zip(ids, proj.u_px, proj.v_px, proj.valid):
            ys, xs = np.nonzero(mask == i)
            if not ok:
                assert len(xs) == 0
                continue
            assert len(xs) > 10, (cam, i)
            # Tolerance 0.25 px: a ~5 px-radius blob's centroid moves by ~0.03 px from boundary
            # quantisation and by < 0.01 px from the mapping's curvature across the blob; float32
            # rays add < 0.01 px. 0.25 px leaves margin while still catching a half-pixel
            # convention error or a wrong mounting (which move the blob by >= 0.5 px).
            assert math.hypot(xs.mean() - u, ys.mean() - v) < 0.25, (cam, i, xs.mean() - u, ys.mean() - v)
            checked += 1
    assert checked >= 14
