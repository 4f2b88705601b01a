from pathlib import Path

import pytest

from hil.render.rig import load_rig

REPO = Path(__file__).resolve().parents[3]
DEFAULT_RIG = REPO / "calib" / "default_rig.yaml"


@pytest.fixture(scope="session")
def rig():
    return load_rig(DEFAULT_RIG)


@pytest.fixture(scope="session")
def core():
    """The native core, or a skip naming what to build (it is a CMake target of this repo)."""
    from hil.render import native
    try:
        return native.load()
    except native.NativeCoreMissing as e:
        pytest.skip(str(e))
