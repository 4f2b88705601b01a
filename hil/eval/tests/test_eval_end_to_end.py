"""hil.eval end to end on the real binaries: scenarios rendered by hil.render at 640x480 (a rig file
scaled to that size, the pipeline at panorama level 0), scored by `python -m hil.eval --json`.

Floors, not results: the full-resolution figures are in docs/perception.md; at 640x480 the renderer
aliases more and the figures are lower (measured at 7c23464: case 1 F1 0.89, head_and_person_move
0.70 vs MOG2 0.01, head_moves_static_scene 8 vs 92 FP frames/100). These catch a pipeline that
stops compensating the head's motion or stops finding movers; they do not certify the acceptance
figures.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
BUILD = Path(os.environ.get("PANOHEAD_BUILD_DIR", REPO / "build" / "release"))
BIN = BUILD / "vision_pc" / "vision_pc"
SCALE = 0.25  # 2560x1920 -> 640x480

pytestmark = [
    pytest.mark.slow,   # three 640x480 renders and six detect runs: ~40 s on 2 cores
    pytest.mark.skipif(not BIN.exists(), reason=f"{BIN} not built (set PANOHEAD_BUILD_DIR)"),
    pytest.mark.skipif(not (BUILD / "hil" / "render" / "native" / "libpanohead_render.so").exists(),
                       reason="renderer native core not built in PANOHEAD_BUILD_DIR"),
]


@pytest.fixture(scope="module")
def rows(tmp_path_factory) -> dict[str, dict]:
    tmp = tmp_path_factory.mktemp("eval")

    def intr(m: re.Match) -> str:
        return (f"intrinsics: {{width_px: {int(2560 * SCALE)}, height_px: {int(1920 * SCALE)}, fx_px: {2700 * SCALE}, "
                f"fy_px: {2700 * SCALE}, cx_px: {(1279.5 + 0.5) * SCALE - 0.5}, cy_px: {(959.5 + 0.5) * SCALE - 0.5}, skew: 0.0}}")
    calib = tmp / "rig_640.yaml"
    calib.write_text(re.sub(r"intrinsics: \{[^}]*\}", intr, (REPO / "calib" / "default_rig.yaml").read_text()))
    config = tmp / "vision_pc.yaml"
    text = (REPO / "config" / "vision_pc.yaml").read_text().replace("  level: 2 ", "  level: 0 ")
    assert "  level: 0 " in text
    config.write_text(text)
    env = dict(os.environ, PANOHEAD_BUILD_DIR=str(BUILD))
    spools = []
    for name in ("case1_nearer_mover", "head_and_person_move", "head_moves_static_scene"):
        out = tmp / name
        r = subprocess.run([sys.executable, "-m", "hil.render", str(REPO / "hil" / "scenarios" / f"{name}.yaml"),
                            "--out", str(out), "--size", "640x480", "--no-cache"],
                           cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, r.stderr
        spools.append(str(out))
    js = tmp / "rows.json"
    r = subprocess.run([sys.executable, "-m", "hil.eval", "--vision-pc", str(BIN), "--calib", str(calib),
                        "--config", str(config), "--work", str(tmp / "work"), "--json", str(js), *spools],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    print(r.stdout)
    return {row["ours"]["scenario"]: row for row in json.loads(js.read_text())}


def test_a_walker_is_found_and_attended(rows):
    ours = rows["case1_nearer_mover"]["ours"]
    assert ours["f1"] >= 0.8, ours
    assert ours["az_med_deg"] <= 0.5 and ours["el_med_deg"] <= 0.5, ours
    assert ours["attention"] >= 0.7, ours


def test_ego_motion_is_compensated_where_mog2_is_not(rows):
    """The head pans over a static room: MOG2 sees the whole world move, ours nearly nothing."""
    row = rows["head_moves_static_scene"]
    assert row["mog2"]["fp_frames_per_100"] >= 75, row["mog2"]
    assert row["ours"]["fp_frames_per_100"] <= 20, row["ours"]
    # The head pans while a person walks: ours finds the person, MOG2 drowns in false positives.
    row = rows["head_and_person_move"]
    assert row["ours"]["f1"] >= 0.55 and row["mog2"]["f1"] <= 0.2, row
    assert row["ours"]["f1"] >= row["mog2"]["f1"] + 0.4, row
