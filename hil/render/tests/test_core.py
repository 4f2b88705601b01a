"""The C++ scene core against an independent reference: sphere tracing of exact signed distance
functions (numpy). Sphere tracing reaches the FIRST surface along a ray, so it checks both the hit
distance and that no nearer surface was skipped; it shares no code with the analytic core."""
import math

import numpy as np
import pytest

from hil.render import native
from hil.render.rig import rpy_matrix


def _sdf_local(kind, size, q):
    if kind == native.SPHERE:
        return np.linalg.norm(q, axis=1) - size[0]
    if kind == native.CAPSULE:
        z = np.clip(q[:, 2], -size[1], size[1])
        return np.linalg.norm(q - np.stack([0 * z, 0 * z, z], 1), axis=1) - size[0]
    if kind in (native.BOX, native.ROOM):
        d = np.abs(q) - np.asarray(size)
        outside = np.linalg.norm(np.maximum(d, 0), axis=1) + np.minimum(d.max(axis=1), 0)
        return outside if kind == native.BOX else -outside
    raise ValueError(kind)


def _random_scene(rng):
    prims = [{"type": native.ROOM, "id": 0, "size": (3.0, 2.5, 1.5), "R": np.eye(3), "p": np.zeros(3)}]
    for i in range(8):
        kind = [native.SPHERE, native.BOX, native.CAPSULE][i % 3]
        size = {native.SPHERE: (rng.uniform(0.1, 0.4),),
                native.BOX: tuple(rng.uniform(0.1, 0.4, 3)),
                native.CAPSULE: (rng.uniform(0.05, 0.2), rng.uniform(0.1, 0.5))}[kind]
        R = rpy_matrix(*rng.uniform(-math.pi, math.pi, 3))
        p = rng.uniform([-2.5, -2.0, -1.0], [2.5, 2.0, 1.0])
        if np.linalg.norm(p) < 0.9:
            p *= 0.9 / np.linalg.norm(p) + 0.2
        prims.append({"type": kind, "id": i + 1, "size": size, "R": R, "p": p})
    return prims


def _pack(prims):
    mats = [{"pattern": 1, "color_a": [0.5, 0.5, 0.5], "color_b": [0.2, 0.2, 0.2], "scale_m": 0.2,
             "detail": 0.2, "emissive": [0, 0, 0]}]
    packed = [{"type": p["type"], "id": p["id"], "material": [0] * 6, "size": p["size"],
               "rot": p["R"].T, "trans": -p["R"].T @ p["p"]} for p in prims]
    return native.PackedScene(packed, mats, [{"pos_m": [0, 0, 1], "intensity": [1, 1, 1]}], [0.1] * 3)


def _sphere_trace(prims, o, d):
    t = np.zeros(len(o))
    ids = np.full(len(o), -1)
    for _ in range(400):
        x = o + t[:, None] * d
        dists = np.stack([_sdf_local(p["type"], p["size"], (x - p["p"]) @ p["R"]) for p in prims], 1)
        k = dists.argmin(axis=1)
        step = dists[np.arange(len(o)), k]
        ids = np.where(step < 1e-7, np.array([p["id"] for p in prims])[k], ids)
        t = t + np.where(ids < 0, np.maximum(step, 0), 0)
    return t, ids


def test_core_matches_sphere_tracing(core):
    rng = np.random.default_rng(11)
    prims = _random_scene(rng)
    n = 4000
    o = rng.uniform(-0.3, 0.3, (n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    _, ids, dist = native.render(_pack(prims), o.astype(np.float32), d.astype(np.float32), None, None,
                                 want_rgb=False, want_dist=True)
    t_ref, id_ref = _sphere_trace(prims, o, d)
    assert np.all(id_ref >= 0)                      # every ray ends on something (the room)
    assert (ids != 0).sum() > 200                   # the test does exercise the objects
    agree = ids == id_ref
    # Rays that graze an edge within float32 precision may pick the neighbour; allow a handful.
    assert agree.mean() > 0.998
    np.testing.assert_allclose(dist[agree], t_ref[agree], atol=2e-4)


def test_quad_and_rgb_output(core):
    # A quad at x = 1 facing the origin, emissive: the rays that hit it are bright and carry its id.
    R = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)   # local z -> world x
    prims = [{"type": native.ROOM, "id": 0, "material": [0] * 6, "size": (3, 3, 3), "rot": np.eye(3), "trans": np.zeros(3)},
             {"type": native.QUAD, "id": 7, "material": [1], "size": (0.2, 0.3), "rot": R.T, "trans": -R.T @ np.array([1.0, 0, 0])}]
    mats = [{"pattern": 0, "color_a": [0.2] * 3, "color_b": [0] * 3, "scale_m": 1, "detail": 0, "emissive": [0] * 3},
            {"pattern": 0, "color_a": [0] * 3, "color_b": [0] * 3, "scale_m": 1, "detail": 0, "emissive": [5] * 3}]
    sc = native.PackedScene(prims, mats, [], [0.5] * 3)
    d = np.array([[1, 0, 0], [1, 0.25, 0], [1, 0, 0.35], [-1, 0, 0]], np.float32)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.zeros((4, 3), np.float32)
    post = native.Post(4, 1, 0, 0, 0.0, 100.0, 1.0, 0.0, 1)
    rgb, ids, dist = native.render(sc, o, d, None, post, want_dist=True)
    assert list(ids) == [7, 7, 0, 0]     # (1, .25, 0) is inside |y| <= 0.3; (1, 0, .35) is above 0.3
    assert dist[0] == pytest.approx(1.0, abs=1e-6) and dist[3] == pytest.approx(3.0, abs=1e-6)
    assert rgb[0].min() == 255 and rgb[3].max() < 200


@pytest.mark.parametrize("edit, message", [
    (lambda p, m: p[1].update(type=9), "unknown type 9"),
    (lambda p, m: p[1].update(material=[5]), "material 5 out of range"),
    (lambda p, m: p[1].update(size=(-1.0,)), "non-positive size"),
    (lambda p, m: p[1].update(id=70000), "outside 0..65535"),
    (lambda p, m: m[0].update(scale_m=0.0), "scale_m must be > 0"),
])
def test_core_rejects_bad_scenes(core, edit, message):
    prims = [{"type": native.ROOM, "id": 0, "material": [0] * 6, "size": (3, 3, 3), "rot": np.eye(3), "trans": np.zeros(3)},
             {"type": native.SPHERE, "id": 1, "material": [0], "size": (0.5,), "rot": np.eye(3), "trans": np.zeros(3)}]
    mats = [{"pattern": 0, "color_a": [0.2] * 3, "color_b": [0] * 3, "scale_m": 1, "detail": 0, "emissive": [0] * 3}]
    edit(prims, mats)
    o = np.zeros((1, 3), np.float32)
    with pytest.raises(native.RenderError, match=message):
        native.render(native.PackedScene(prims, mats, [], [0.1] * 3), o, o + 1, None, None, want_rgb=False)


def test_core_rejects_mismatched_post(core):
    o = np.zeros((6, 3), np.float32)
    sc = native.PackedScene([], [], [], [0] * 3)
    with pytest.raises(native.RenderError, match="width\\*height"):
        native.render(sc, o, o, None, native.Post(2, 2, 0, 0, 0, 1, 1, 0, 0))


def test_tile_culling_changes_nothing(core, rig):
    """Images are traced in tiles with per-tile culling; the ids must equal the plain per-ray path."""
    from hil.render.renderer import StereoRenderer
    from hil.render.scene import load_scenario, pack_in_rig
    from .conftest import REPO
    sc = load_scenario(REPO / "hil" / "scenarios" / "case2_near_mover_far_others.yaml")
    r = StereoRenderer(rig, size=(640, 480))
    packed = pack_in_rig(sc.world_at(1.0), r.rig, sc.head(1.0))
    for cam, t in r.tables.items():
        _, tiled, _ = native.render(packed, t.origins, t.dirs, t.kind, r._post(cam, sc.effects, 1))
        _, plain, _ = native.render(packed, t.origins, t.dirs, t.kind, None, want_rgb=False)
        assert np.array_equal(tiled, plain)
        assert len(np.unique(plain)) >= 6
