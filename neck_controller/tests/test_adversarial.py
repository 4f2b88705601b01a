"""Property-based adversarial command streams (hypothesis) through the DDS client library of
hil.client against the REAL neck_controller (``--backend sim``: its in-process sim_motor plant,
real time, on this host — no CAN needed):

    .venv/bin/python -m pytest neck_controller/tests/test_adversarial.py

Streams (adversarial_streams.py, shared with test_adversarial_vcan.py) mix in-range, out-of-range,
huge, NaN and infinite joint and gaze targets, gaze-stream bursts, STOP, parameter sets (in and out
of range), and a second client fighting for control.
Properties: every request is answered with the code its validity demands (NaN/Inf/out-of-range →
REJECTED_RANGE, a non-owner's motion → BUSY), the controller never faults and never crashes, and
the measured joints (JointState at 100 Hz, sampled after every command and while settling) never
pass their soft limits (range − 2°) by more than the servo's tracking tolerance.
DISABLE is left out: an unpowered head falls onto its pitch stop, which is physics, not a command.
"""
from __future__ import annotations

import math
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hil import testing
from hil.client import testing as ct
from hil.client.client import REQUEST_KINDS, Client, mode_name

from adversarial_streams import SOFT, TOL, command, send_and_check
from neck_process import NeckProcess

@pytest.fixture(scope="module")
def neck(tmp_path_factory):
    try:
        testing.binary("neck_controller/neck_controller")
    except FileNotFoundError as e:
        pytest.skip(str(e))
    import yaml
    cfg = yaml.safe_load((testing.REPO / "config" / "neck_controller.yaml").read_text())
    cfg["homing"]["speed_deg_s"] = 57.0  # homing in fewer steps (the index needs a longer search at that speed)
    cfg["homing"]["yaw_search_deg"] = 20.0
    path = tmp_path_factory.mktemp("adv") / "neck.yaml"
    path.write_text(yaml.safe_dump(cfg))
    domain = ct.random_domain()
    env = ct.dds_env()
    import os
    os.environ["CYCLONEDDS_URI"] = env["CYCLONEDDS_URI"]
    proc = NeckProcess(["--config", path, "--backend", "sim", "--dds-domain", domain, "--status-every", "0"], env)
    owner, intruder = Client(domain_id=domain), Client(domain_id=domain)
    assert owner.wait_for_server(20) and intruder.wait_for_server(20)
    for k in ("take_control", "enable", "home"):
        assert owner.request(REQUEST_KINDS[k], timeout_s=5).code.name == "OK"
    assert owner.wait_until(lambda c: c.status and mode_name(c.status.mode) == "READY" and c.status.homed, 60)
    yield proc, owner, intruder
    owner.close()
    intruder.close()
    rc = proc.stop()
    assert rc == 0, proc.output


def check_joints(owner, seconds=0.0):
    deadline = time.monotonic() + seconds
    while True:
        owner.wait_until(lambda c: False, 0.02)
        js, stt = owner.joint_state, owner.status
        assert js is not None
        for j in range(3):
            q = js.joints[j].position_rad
            assert abs(q) <= SOFT[j] + TOL, f"joint {j} at {math.degrees(q):.3f} deg past soft limit ±{math.degrees(SOFT[j]):.1f}"
        assert stt is not None and mode_name(stt.mode) not in ("FAULT", "ESTOP"), [f.text for f in stt.faults]
        if time.monotonic() >= deadline:
            return


@settings(max_examples=25, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(command, min_size=1, max_size=25))
def test_adversarial_streams_never_pass_soft_limits(neck, cmds):
    proc, owner, intruder = neck
    answered = 0
    for c in cmds:
        rep = send_and_check(owner, intruder, c)
        answered += rep is not None
        check_joints(owner)
        assert proc.alive(), proc.output
    check_joints(owner, seconds=1.5)  # and while the last motion settles (a soft-limit target is reached in ~1 s)
    # Restore a sane gaze mapping for the next example (parameters persist across examples).
    owner.request(REQUEST_KINDS["set_parameters"], timeout_s=5,
                  parameters=[("disparity_far_rad", 0.05), ("disparity_near_rad", 0.3), ("k_roll", 0.3), ("gaze_deadline_s", 0.5)])
