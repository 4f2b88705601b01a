"""Adversarial command streams shared by the host and the vcan suites (hypothesis strategies and
the expected answer of each command): in-range, out-of-range, huge, NaN and infinite joint and
gaze targets, gaze-stream bursts, STOP, parameter sets (in and out of range), and a second
client fighting for control. DISABLE is left out: an unpowered head is physics, not a command."""
from __future__ import annotations

import math

from hypothesis import strategies as st

from hil.client.client import REQUEST_KINDS, gaze_target, joint_target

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


def send_and_check(owner, intruder, c, timeout_s=5.0):
    """Sends command c; asserts the answer its validity demands; returns the reply (None for a
    stream burst, which has no reply)."""
    kind = c[0]
    if kind == "joint":
        pos, vmax = c[1], c[2]
        rep = owner.request(REQUEST_KINDS["joint_target"], timeout_s=timeout_s,
                            joint=joint_target(position_rad=pos, max_velocity_rad_s=vmax))
        valid = all(in_range(pos[j], -RANGE[j] - 1e-12, RANGE[j] + 1e-12) for j in range(3)) and in_range(vmax, 0, 10)
        assert rep.code.name == ("OK" if valid else "REJECTED_RANGE"), (c, rep.code.name, rep.message)
    elif kind == "gaze":
        az, el, disp = c[1]
        rep = owner.request(REQUEST_KINDS["gaze_target"], timeout_s=timeout_s,
                            gaze=gaze_target(azimuth_rad=az, elevation_rad=el, disparity_rad=disp))
        valid = in_range(az, -math.pi, math.pi) and in_range(el, -math.pi / 2, math.pi / 2) and in_range(disp, 0, math.pi)
        assert rep.code.name == ("OK" if valid else "REJECTED_RANGE"), (c, rep.code.name, rep.message)
    elif kind == "burst":
        for k in range(c[3]):
            owner.stream_gaze(gaze_target(azimuth_rad=c[1], elevation_rad=c[2] * (k % 2)))
        rep = None
    elif kind == "stop":
        rep = owner.request(REQUEST_KINDS["stop"], timeout_s=timeout_s)
        assert rep.code.name == "OK"
    elif kind == "param":
        rep = owner.request(REQUEST_KINDS["set_parameters"], timeout_s=timeout_s, parameters=[(c[1], c[2])])
        assert rep.code.name in ("OK", "REJECTED_RANGE"), (c, rep.code.name, rep.message)
        if not math.isfinite(c[2]):
            assert rep.code.name == "REJECTED_RANGE"
    else:
        rep = intruder.request(REQUEST_KINDS[c[1]], timeout_s=timeout_s,
                               joint=joint_target(position_rad=(0.5, 0.3, 0.2)), gaze=gaze_target(azimuth_rad=-0.5))
        expect = {"take_control": "BUSY", "joint_target": "BUSY", "gaze_target": "BUSY", "stop": "OK",
                  "release_control": "REJECTED_STATE"}[c[1]]
        assert rep.code.name == expect, (c, rep.code.name, rep.message)
    return rep
