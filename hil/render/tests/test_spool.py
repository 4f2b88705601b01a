"""The CLI and its spool directory, used as a consumer (vision_pc, #8) would use it."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import io

from hil.render.spool import SpoolError, png_bytes, read_times

from .conftest import REPO

SCEN = REPO / "hil" / "scenarios" / "case1_nearer_mover.yaml"


def _cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "hil.render", *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, env={**os.environ, **(env or {})}, timeout=300)


@pytest.fixture(scope="module")
def spool(core, tmp_path_factory):
    out = tmp_path_factory.mktemp("spool")
    r = _cli(SCEN, "--out", out, "--size", "320x240", "--start", "15", "--frames", "4")
    assert r.returncode == 0, r.stderr
    return out


def test_layout_is_consumable(spool):
    times = read_times(spool)
    assert [n for n, _ in times] == ["000015", "000016", "000017", "000018"]
    assert times[1][1] == pytest.approx(16 / 6.0)
    for d in ("cam1", "cam3", "masks/cam1", "masks/cam3"):
        assert sorted(p.stem for p in (spool / d).glob("*.png")) == [n for n, _ in times]
    assert not list(spool.rglob("*.tmp"))
    js = (spool / "joint_states.csv").read_text().splitlines()
    assert js[0] == "stamp_s,yaw_rad,pitch_rad,roll_rad" and len(js) == 5
    img = Image.open(spool / "cam1" / "000016.png")
    assert img.size == (320, 240) and img.mode == "RGB"


def test_masks_match_ground_truth(spool):
    gt = json.loads((spool / "gt" / "000017.json").read_text())
    assert gt["stamp_ns"] == round(17 / 6.0 * 1e9) and gt["head"]["yaw_rad"] == 0.0
    for cam in ("cam1", "cam3"):
        mask = np.array(Image.open(spool / gt["masks"][cam]))
        assert mask.dtype == np.uint16
        for o in gt["objects"]:
            px = o["pixels"][cam]
            ys, xs = np.nonzero(mask == o["id"])
            assert px["count"] == len(xs)
            if len(xs):
                assert px["centroid_u_px"] == pytest.approx(xs.mean())
                assert px["centroid_v_px"] == pytest.approx(ys.mean())
    ball = next(o for o in gt["objects"] if o["name"] == "object_2_ball")
    assert ball["moving"] and ball["pixels"]["cam1"]["count"] > 0


def test_lms_scan(spool):
    gt = json.loads((spool / "gt" / "000015.json").read_text())
    s = gt["lms"]
    assert len(s["ranges_m"]) == 361 and s["angle_increment_rad"] == pytest.approx(np.radians(0.5))
    assert s["angle_min_rad"] == pytest.approx(-np.pi / 2)
    true = np.array([np.nan if x is None else x for x in s["true_ranges_m"]])
    meas = np.array([np.nan if x is None else x for x in s["ranges_m"]])
    # Beam 0 deg along +x hits the x_pos wall, 4.0 m ahead of the scanner (x = 0), unless blocked.
    if s["ids"][180] == 0:
        assert true[180] == pytest.approx(4.0, abs=1e-5)
    # The -90 deg beam looks along -y to the y_neg wall at 3.5 m.
    assert true[0] == pytest.approx(3.5, abs=1e-5)
    err = meas - true
    assert np.all(np.abs(err) < 0.035 + 5 * 0.010)        # systematic + 5 sigma
    assert 0.005 < np.std(err) < 0.03                      # it is noisy, at the datasheet's level


def test_existing_sequence_needs_clean(spool):
    r = _cli(SCEN, "--out", spool, "--size", "320x240", "--frames", "1")
    assert r.returncode == 2 and "--clean" in r.stderr


def test_cli_errors_are_clear(core, tmp_path):
    r = _cli(tmp_path / "nope.yaml", "--out", tmp_path / "o")
    assert r.returncode == 2 and "cannot read scenario" in r.stderr
    r = _cli(SCEN, "--out", tmp_path / "o", "--size", "640x640")
    assert r.returncode == 2 and "aspect ratio" in r.stderr
    r = _cli(SCEN, "--out", tmp_path / "o", "--frames", "99")
    assert r.returncode == 2 and "outside the scenario" in r.stderr


def test_missing_native_core_is_named(tmp_path):
    r = _cli(SCEN, "--out", tmp_path / "o", "--size", "160x120", env={"PANOHEAD_BUILD_DIR": str(tmp_path)})
    assert r.returncode == 2
    assert "renderer native core not found" in r.stderr and "panohead_render" in r.stderr


@pytest.mark.parametrize("level", [0, 1, 6])
def test_png_encoder_round_trips_through_pillow(level):
    rng = np.random.default_rng(level)
    rgb = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    ids = rng.integers(0, 65536, (37, 53), dtype=np.uint16)
    assert np.array_equal(np.array(Image.open(io.BytesIO(png_bytes(rgb, level)))), rgb)
    assert np.array_equal(np.array(Image.open(io.BytesIO(png_bytes(ids, level)))), ids)
    with pytest.raises(SpoolError, match="cannot write a PNG"):
        png_bytes(rgb.astype(np.float32), level)
