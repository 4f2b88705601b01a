"""Scenario loading, head-pose convention, ground truth, and the scenario library itself."""
import math
from pathlib import Path

import numpy as np
import pytest

from hil.render.renderer import StereoRenderer, azimuth_elevation_depth
from hil.render.scene import HeadPose, ScenarioError, World, load_scenario, rig_in_base

from .conftest import REPO

SCEN = REPO / "hil" / "scenarios"
LIBRARY = sorted(p for p in SCEN.glob("*.yaml") if not p.name.startswith("_"))


def test_head_pose_convention():
    # docs/frames.md: +yaw turns the face to +y, +pitch raises it, +roll puts the top toward -y.
    x, z = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    np.testing.assert_allclose(HeadPose(math.radians(90), 0, 0).R_BH() @ x, [0, 1, 0], atol=1e-12)
    assert (HeadPose(0, math.radians(30), 0).R_BH() @ x)[2] == pytest.approx(0.5)
    assert (HeadPose(0, 0, math.radians(30)).R_BH() @ z)[1] == pytest.approx(-0.5)


def test_library_is_complete_and_loads():
    names = {p.stem for p in LIBRARY}
    assert {"case1_nearer_mover", "case2_near_mover_far_others", "case3_two_people_taking_turns",
            "near_static_far_mover", "lighting_change", "head_moves_static_scene",
            "head_and_person_move"} <= names
    for p in LIBRARY:
        sc = load_scenario(p)
        assert sc.fps == 6.0 and sc.frames >= 24


@pytest.fixture(scope="module")
def small(core, rig):
    return StereoRenderer(rig, size=(320, 240))


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: p.stem)
def test_every_mover_is_seen_at_1_to_4_m(small, path):
    """For motion segmentation (#8): each non-furniture object (id >= 20) lies 1-4 m from the rig
    axis and is visible in both cameras during the sequence; the moving flags follow the script."""
    sc = load_scenario(path)
    seen = {o.id: [0, 0] for o in sc.objects if o.id >= 20}
    moved = set()
    for i in range(0, sc.frames, 6):
        f = small.render_frame(sc, i)
        for o in f.objects:
            if o["id"] in seen:
                assert 1.0 <= o["depth_m"] <= 4.0, (o["name"], o["depth_m"])
                seen[o["id"]][0] += o["pixels"]["cam1"]["count"]
                seen[o["id"]][1] += o["pixels"]["cam3"]["count"]
                if o["moving"]:
                    moved.add(o["name"])
            elif o["id"] < 20:
                assert not o["moving"]       # furniture never moves
    assert all(c1 > 0 and c3 > 0 for c1, c3 in seen.values()), seen
    static_world = path.stem in ("lighting_change", "head_moves_static_scene")
    assert (not moved) if static_world else moved


def test_ground_truth_angles_follow_the_head(small):
    sc = load_scenario(SCEN / "head_moves_static_scene.yaml")
    t = 1.2
    head = sc.head(t)
    assert abs(head.yaw_rad) > 0.3
    world = sc.world_at(t)
    f = small.render_frame(sc, int(round(t * sc.fps)))
    person = next(o for o in f.objects if o["name"] == "standing_person")
    R_BR, t_BR = rig_in_base(small.rig, f.head)
    p_b = np.array(person["position_base_m"])
    np.testing.assert_allclose(p_b, world.object_poses[20][1])
    p_rig = R_BR.T @ (p_b - t_BR)
    np.testing.assert_allclose(person["position_rig_m"], p_rig, atol=1e-12)
    az, el, depth = azimuth_elevation_depth(small.rig, p_rig)
    assert person["azimuth_rad"] == pytest.approx(az)
    # With pitch and roll near zero the rig azimuth is the base azimuth minus the yaw.
    if abs(f.head.pitch_rad) < 1e-9 and abs(f.head.roll_rad) < 1e-9:
        assert az == pytest.approx(math.atan2(p_b[1], p_b[0]) - f.head.yaw_rad)


def test_head_yaw_equals_counter_rotated_world(small):
    """Turning the head by yaw must image exactly like turning the whole world by -yaw about the
    pivot with the head at rest: checks pack_in_rig (mounting + R_BH) against a plain rotation."""
    sc = load_scenario(SCEN / "case2_near_mover_far_others.yaml")
    yaw = math.radians(35)
    world = sc.world_at(1.0)
    _, masks_a = small.render_world(world, HeadPose(yaw, 0, 0), sc.effects, 1, noise=False)
    Rz = HeadPose(-yaw, 0, 0).R_BH()
    rotated = World(t=world.t, materials=world.materials, ambient=world.ambient, object_poses={},
                    prims=[dict(p, R=Rz @ p["R"], p=Rz @ p["p"]) for p in world.prims],
                    lights=[dict(lt, pos_m=Rz @ lt["pos_m"]) for lt in world.lights])
    _, masks_b = small.render_world(rotated, HeadPose(0, 0, 0), sc.effects, 1, noise=False)
    for cam in masks_a:
        assert (masks_a[cam] == masks_b[cam]).mean() > 0.999
        assert (masks_a[cam] > 0).sum() > 500


def test_lighting_change_changes_only_the_light(small):
    sc = load_scenario(SCEN / "lighting_change.yaml")
    a, b = small.render_frame(sc, 6), small.render_frame(sc, 21)   # t = 1.0 s and 3.5 s (lamp off)
    for cam in ("omni1", "omni3"):
        assert np.array_equal(a.masks[cam], b.masks[cam])
        assert b.images[cam].mean() < a.images[cam].mean() - 3


def _write(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


BASE = f"base: {SCEN / '_room.yaml'}\nname: t\nframes: 3\n"


@pytest.mark.parametrize("extra, message", [
    ("head: {type: static, yaw_deg: 100}\n", r"head yaw 100.000 deg is outside ±90"),
    ("head: {type: keyframes, times_s: [0, 1], pitch_deg: [0, 45]}\n", r"head pitch 45.000 deg is outside ±40"),
    ("colour: red\n", r"unknown key\(s\) colour"),
    ("objects: [{id: 31, name: x, shape: {type: sphere, radius_m: 0.1, material: nope}, motion: {type: static, position_m: [1, 0, 0]}}]\n",
     r"material\(s\) nope used but not defined"),
    ("objects: [{id: 32, name: x, shape: {type: sphere, radius_m: -0.1, material: ball}, motion: {type: static, position_m: [1, 0, 0]}}]\n",
     r"objects\[5\]\.shape\.radius_m' = -0.1 is outside"),
    ("objects: [{id: 2, name: x, shape: {type: sphere, radius_m: 0.1, material: ball}, motion: {type: static, position_m: [1, 0, 0]}}]\n",
     r"'objects\[5\]\.id' 2 is used twice"),
    ("objects: [{id: 30, name: x, shape: {type: sphere, radius_m: 0.1, material: ball}, motion: {type: waypoints, times_s: [0, 0], positions_m: [[1, 0, 0], [2, 0, 0]]}}]\n",
     r"times_s' must be strictly increasing"),
    ("objects: [{id: 33, name: walker, shape: {type: sphere, radius_m: 0.2, material: ball}, motion: {type: waypoints, times_s: [0, 0.4], positions_m: [[3, 0, 0], [4.5, 0, 0]]}}]\n",
     r"object 'walker' \(id 33\) leaves the room at frame 2 \(t = 0.33 s\): x = 4\.\d+ m is outside the room's \[-3.000, 4.000\] m"),
    # an arm hung in front of a body and swung back passes through it (case 3 until session 7)
    ("objects: [{id: 34, name: body, shape: {type: person, height_m: 1.7, radius_m: 0.2, material: ball}, motion: {type: static, position_m: [2, 0, -0.4]}},"
     " {id: 35, name: arm, shape: {type: capsule, radius_m: 0.05, length_m: 0.5, material: ball}, motion: {type: swing, pivot_m: [1.72, 0, 0.0],"
     " offset_m: [0, 0, -0.3], axis: [0, -1, 0], amplitude_deg: 60, period_s: 1.0}}]\n",
     r"objects 'body' \(id 34\) and 'arm' \(id 35\) pass through each other at t = 0\.\d+ s \(frame \d\.\d\d\): 0\.\d+ m deep"),
])
def test_bad_scenarios_name_file_and_key(tmp_path, extra, message):
    p = _write(tmp_path, BASE + extra)
    with pytest.raises(ScenarioError, match=message) as e:
        load_scenario(p)
    assert str(p) in str(e.value) or "s.yaml" in str(e.value)


def test_segment_distance_matches_dense_sampling():
    """The interpenetration check's closest distance between two segments, against the minimum over
    a dense grid of point pairs (crossing, parallel, skew, end-to-end, and a point as one segment)."""
    from hil.render.scene import _segment_distance
    rng = np.random.default_rng(7)
    cases = [(np.array(a, float), np.array(b, float), np.array(c, float), np.array(d, float)) for a, b, c, d in [
        ([0, 0, 0], [1, 0, 0], [0.5, -1, 0.3], [0.5, 1, 0.3]),     # skew, closest inside both: 0.3
        ([0, 0, 0], [1, 0, 0], [0, 0.2, 0], [1, 0.2, 0]),          # parallel
        ([0, 0, 0], [1, 0, 0], [2, 0.5, 0], [3, 1, 0]),            # closest at two ends
        ([0, 0, 0], [0, 0, 0], [1, -1, 0], [1, 1, 0]),             # a point and a segment
    ]] + [tuple(rng.uniform(-1, 1, (4, 3))) for _ in range(20)]
    s = np.linspace(0, 1, 401)
    for a0, a1, b0, b1 in cases:
        pa, pb = a0 + s[:, None] * (a1 - a0), b0 + s[:, None] * (b1 - b0)
        dense = np.sqrt(((pa[:, None, :] - pb[None, :, :]) ** 2).sum(-1)).min()
        got = _segment_distance(a0, a1, b0, b1)
        assert got <= dense + 1e-9 and got == pytest.approx(dense, abs=5e-3)
    assert _segment_distance(*cases[0]) == pytest.approx(0.3)


def test_moving_means_moved_since_the_previous_frame(tmp_path, small):
    """Ground truth "moving" = moved during the frame interval ending at the frame (what a camera at
    the frame rate sees): a ball starting exactly at a frame's instant is not moving there (it is
    where it was a frame earlier), and a ball that stopped between two frames is moving in the
    second; a swing whose poses repeat on consecutive frames is not moving on the repeat."""
    sc = load_scenario(_write(tmp_path, BASE.replace("frames: 3", "frames: 12") + (
        "objects:\n"
        "  - {id: 30, name: ball, shape: {type: sphere, radius_m: 0.1, material: ball}, motion: {type: waypoints,"
        " times_s: [0.5, 1.2], positions_m: [[1.6, -1.3, -1.1], [1.6, 1.3, -1.1]], ease: false}}\n"
        "  - {id: 31, name: arm, shape: {type: capsule, radius_m: 0.05, length_m: 0.5, material: ball}, motion:"
        " {type: swing, pivot_m: [1.1, 1.3, 0.0], offset_m: [0, 0, -0.3], axis: [1, 0, 0], amplitude_deg: 60,"
        " period_s: 1.0}}\n")))
    ball, arm = sc.objects[-2], sc.objects[-1]
    dt = 1.0 / sc.fps
    moving = [ball.moved(sc.stamp_s(f), dt) for f in range(sc.frames)]
    assert sc.stamp_s(3) == pytest.approx(0.5) and ball.speeds(sc.stamp_s(3))[0] > 1.0   # starts now
    assert moving[:4] == [False] * 4 and all(moving[4:9])            # frames 4-8: t - dt < 1.2 s
    assert ball.speeds(sc.stamp_s(8))[0] == 0.0 and not any(moving[9:])   # stopped at 1.2 s, 7 < 1.2 s < 8
    # the 1 s swing at 6 fps: frames 1 and 2 are the same pose (sin 60° = sin 120°)
    assert np.allclose(arm.pose(sc.stamp_s(1))[1], arm.pose(sc.stamp_s(2))[1])
    assert arm.moved(sc.stamp_s(1), dt) and not arm.moved(sc.stamp_s(2), dt) and arm.moved(sc.stamp_s(3), dt)
    for f in (3, 8, 9):   # the renderer's ground truth says the same
        assert next(o for o in small.render_frame(sc, f).objects if o["id"] == 30)["moving"] is moving[f]


def test_head_from_csv(tmp_path):
    csv = tmp_path / "js.csv"
    csv.write_text("stamp_s,yaw_rad,pitch_rad,roll_rad\n0,0,0,0\n1,0.5,0.1,0\n")
    sc = load_scenario(_write(tmp_path, BASE + f"head: {{type: csv, path: {csv}}}\n"))
    assert sc.head(0.5).yaw_rad == pytest.approx(0.25) and sc.head(2.0).pitch_rad == pytest.approx(0.1)
    csv.write_text("stamp_s,yaw_rad,pitch_rad,roll_rad\n0,0,0,0\n1,2.0,0,0\n")
    with pytest.raises(ScenarioError, match="outside ±90"):
        load_scenario(_write(tmp_path, BASE + f"head: {{type: csv, path: {csv}}}\n"))


def test_motion_blur_smears_only_movers(small):
    import dataclasses
    sc = load_scenario(SCEN / "case1_nearer_mover.yaml")
    sharp = small.render_frame(sc, 17)
    sc.effects = dataclasses.replace(sc.effects, motion_blur_samples=4, shutter_s=0.1)
    blurred = small.render_frame(sc, 17)
    for cam in ("omni1", "omni3"):
        assert np.array_equal(sharp.masks[cam], blurred.masks[cam])     # masks at mid-exposure
        diff = np.abs(sharp.images[cam].astype(int) - blurred.images[cam].astype(int)).max(axis=2)
        ball = sharp.masks[cam] == 21                                   # 3.7 m/s: ~0.37 m smear
        static = sharp.masks[cam] == 0                                   # room: only noise differs
        assert diff[ball].mean() > 10
        assert np.median(diff[static]) <= 4


def test_visible_part_is_where_the_cameras_see_the_object(tmp_path, small):
    """The ground truth's `visible` centroid (hit points of the object's pixels, both cameras) is
    the object's own direction when all of it is in view, and away from its centre when part of it
    is hidden: a ball half behind a person (frame 0) shows its far side, ≈ 3 deg beyond its centre
    from F2, while in the open (frame 1) its visible centroid is within 1 deg."""
    sc = load_scenario(_write(tmp_path, BASE.replace("frames: 3", "frames: 2") + (
        "objects:\n"
        "  - {id: 34, name: body, shape: {type: person, height_m: 1.7, radius_m: 0.2, material: shirt_red},"
        " motion: {type: static, position_m: [2.0, 0, -0.4]}}\n"
        "  - {id: 35, name: ball, shape: {type: sphere, radius_m: 0.3, material: ball}, motion: {type: waypoints,"
        " times_s: [0, 0.2], positions_m: [[3.0, 0.25, -0.3], [3.0, 1.2, -0.3]]}}\n")))

    def ball(index):
        return next(o for o in small.render_frame(sc, index).objects if o["id"] == 35)

    def gap_deg(o):
        v = o["visible"]
        return math.degrees(math.hypot((v["azimuth_rad"] - o["azimuth_rad"]) * math.cos(o["elevation_rad"]),
                                       v["elevation_rad"] - o["elevation_rad"]))

    hidden, open_ = ball(0), ball(1)
    assert gap_deg(open_) < 1.0
    assert gap_deg(hidden) > 2.0
    assert hidden["visible"]["azimuth_rad"] > hidden["azimuth_rad"]   # the side away from the person
    # The points seen lie on the surface facing the cameras: nearer than the centre.
    assert hidden["visible"]["depth_m"] < hidden["depth_m"]
    assert open_["visible"]["depth_m"] < open_["depth_m"]
