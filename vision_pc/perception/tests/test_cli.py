"""CLI contract of `vision_pc detect` / `vision_pc run` (issue #8 item 7), on the real binary.

The sequence is rendered by hil.render (the independent renderer) at 640x480 with a rig file scaled
to that size, so the test runs in seconds; the pipeline runs unchanged (panorama.level 0).
"""
from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
BUILD = Path(os.environ.get("PANOHEAD_BUILD_DIR", REPO / "build" / "release"))
BIN = BUILD / "vision_pc" / "vision_pc"
SCALE = 0.25  # 2560x1920 -> 640x480

pytestmark = pytest.mark.skipif(not BIN.exists(), reason=f"{BIN} not built (set PANOHEAD_BUILD_DIR)")


def run(*args, **kw):
    return subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True, timeout=600, **kw)


def scaled_calib(tmp: Path) -> Path:
    text = (REPO / "calib" / "default_rig.yaml").read_text()

    def intr(m: re.Match) -> str:
        return (f"intrinsics: {{width_px: {int(2560 * SCALE)}, height_px: {int(1920 * SCALE)}, fx_px: {2700 * SCALE}, "
                f"fy_px: {2700 * SCALE}, cx_px: {(1279.5 + 0.5) * SCALE - 0.5}, cy_px: {(959.5 + 0.5) * SCALE - 0.5}, skew: 0.0}}")

    text = re.sub(r"intrinsics: \{[^}]*\}", intr, text)
    out = tmp / "rig_640.yaml"
    out.write_text(text)
    return out


@pytest.fixture(scope="module")
def spool(tmp_path_factory) -> Path:
    if not (BUILD / "hil" / "render" / "native" / "libpanohead_render.so").exists():
        pytest.skip("renderer native core not built in PANOHEAD_BUILD_DIR")
    out = tmp_path_factory.mktemp("spool") / "case1"
    env = dict(os.environ, PANOHEAD_BUILD_DIR=str(BUILD))
    r = subprocess.run([sys.executable, "-m", "hil.render", str(REPO / "hil/scenarios/case1_nearer_mover.yaml"),
                        "--out", str(out), "--size", "640x480", "--frames", "10", "--no-cache"],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def small_config(tmp_path_factory) -> Path:
    text = (REPO / "config" / "vision_pc.yaml").read_text().replace("  level: 2 ", "  level: 0 ")
    assert "  level: 0 " in text
    p = tmp_path_factory.mktemp("cfg") / "vision_pc.yaml"
    p.write_text(text)
    return p


def detect(spool: Path, tmp: Path, config: Path, cam1=None, cam3=None, extra=()):
    out = tmp / "det.jsonl"
    r = run("detect", "--calib", scaled_calib(tmp), "--cam1", cam1 or spool / "cam1", "--cam3", cam3 or spool / "cam3",
            "--joint-states", spool / "joint_states.csv", "--out", out, "--config", config, *extra)
    lines = [json.loads(x) for x in out.read_text().splitlines()] if out.exists() else []
    return r, lines


def test_detect_writes_one_record_per_frame_pair_in_the_contract_format(spool, tmp_path, small_config):
    r, lines = detect(spool, tmp_path, small_config)
    assert r.returncode == 0, r.stderr
    frames = sorted(p.stem for p in (spool / "cam1").glob("*.png"))
    assert [x["frame"] for x in lines] == frames
    keys = {"id", "azimuth_rad", "elevation_rad", "depth_m", "sigma_depth_m", "moving", "motion"}
    for rec in lines:
        assert set(rec) == {"frame", "objects", "target"}
        ids = set()
        for o in rec["objects"]:
            assert set(o) == keys
            assert isinstance(o["id"], int) and isinstance(o["moving"], bool)
            for k in ("azimuth_rad", "elevation_rad", "depth_m", "sigma_depth_m", "motion"):
                assert math.isfinite(o[k]), (rec["frame"], k)
            assert -math.pi <= o["azimuth_rad"] <= math.pi and o["depth_m"] > 0 and o["sigma_depth_m"] >= 0
            ids.add(o["id"])
        assert rec["target"] is None or rec["target"] in ids
    # The walking person is found once the background exists (frames 3..9), near its true direction.
    found = 0
    for rec in lines[3:]:
        gt = json.loads((spool / "gt" / f"{rec['frame']}.json").read_text())
        person = next(o for o in gt["objects"] if o["name"] == "object_1_person")
        found += any(abs(math.remainder(o["azimuth_rad"] - person["azimuth_rad"], 2 * math.pi)) < math.radians(3)
                     for o in rec["objects"] if o["moving"])
    assert found >= 5, lines


def test_corrupt_and_unpaired_frames_are_reported_and_skipped(spool, tmp_path, small_config):
    cam1, cam3 = tmp_path / "c1", tmp_path / "c3"
    shutil.copytree(spool / "cam1", cam1)
    shutil.copytree(spool / "cam3", cam3)
    shutil.copy(spool / "times.csv", tmp_path / "times.csv")
    (cam1 / "000004.png").write_bytes((cam1 / "000004.png").read_bytes()[:200])  # truncated PNG
    (cam3 / "000006.png").write_bytes(b"not a png at all")
    shutil.copy(cam1 / "000009.png", cam1 / "000099.png")  # only in cam1
    r, lines = detect(spool, tmp_path, small_config, cam1=cam1, cam3=cam3)
    assert r.returncode == 0, r.stderr
    names = [x["frame"] for x in lines]
    assert "000004" not in names and "000006" not in names and "000099" not in names
    assert len(names) == 8
    assert "000004" in r.stderr and "000006" in r.stderr and "000099" in r.stderr


def test_wrong_image_size_is_reported_not_a_crash(spool, tmp_path, small_config):
    # Full-size calibration against 640x480 images: every frame is refused with the reason.
    out = tmp_path / "o.jsonl"
    r = run("detect", "--calib", REPO / "calib/default_rig.yaml", "--cam1", spool / "cam1", "--cam3", spool / "cam3",
            "--out", out, "--config", small_config)
    assert r.returncode == 1
    assert "2560x1920" in r.stderr and "skipped" in r.stderr


@pytest.mark.parametrize("args, message", [
    (["--cam1", "/nonexistent/c1", "--cam3", "/nonexistent/c3"], "/nonexistent/c1"),
    (["--cam1", "."], "--cam3 is required"),
])
def test_bad_arguments_exit_2_with_a_message(tmp_path, args, message):
    r = run("detect", "--calib", REPO / "calib/default_rig.yaml", "--out", tmp_path / "o.jsonl", *args)
    assert r.returncode == 2
    assert message in r.stderr


def test_corrupt_calibration_names_the_problem(tmp_path):
    bad = tmp_path / "rig.yaml"
    bad.write_text((REPO / "calib/default_rig.yaml").read_text().replace("a_m: 0.030", "a_m: -1", 1))
    r = run("detect", "--calib", bad, "--cam1", tmp_path, "--cam3", tmp_path, "--out", tmp_path / "o.jsonl")
    assert r.returncode == 2
    assert "rig.yaml" in r.stderr and "a_m" in r.stderr


def test_debug_dir_is_created_and_an_uncreatable_one_refused(spool, tmp_path, small_config):
    dbg = tmp_path / "not" / "yet"   # created by detect, parents too
    r = run("detect", "--calib", scaled_calib(tmp_path), "--cam1", spool / "cam1", "--cam3", spool / "cam3",
            "--out", tmp_path / "o.jsonl", "--config", small_config, "--debug-dir", dbg)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in dbg.iterdir())[:2] == ["000000_cam1.png", "000000_cam3.png"]
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run("detect", "--calib", scaled_calib(tmp_path), "--cam1", spool / "cam1", "--cam3", spool / "cam3",
            "--out", tmp_path / "o2.jsonl", "--config", small_config, "--debug-dir", blocker / "d")
    assert r.returncode == 2
    assert "--debug-dir" in r.stderr and str(blocker / "d") in r.stderr
    assert not (tmp_path / "o2.jsonl").exists()


def test_malformed_joint_states_are_refused(spool, tmp_path, small_config):
    js = tmp_path / "js.csv"
    js.write_text("stamp_s,yaw_rad,pitch_rad,roll_rad\n0,0,0,0\n0.1,abc,0,0\n")
    r = run("detect", "--calib", scaled_calib(tmp_path), "--cam1", spool / "cam1", "--cam3", spool / "cam3",
            "--joint-states", js, "--out", tmp_path / "o.jsonl", "--config", small_config)
    assert r.returncode == 2
    assert "line 3" in r.stderr


def test_config_with_unknown_key_is_refused_naming_it(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((REPO / "config/vision_pc.yaml").read_text().replace("  dwell_s: 1.5", "  dwel_s: 1.5"))
    r = run("--config", bad)
    assert r.returncode != 0
    assert "dwel_s" in r.stderr


def test_config_out_of_range_is_refused_naming_key_and_range(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((REPO / "config/vision_pc.yaml").read_text().replace("threshold: 4.0", "threshold: 400"))
    r = run("run", "--config", bad)
    assert r.returncode == 2
    assert "segmentation.threshold" in r.stderr
