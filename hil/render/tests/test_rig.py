"""The renderer's own rig loader: reads the default rig and names the problem in bad files."""
import math

import numpy as np
import pytest

from hil.render.rig import RigError, load_rig

from .conftest import DEFAULT_RIG


def test_default_rig_matches_spec(rig):
    # SPEC §2: a = 0.030, b = 0.020, c = 2 sqrt(a^2 + b^2), h = c, D_H = 0.12, D_V = 0.15.
    c = 2 * math.hypot(0.030, 0.020)
    assert rig.h_m == pytest.approx(c, abs=1e-12)
    cam1, cam3 = rig.cameras["omni1"], rig.cameras["omni3"]
    assert cam1.mirror.c_m == pytest.approx(c)
    np.testing.assert_allclose(cam1.viewpoint_m, [0.12, 0, c])
    np.testing.assert_allclose(cam3.viewpoint_m, [0, 0, c + 0.15])
    np.testing.assert_allclose(cam1.pinhole_m, [0.12, 0, 0], atol=1e-15)
    np.testing.assert_allclose(cam3.pinhole_m, [0, 0, 0.15], atol=1e-15)
    assert cam1.intrinsics.width_px == 2560 and cam1.intrinsics.cx_px == 1279.5
    np.testing.assert_allclose(rig.mount_translation_m, [0, 0, 0.10])
    np.testing.assert_allclose(rig.mount_rotation, np.eye(3))


def test_scaled_intrinsics_keep_pixel_centres(rig):
    k = rig.cameras["omni1"].intrinsics.scaled(640, 480)
    # Pixel centres at integers: the image centre (1279.5 of 2560) maps to 319.5 of 640.
    assert (k.cx_px, k.cy_px, k.fx_px) == (319.5, 239.5, 675.0)
    with pytest.raises(RigError, match="aspect ratio"):
        rig.cameras["omni1"].intrinsics.scaled(640, 640)


def _write(tmp_path, text):
    p = tmp_path / "rig.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("edit, message", [
    (("a_m: 0.030", "a_m: -0.030"), r"cameras\.omni1\.mirror\.a_m.*outside"),
    (("r_min_m: 0.005", "r_min_m: 0.05"), r"r_min_m.*must be below r_max_m"),
    (("skew: 0.0}", "skew: 0.0, sqew: 1}"), r"unknown key.*intrinsics\.sqew"),
    (("fx_px: 2700.0", "fx_px: .nan"), r"fx_px.*finite number"),
    (("width_px: 2560", "width_px: 2560.5"), r"width_px.*integer"),
    (("format_version: 1", "format_version: 2"), r"format_version 2 is not supported"),
    (("translation_m: [0.0, 0.0, 0.10]", "translation_m: [0.0, 0.10]"), r"translation_m.*3 numbers"),
])
def test_bad_rig_files_name_file_and_key(tmp_path, edit, message):
    text = DEFAULT_RIG.read_text()
    assert edit[0] in text
    p = _write(tmp_path, text.replace(edit[0], edit[1], 1))
    with pytest.raises(RigError, match=message) as e:
        load_rig(p)
    assert str(p) in str(e.value)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(RigError, match="cannot read rig file"):
        load_rig(tmp_path / "nope.yaml")
    with pytest.raises(RigError, match="not valid YAML"):
        load_rig(_write(tmp_path, "rig: [unclosed\n"))
    with pytest.raises(RigError, match="missing key 'rig'"):
        load_rig(_write(tmp_path, "format_version: 1\n"))
