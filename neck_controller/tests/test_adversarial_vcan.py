"""Adversarial command streams (hypothesis, adversarial_streams.py) over vcan: the REAL
neck_controller (``--backend can``, lockstep) against the REAL sim_motor (hil_rig.Rig), driven by
the scripted DDS client (hil.client), with ground truth over Modbus:

    ci/vcan-run '.venv/bin/python -m pytest -m vcan neck_controller/tests/test_adversarial_vcan.py -q'

Properties: every request is answered with the code its validity demands (NaN/Inf/out-of-range →
REJECTED_RANGE, a non-owner's motion → BUSY), neck_controller and sim_motor stay alive, the
controller never faults, and the TRUE joint angles (Modbus, sampled after every command and for
SETTLE_STEPS simulated steps after each stream) never pass their soft limits by more than the
servo's tracking tolerance plus the gears' play.
Lean for the emulated VM: EXAMPLES streams of at most MAX_COMMANDS commands, derandomized (the
same streams every run), no example database (the guest's checkout is read-only).
"""
from __future__ import annotations

import math
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hil import testing
from hil.client.client import REQUEST_KINDS, Client, joint_target, mode_name

from adversarial_streams import RANGE, SOFT, TOL, command, send_and_check
from hil_rig import WALL_LIMIT_S, Rig

pytestmark = pytest.mark.vcan

EXAMPLES = 6
MAX_COMMANDS = 12
SETTLE_STEPS = 1500  # a soft-limit target is reached in ~1 s of simulated time


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    if not testing.interface_exists("vcan0"):
        pytest.skip("vcan0 does not exist on this kernel: run this test through ci/vcan-run")
    r = Rig(tmp_path_factory.mktemp("neck_adv"))
    intruder = Client(domain_id=r.domain)
    assert intruder.wait_for_server(30.0), "the intruding client does not see the server"
    r.request("take_control")
    r.request("enable")
    r.request("home")
    r.status(mode="READY", homed=True, timeout_s=240)
    r.worst_margin_rad = [math.inf] * 3  # smallest distance to a soft limit seen (ground truth)
    yield r, intruder
    print(f"adversarial vcan: worst true distance to the soft limits (deg, negative = past) "
          f"{[round(math.degrees(m), 3) for m in r.worst_margin_rad]}")
    intruder.close()
    r.close()


def check_truth(r, until_step=None):
    """Ground truth within the soft limits (+ tolerance), both processes alive, no FAULT/ESTOP;
    with until_step, keeps checking until the plant has integrated that step."""
    wall_deadline = time.monotonic() + WALL_LIMIT_S
    while True:
        t = r.tb.truth()
        for j in range(3):
            q = t.joint_angle_rad[j]
            r.worst_margin_rad[j] = min(r.worst_margin_rad[j], SOFT[j] - abs(q))
            assert abs(q) <= SOFT[j] + TOL, f"joint {j} truly at {math.degrees(q):.3f} deg, past soft limit ±{math.degrees(SOFT[j]):.1f}"
        assert r.neck.alive(), r.neck.output
        assert r.sim.proc.poll() is None, "sim_motor died"
        s = r.client.status
        assert s is not None and mode_name(s.mode) not in ("FAULT", "ESTOP"), s and [f.text for f in s.faults]
        if until_step is None or t.step >= until_step:
            return t
        assert time.monotonic() < wall_deadline, f"lockstep stalled at step {t.step}"


@settings(max_examples=EXAMPLES, derandomize=True, database=None, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(command, min_size=1, max_size=MAX_COMMANDS))
def test_adversarial_streams_over_vcan_keep_truth_inside_soft_limits(rig, cmds):
    r, intruder = rig
    for c in cmds:
        send_and_check(r.client, intruder, c, timeout_s=15.0)
        check_truth(r)
    t = check_truth(r)
    check_truth(r, until_step=t.step + SETTLE_STEPS)
    st_now = r.status()
    assert st_now.homed and not st_now.faults, [f.text for f in st_now.faults]
    # Parameters persist across examples: back to the shipped gaze mapping and deadline.
    rep = r.client.request(REQUEST_KINDS["set_parameters"], timeout_s=15,
                           parameters=[("disparity_far_rad", 0.05), ("disparity_near_rad", 0.3), ("k_roll", 0.3), ("gaze_deadline_s", 0.5)])
    assert rep.code.name == "OK", rep.message


@pytest.mark.parametrize("signs", [(1, 1, 1), (-1, -1, -1)], ids=["upper_corner", "lower_corner"])
def test_full_range_targets_stop_at_the_soft_limits_by_ground_truth(rig, signs):
    """The random streams above rarely stay long enough on a limit for the head to get there; this
    one holds every joint at the edge of its accepted range (the soft limit lies 2° inside) until
    the head has arrived, so the clamp is checked where it matters: at the limit, by ground truth."""
    r, _ = rig
    target = tuple(s * RANGE[j] for j, s in enumerate(signs))
    rep = r.client.request(REQUEST_KINDS["joint_target"], timeout_s=15.0, joint=joint_target(position_rad=target))
    assert rep.code.name == "OK", rep.message
    t0 = check_truth(r)
    # 176° of yaw at the shipped 172°/s with its acceleration ramps: < 1.6 s; 2500 steps leave margin.
    t = check_truth(r, until_step=t0.step + 2500)
    for j, s in enumerate(signs):
        q = t.joint_angle_rad[j]
        assert s * q > SOFT[j] - math.radians(0.5), \
            f"joint {j} at {math.degrees(q):.3f} deg: did not reach its soft limit {math.degrees(s * SOFT[j]):.1f} (target {math.degrees(target[j]):.1f})"
        assert abs(q) <= SOFT[j] + TOL, f"joint {j} truly at {math.degrees(q):.3f} deg, past soft limit ±{math.degrees(SOFT[j]):.1f}"
