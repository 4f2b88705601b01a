"""CLI contract of `vision_pc geometry project|triangulate` (issue #6), run against the real binary.

The expected pixels are computed here independently in numpy from SPEC §2 (closed-form mirror
intersection + pinhole), not by calling the library under test.
"""
import csv
import io
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]
BUILD = Path(os.environ.get("PANOHEAD_BUILD_DIR", "/work/main/build/release"))
BINARY = BUILD / "vision_pc" / "vision_pc"
RIG = REPO / "calib" / "default_rig.yaml"



def _skip_reason():
    if not BINARY.exists():
        return f"vision_pc not built at {BINARY} (set PANOHEAD_BUILD_DIR)"
    probe = subprocess.run([str(BINARY), "geometry", "--help"], capture_output=True, text=True, timeout=60)
    if "not implemented in this build" in probe.stderr:
        return f"{BINARY} predates the geometry commands (issue #6): rebuild it"
    return None


_REASON = _skip_reason()
pytestmark = pytest.mark.skipif(_REASON is not None, reason=_REASON or "")

A, B = 0.030, 0.020
E = math.hypot(A, B)
C = 2 * E
H, DH, DV = C, 0.12, 0.15
FX = FY = 2700.0
CX, CY = 1279.5, 959.5


def spec_project(x, viewpoint):
    """SPEC §2: M = first hit of the segment X→F on the upper sheet; pixel through the pinhole F − (0,0,c)."""
    w = np.asarray(x, float) - viewpoint
    n = float(np.linalg.norm(w))
    if n == 0.0:
        return False, 0.0, 0.0
    d = w / n
    # Upper sheet z'²/a² − r²/b² = 1 with F at z' = +e: |M − F| = b²/(a − e d_z).
    s = B * B / (A - E * d[2])
    m = viewpoint + s * d
    r = math.hypot(*(m[:2] - viewpoint[:2]))
    p = viewpoint - np.array([0, 0, C])
    u = CX + FX * (m[0] - p[0]) / (m[2] - p[2])
    v = CY + FY * (m[1] - p[1]) / (m[2] - p[2])
    ok = 0 < s < n and 0.005 <= r <= 0.030 and -0.5 <= u <= 2559.5 and -0.5 <= v <= 1919.5
    return ok, float(u), float(v)


def run(*args, check=True):
    res = subprocess.run([str(BINARY), *map(str, args)], capture_output=True, text=True, timeout=120)
    if check:
        assert res.returncode == 0, res.stderr
    return res


def rows(text):
    return list(csv.reader(io.StringIO(text)))


@pytest.fixture
def points(tmp_path):
    rng = np.random.default_rng(3)
    pts = []
    for _ in range(200):
        az = rng.uniform(-math.pi, math.pi)
        d = rng.uniform(0.4, 6.0)
        pts.append((d * math.cos(az), d * math.sin(az), H + rng.uniform(-0.4, 0.4) * d))
    pts += [(0.0, 0.0, 5.0), (0.0, 0.0, -5.0), (0.12, 0.0, H), (0.121, 0.0, H)]  # unreachable, self view, at F1, inside
    f = tmp_path / "points.csv"
    f.write_text("x,y,z\n" + "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in pts))
    return f, pts


def test_project_contract_matches_spec_closed_form(points):
    f, pts = points
    out = run("geometry", "project", "--calib", RIG, "--points", f).stdout
    assert "nan" not in out.lower()
    table = rows(out)
    assert table[0] == ["u1", "v1", "u3", "v3", "valid"]
    assert len(table) == len(pts) + 1
    f1, f3 = np.array([DH, 0, H]), np.array([0, 0, H + DV])
    n_valid = 0
    for x, row in zip(pts, table[1:]):
        ok1, u1, v1 = spec_project(x, f1)
        ok3, u3, v3 = spec_project(x, f3)
        assert row[4] == ("1" if ok1 and ok3 else "0"), (x, row)
        if row[4] == "1":
            n_valid += 1
            assert np.allclose([float(c) for c in row[:4]], [u1, v1, u3, v3], atol=1e-6), (x, row)
        else:
            assert row[:4] == ["", "", "", ""]
    assert n_valid > 100
    assert table[-4][4] == "0" and table[-3][4] == "0" and table[-2][4] == "0" and table[-1][4] == "0"


def test_header_is_optional(points, tmp_path):
    f, _ = points
    g = tmp_path / "noheader.csv"
    g.write_text("".join(f.read_text().splitlines(keepends=True)[1:]))
    a = run("geometry", "project", "--calib", RIG, "--points", f).stdout
    b = run("geometry", "project", "--calib", RIG, "--points", g).stdout
    assert a == b


def test_triangulate_inverts_project(points, tmp_path):
    f, pts = points
    proj = rows(run("geometry", "project", "--calib", RIG, "--points", f).stdout)[1:]
    pairs = tmp_path / "pairs.csv"
    pairs.write_text("u1,v1,u3,v3\n" + "".join(",".join(r[:4]) + "\n" if r[4] == "1" else "1279.5,959.5,1279.5,959.5\n" for r in proj))
    out = run("geometry", "triangulate", "--calib", RIG, "--pairs", pairs).stdout
    assert "nan" not in out.lower()
    table = rows(out)
    assert table[0] == ["x", "y", "z", "azimuth_rad", "elevation_rad", "depth_m", "sigma_depth_m", "valid"]
    checked = 0
    for x, p, t in zip(pts, proj, table[1:]):
        if p[4] == "0":  # image centre pairs: self view, invalid
            assert t == [""] * 7 + ["0"]
            continue
        assert t[7] == "1", (x, t)
        vals = [float(c) for c in t[:7]]
        assert np.allclose(vals[:3], x, atol=1e-6)
        assert math.isclose(vals[3], math.atan2(x[1], x[0]), abs_tol=1e-6)
        assert math.isclose(vals[4], math.atan2(x[2] - H, math.hypot(x[0], x[1])), abs_tol=1e-6)
        assert math.isclose(vals[5], math.hypot(x[0], x[1]), abs_tol=1e-6)
        assert vals[6] > 0
        checked += 1
    assert checked > 100


def test_sigma_scales_with_sigma_px(tmp_path):
    pairs = tmp_path / "p.csv"
    x = (1.5, 0.8, H + 0.1)
    _, u1, v1 = spec_project(x, np.array([DH, 0, H]))
    _, u3, v3 = spec_project(x, np.array([0, 0, H + DV]))
    pairs.write_text(f"{u1!r},{v1!r},{u3!r},{v3!r}\n")
    s05 = float(rows(run("geometry", "triangulate", "--calib", RIG, "--pairs", pairs).stdout)[1][6])
    s10 = float(rows(run("geometry", "triangulate", "--calib", RIG, "--pairs", pairs, "--sigma-px", "1.0").stdout)[1][6])
    assert s05 > 0 and math.isclose(s10, 2 * s05, rel_tol=1e-9)


@pytest.mark.parametrize(
    "content, line",
    [("x,y,z\n1,2,3\n1,2\n", 3), ("1,2,3\n\n1,2,abc\n", 3), ("1,2,nan\n", 1), ("1,2,3\n4,5,6,7\n", 2), ("hello\n", 1)],
)
def test_malformed_rows_name_the_line(tmp_path, content, line):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    res = run("geometry", "project", "--calib", RIG, "--points", f, check=False)
    assert res.returncode != 0
    assert res.stdout == ""  # nothing half-written
    assert f"bad.csv:{line}:" in res.stderr


def test_malformed_pairs_name_the_line(tmp_path):
    f = tmp_path / "pairs.csv"
    f.write_text("u1,v1,u3,v3\n1,2,3,4\n1,2,3\n")
    res = run("geometry", "triangulate", "--calib", RIG, "--pairs", f, check=False)
    assert res.returncode != 0 and "pairs.csv:3:" in res.stderr


def test_bad_calibration_and_missing_files_are_clear_errors(tmp_path):
    bad = tmp_path / "rig.yaml"
    bad.write_text(RIG.read_text().replace("a_m: 0.030", "a_m: -0.030", 1))
    pts = tmp_path / "p.csv"
    pts.write_text("1,1,0\n")
    res = run("geometry", "project", "--calib", bad, "--points", pts, check=False)
    assert res.returncode != 0 and "cameras.omni1.mirror.a_m" in res.stderr and "line" in res.stderr
    res = run("geometry", "project", "--calib", RIG, "--points", tmp_path / "missing.csv", check=False)
    assert res.returncode != 0 and "missing.csv" in res.stderr
    res = run("geometry", "project", "--points", pts, check=False)
    assert res.returncode == 2 and "--calib" in res.stderr
    res = run("geometry", "frobnicate", check=False)
    assert res.returncode == 2 and "frobnicate" in res.stderr


def test_rectify_outputs_eq14_depth_and_flags_epipole_band(tmp_path):
    f1, f3 = np.array([DH, 0, H]), np.array([0, 0, H + DV])
    lines = []
    for az_deg in (40.0, 1.0, 179.0):  # the last two are in the 5° band
        az = math.radians(az_deg)
        x = (2 * math.cos(az), 2 * math.sin(az), H + 0.1)
        _, u1, v1 = spec_project(x, f1)
        _, u3, v3 = spec_project(x, f3)
        lines.append(f"{u1!r},{v1!r},{u3!r},{v3!r}\n")
    pairs = tmp_path / "p.csv"
    pairs.write_text("".join(lines))
    table = rows(run("geometry", "rectify", "--calib", RIG, "--pairs", pairs).stdout)
    assert table[0] == ["u2", "v2", "azimuth_rad", "elevation2_rad", "elevation3_rad", "depth_eq14_m", "valid"]
    assert table[1][6] == "1" and math.isclose(float(table[1][5]), 2.0, abs_tol=1e-6)
    assert table[2] == [""] * 6 + ["0"] and table[3] == [""] * 6 + ["0"]


def test_mirror_design_reproduces_default_mirror_and_writes_png(tmp_path):
    # The default rig's rim images at f·R/(z_rim + e) px with rim elevation atan((z_rim − e)/R).
    z_rim = A * math.sqrt(1 + (0.03 / B) ** 2)
    rho = FX * 0.03 / (z_rim + E)
    el = math.degrees(math.atan((z_rim - E) / 0.03))
    png = tmp_path / "design.png"
    out = run("mirror-design", "--rim-radius-m", "0.03", "--focal-px", "2700", "--sensor-px", "2560x1920",
              "--margin-px", repr(960 - rho), "--rim-elevation-deg", repr(el), "--plot", png).stdout
    vals = dict(line.split(": ", 1) for line in out.splitlines() if ": " in line and not line.startswith("#"))
    assert math.isclose(float(vals["a_m"]), A, rel_tol=1e-6)
    assert math.isclose(float(vals["b_m"]), B, rel_tol=1e-6)
    assert math.isclose(float(vals["c_m"]), C, rel_tol=1e-6)
    assert math.isclose(float(vals["elevation_max_deg"]), el, abs_tol=1e-6)
    assert "dP_domega_px2_per_sr" in out
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_mirror_design_rejects_impossible_input(tmp_path):
    res = run("mirror-design", "--rim-elevation-deg", "79", "--focal-px", "100", check=False)
    assert res.returncode != 0 and "impossible design" in res.stderr
    res = run("mirror-design", "--sensor-px", "12by9", check=False)
    assert res.returncode == 2 and "--sensor-px" in res.stderr
