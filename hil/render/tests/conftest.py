from pathlib import Path

import pytest

from hil.render.rig import load_rig

REPO = Path(__file__).resolve().parents[3]
DEFAULT_RIG = REPO / "calib" / "default_rig.yaml"


@pytest.fixture(scope="session")
def rig():
    return load_rig(DEFAULT_RIG)
