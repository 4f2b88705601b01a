"""neck_controller's DDS protocol conformance (SPEC §5, protocol/README.md), on this host (no CAN):
the real neck_controller binary with its in-process plant (``--backend sim``, real time) behind
the real DDS server, driven by the ``hil.client`` scripts of hil/scripts/conformance/.

    .venv/bin/python -m pytest neck_controller/tests/test_dds_conformance.py

The same scripts run against ``--backend can`` + sim_motor over vcan in test_hil_vcan.py.
"""
from __future__ import annotations

import time
import pytest

from hil import testing
from hil.client import testing as ct
from hil.client.client import Client, mode_name

from neck_process import NeckProcess

SCRIPTS = testing.REPO / "hil" / "scripts" / "conformance"
CONFIG = testing.REPO / "config" / "neck_controller.yaml"


@pytest.fixture
def neck():
    """A fresh neck_controller (DISABLED, not homed) on its own DDS domain."""
    try:
        testing.binary("neck_controller/neck_controller")
    except FileNotFoundError as e:
        pytest.skip(str(e))
    domain = ct.random_domain()
    env = ct.dds_env()
    proc = NeckProcess(["--config", CONFIG, "--backend", "sim", "--dds-domain", domain, "--status-every", "0"], env)
    yield domain, env, proc
    rc = proc.stop()
    assert rc == 0, f"neck_controller exited with {rc}:\n{proc.output}"


@pytest.mark.parametrize("script", sorted(p.name for p in SCRIPTS.glob("*.yaml")))
def test_conformance_script(neck, script):
    domain, env, _ = neck
    r = ct.run_client(["--domain", str(domain), "run", str(SCRIPTS / script)], env)
    assert r.returncode == 0, f"{script}:\n{r.stdout}\n{r.stderr}"
    assert "PASSED" in r.stdout


def test_joint_state_rate_and_content(neck, monkeypatch):
    """JointState at >= 100 Hz (configured 100 Hz; counted over 2 s with slack for a loaded
    host), stamped with the controller's clock, positions finite, status says DISABLED."""
    domain, env, _ = neck
    monkeypatch.setenv("CYCLONEDDS_URI", env["CYCLONEDDS_URI"])
    with Client(domain_id=domain) as c:
        assert c.wait_for_server(10.0), "neck_controller's DDS server not seen"
        seen = []

        def collect(cl):
            js = cl.joint_state
            if js is not None and (not seen or js.stamp_ns != seen[-1].stamp_ns):
                seen.append(js)
            return False

        c.wait_until(collect, 2.0)
        st = c.status
    assert st is not None and mode_name(st.mode) == "DISABLED"
    span_s = (seen[-1].stamp_ns - seen[0].stamp_ns) / 1e9
    rate_hz = (len(seen) - 1) / span_s
    print(f"joint state: {len(seen)} samples over {span_s:.2f} s = {rate_hz:.0f} Hz")
    assert rate_hz > 70, f"joint state at {rate_hz:.0f} Hz"
    stamps = [s.stamp_ns for s in seen]
    assert stamps == sorted(stamps)
    assert all(abs(j.position_rad) < 2.0 for s in seen for j in s.joints)
