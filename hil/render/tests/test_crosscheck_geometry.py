"""Cross-check with vision_pc's closed-form model (issue #6): the numeric inverse of this tracer
and `vision_pc geometry project` must agree to 0.05 px over the mirror disc of both cameras."""
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from hil.render import optics

from .conftest import DEFAULT_RIG, REPO

TOL_PX = 0.05


def _vision_pc() -> Path:
    build = Path(os.environ.get("PANOHEAD_BUILD_DIR", REPO / "build" / "release"))
    exe = build / "vision_pc" / "vision_pc"
    if not exe.exists():
        pytest.skip(f"{exe} is not built (cmake --build {build} --target vision_pc)")
    return exe


def _points(rig, n, seed):
    """Points 0.5-6 m out along rays traced from random pixels over each camera's mirror disc."""
    rng = np.random.default_rng(seed)
    out = []
    for cam in rig.cameras.values():
        k = cam.intrinsics
        r = 900 * np.sqrt(rng.uniform(0, 1, n))
        a = rng.uniform(-np.pi, np.pi, n)
        tr = optics.trace_pixels(cam, k.cx_px + r * np.cos(a), k.cy_px + r * np.sin(a))
        ok = tr.kind == optics.KIND_MIRROR
        s = rng.uniform(0.5, 6.0, ok.sum())
        out.append(tr.mirror_m[ok] + s[:, None] * tr.dir_out[ok])
    return np.concatenate(out)


def test_numeric_inverse_matches_closed_form_cli(rig, tmp_path):
    exe = _vision_pc()
    X = _points(rig, 1500, seed=21)
    pts = tmp_path / "points.csv"
    np.savetxt(pts, X, delimiter=",", header="x,y,z", comments="", fmt="%.17g")
    r = subprocess.run([str(exe), "geometry", "project", "--calib", str(DEFAULT_RIG), "--points", str(pts)],
                       capture_output=True, text=True, timeout=120)
    if r.returncode == 2 and "not implemented" in r.stderr:
        pytest.skip(f"vision_pc geometry project is not implemented yet (#6): {r.stderr.strip()}")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0] == "u1,v1,u3,v3,valid" and len(lines) == len(X) + 1
    rows = [line.split(",") for line in lines[1:]]
    valid_cli = np.array([row[4] == "1" for row in rows])
    uv = np.array([[float(x) if x else np.nan for x in row[:4]] for row in rows])
    p1 = optics.project_numeric(rig.cameras["omni1"], X)
    p3 = optics.project_numeric(rig.cameras["omni3"], X)
    both = p1.valid & p3.valid
    # Validity may differ only at the rims (r_min / r_max within a small fraction of a pixel).
    assert (both == valid_cli).mean() > 0.99
    sel = both & valid_cli
    assert sel.sum() > 300
    e1 = np.hypot(uv[sel, 0] - p1.u_px[sel], uv[sel, 1] - p1.v_px[sel])
    e3 = np.hypot(uv[sel, 2] - p3.u_px[sel], uv[sel, 3] - p3.v_px[sel])
    print(f"cross-check over {sel.sum()} points: max |d| cam1 {e1.max():.2e} px, cam3 {e3.max():.2e} px")
    assert e1.max() < TOL_PX and e3.max() < TOL_PX, (e1.max(), e3.max())
