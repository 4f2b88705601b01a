"""Repository-wide pytest fixtures (every suite: hil/, protocol/, sim_motor/, neck_controller/, vision_pc/)."""
from __future__ import annotations

import pytest

from hil import testing

# python-can transports the CAN suites are parametrized over. "socketcan" is the real kernel
# stack (vcan0, through ci/vcan-run on hosts without CAN); "virtual" is python-can's in-process bus.
CAN_TRANSPORTS = [
    pytest.param("socketcan", marks=pytest.mark.vcan, id="socketcan"),
    pytest.param("virtual", id="virtual"),
]


@pytest.fixture(params=CAN_TRANSPORTS)
def can_transport(request) -> str:
    """Name of a python-can interface with a usable channel 'vcan0' (skips with the reason if absent)."""
    if request.param == "socketcan" and not testing.interface_exists("vcan0"):
        pytest.skip("vcan0 does not exist on this kernel: run this test through ci/vcan-run")
    return request.param


@pytest.fixture
def require_vcan0():
    if not testing.interface_exists("vcan0"):
        pytest.skip("vcan0 does not exist on this kernel: run this test through ci/vcan-run")


# Hypothesis: no example database (the VM sees the repo read-only) and no per-example deadline
# (host and emulated-VM timing is noisy; speed is measured by benchmarks, not tests).
try:
    from hypothesis import settings as _hyp_settings

    _hyp_settings.register_profile("panohead", database=None, deadline=None)
    _hyp_settings.load_profile("panohead")
except ImportError:  # hypothesis is pinned in pyproject.toml; absent only outside the venv
    pass
