"""Property-based adversarial command streams (hypothesis) through the DDS client library of
hil.client against the REAL neck_controller (``--backend sim``: its in-process sim_motor plant,
real time, on this host — no CAN needed):

    .venv/bin/python -m pytest neck_controller/tests/test_adversarial.py

Streams mix in-range, out-of-range, huge, NaN and infinite joint and gaze targets, gaze-stream
bursts, STOP, parameter sets (in and out of range), and a second client fighting for control.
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
from hil.client.client import REQUEST_KINDS, Client, gaze_target, joint_target, mode_name

from neck_process import NeckProcess

RANGE = (math.radians(90), math.radians(40), math.radians(30))
SOFT = tuple(r - math.radians(2) for r in RANGE)
TOL = math.radians(0.3)  # servo tracking past a clamped target (trajectory never crosses the soft limit)

weird = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e9])
any_float = st.one_of(st.floats(-4.0, 4.0), weird)


def joint_value(j):
    return st.one_of(st.floats(-RANGE[j], RANGE[j]), st.floats(-3 * RANGE[j], 3 * RANGE[j]), weird)


command = st.one_of(
    st.tuples(st.just("joint"), st.tuples(joint_value(0), joint_value(1), joint_value(2)),
              st.one_of(st.just(0.0), st.floats(-1, 12), weird)),
    st.tuples(st.just("gaze"), st.tuples(any_float, any_float, st.one_of(st.floats(0, 1), any_float))),
    st.tuples(st.just("burst"), st.floats(-math.pi, math.pi), st.floats(-1.5, 1.5), st.integers(1, 40)),
    st.tuples(st.just("stop")),
    st.tuples(st.just("param"), st.sampled_from(["k_roll", "disparity_far_rad", "disparity_near_rad", "gaze_deadline_s"]), any_float),
    st.tuples(st.just("intruder"), st.sampled_from(["take_control", "joint_target", "gaze_target", "stop", "release_control"])),
)


def in_range(v, lo, hi):
    return math.isfinite(v) and lo <= v <= hi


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
        kind = c[0]
        if kind == "joint":
            pos, vmax = c[1], c[2]
            rep = owner.request(REQUEST_KINDS["joint_target"], timeout_s=5,
                                joint=joint_target(position_rad=pos, max_velocity_rad_s=vmax))
            valid = all(in_range(pos[j], -RANGE[j] - 1e-12, RANGE[j] + 1e-12) for j in range(3)) and in_range(vmax, 0, 10)
            assert rep.code.name == ("OK" if valid else "REJECTED_RANGE"), (c, rep.code.name, rep.message)
        elif kind == "gaze":
            az, el, disp = c[1]
            rep = owner.request(REQUEST_KINDS["gaze_target"], timeout_s=5,
                                gaze=gaze_target(azimuth_rad=az, elevation_rad=el, disparity_rad=disp))
            valid = in_range(az, -math.pi, math.pi) and in_range(el, -math.pi / 2, math.pi / 2) and in_range(disp, 0, math.pi)
            assert rep.code.name == ("OK" if valid else "REJECTED_RANGE"), (c, rep.code.name, rep.message)
        elif kind == "burst":
            for k in range(c[3]):
                owner.stream_gaze(gaze_target(azimuth_rad=c[1], elevation_rad=c[2] * (k % 2)))
            rep = None
        elif kind == "stop":
            rep = owner.request(REQUEST_KINDS["stop"], timeout_s=5)
            assert rep.code.name == "OK"
        elif kind == "param":
            rep = owner.request(REQUEST_KINDS["set_parameters"], timeout_s=5, parameters=[(c[1], c[2])])
            assert rep.code.name in ("OK", "REJECTED_RANGE"), (c, rep.code.name, rep.message)
            if not math.isfinite(c[2]):
                assert rep.code.name == "REJECTED_RANGE"
        else:
            rep = intruder.request(REQUEST_KINDS[c[1]], timeout_s=5,
                                   joint=joint_target(position_rad=(0.5, 0.3, 0.2)), gaze=gaze_target(azimuth_rad=-0.5))
            expect = {"take_control": "BUSY", "joint_target": "BUSY", "gaze_target": "BUSY", "stop": "OK",
                      "release_control": "REJECTED_STATE"}[c[1]]
            assert rep.code.name == expect, (c, rep.code.name, rep.message)
        answered += rep is not None
        check_joints(owner)
        assert proc.alive(), proc.output
    check_joints(owner, seconds=1.5)  # and while the last motion settles (a soft-limit target is reached in ~1 s)
    # Restore a sane gaze mapping for the next example (parameters persist across examples).
    owner.request(REQUEST_KINDS["set_parameters"], timeout_s=5,
                  parameters=[("disparity_far_rad", 0.05), ("disparity_near_rad", 0.3), ("k_roll", 0.3), ("gaze_deadline_s", 0.5)])
