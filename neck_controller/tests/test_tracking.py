"""Sinusoidal and gaze tracking errors of the REAL neck_controller (``--backend sim``, real time,
1 kHz, on this host): the owner streams gaze targets at 50 Hz on a sine in azimuth and elevation;
the error is the measured joint (JointState, stamped on CLOCK_MONOTONIC like time.monotonic_ns)
minus the commanded sine at the same instant. Reported (printed); held to an implied lag under 100 ms:
the jerk-limited trajectory (triple pole, 3/ω = 75 ms) deliberately lags a 50 Hz staircase of targets.

    .venv/bin/python -m pytest neck_controller/tests/test_tracking.py -s
"""
from __future__ import annotations

import math
import os
import time

import pytest
import yaml

from hil import testing
from hil.client import testing as ct
from hil.client.client import REQUEST_KINDS, Client, gaze_target, mode_name

from neck_process import NeckProcess


@pytest.fixture
def neck(tmp_path):
    try:
        testing.binary("neck_controller/neck_controller")
    except FileNotFoundError as e:
        pytest.skip(str(e))
    cfg = yaml.safe_load((testing.REPO / "config" / "neck_controller.yaml").read_text())
    cfg["homing"]["speed_deg_s"] = 57.0
    cfg["homing"]["yaw_search_deg"] = 20.0
    path = tmp_path / "neck.yaml"
    path.write_text(yaml.safe_dump(cfg))
    domain = ct.random_domain()
    env = ct.dds_env()
    os.environ["CYCLONEDDS_URI"] = env["CYCLONEDDS_URI"]
    proc = NeckProcess(["--config", path, "--backend", "sim", "--dds-domain", domain, "--status-every", "0"], env)
    c = Client(domain_id=domain)
    assert c.wait_for_server(20)
    for k in ("take_control", "enable", "home"):
        assert c.request(REQUEST_KINDS[k], timeout_s=5).code.name == "OK"
    assert c.wait_until(lambda cl: cl.status and mode_name(cl.status.mode) == "READY" and cl.status.homed, 60)
    yield c
    c.close()
    assert proc.stop() == 0, proc.output


@pytest.mark.parametrize("freq_hz,amp_rad", [(0.25, 0.4), (0.5, 0.3), (1.0, 0.2)])
def test_gaze_sine_tracking_error(neck, freq_hz, amp_rad):
    c = neck
    err_yaw, err_pitch = [], []
    t0 = time.monotonic_ns()
    last = None
    while True:
        now = time.monotonic_ns()
        t = (now - t0) / 1e9
        if t > 4.0:
            break
        c.stream_gaze(gaze_target(azimuth_rad=amp_rad * math.sin(2 * math.pi * freq_hz * t),
                                  elevation_rad=0.5 * amp_rad * math.sin(2 * math.pi * freq_hz * t)))
        c.wait_until(lambda cl: False, 0.02)
        js = c.joint_state
        if js is not None and js.stamp_ns != last and (js.stamp_ns - t0) / 1e9 > 1.0:  # after the start transient
            last = js.stamp_ns
            ts = (js.stamp_ns - t0) / 1e9
            err_yaw.append(js.joints[0].position_rad - amp_rad * math.sin(2 * math.pi * freq_hz * ts))
            err_pitch.append(js.joints[1].position_rad - 0.5 * amp_rad * math.sin(2 * math.pi * freq_hz * ts))
    rms = lambda e: math.sqrt(sum(x * x for x in e) / len(e))  # noqa: E731
    print(f"gaze sine {freq_hz} Hz, yaw amp {math.degrees(amp_rad):.1f} deg: yaw rms {math.degrees(rms(err_yaw)):.3f} deg "
          f"max {math.degrees(max(map(abs, err_yaw))):.3f} deg; pitch rms {math.degrees(rms(err_pitch)):.3f} deg "
          f"max {math.degrees(max(map(abs, err_pitch))):.3f} deg ({len(err_yaw)} samples)")
    assert len(err_yaw) > 50
    # A pure lag tau gives rms ≈ A·2πf·tau/√2; the trajectory's triple pole (3/ω = 75 ms at
    # ω = 40 rad/s) plus the 20 ms stream period dominate: hold the implied lag under 100 ms.
    lag_s = rms(err_yaw) * math.sqrt(2) / (amp_rad * 2 * math.pi * freq_hz)
    print(f"  implied yaw lag {lag_s * 1000:.0f} ms")
    assert lag_s < 0.1
    assert rms(err_pitch) * math.sqrt(2) / (0.5 * amp_rad * 2 * math.pi * freq_hz) < 0.1
    assert mode_name(c.status.mode) == "TRACKING"
