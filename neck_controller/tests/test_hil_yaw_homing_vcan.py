"""Yaw homing from far off zero over vcan (issue #5): the encoder index repeats every 6 deg of yaw
(60:1), so before the half-range home flag a head powered up at +40 deg homed to a zero off by a
multiple of 6 deg. Its own rig (sim_motor starts at yaw +40 deg); ground truth over Modbus."""
from __future__ import annotations

import math
import time

import pytest

from hil import testing

from hil_rig import WALL_LIMIT_S, Rig

pytestmark = pytest.mark.vcan

START_YAW_DEG = 40.0
YAW_RAD_PER_COUNT = 2 * math.pi / (2000 * 60.0)  # 2000 counts per motor revolution, 60:1


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    if not testing.interface_exists("vcan0"):
        pytest.skip("vcan0 does not exist on this kernel: run this test through ci/vcan-run")
    r = Rig(tmp_path_factory.mktemp("neck_hil_yaw40"), initial_yaw_deg=START_YAW_DEG)
    yield r
    r.close()


def test_home_from_yaw_40deg_reports_the_true_yaw(rig):
    assert abs(math.degrees(rig.tb.truth().joint_angle_rad[0]) - START_YAW_DEG) < 0.5
    rig.request("take_control")
    rig.request("enable")
    s0 = rig.sim_step()
    rig.request("home")
    rig.status(mode="HOMING", homed=False)
    rig.status(mode="READY", homed=True, timeout_s=400)
    # The encoder is on the motor: the zero it defines is the motor angle over the ratio (the joint
    # differs from it by up to half the 0.3 deg gear play). Read while the yaw count stands still,
    # since truth and joint state are sampled at different steps.
    wall_deadline = time.monotonic() + WALL_LIMIT_S
    while True:
        t0 = rig.tb.truth()
        js = rig.joint_state()
        t1 = rig.tb.truth()
        if t0.motors[0].encoder_count == t1.motors[0].encoder_count and js.stamp_ns // 1_000_000 >= t0.step - 1:
            break
        assert time.monotonic() < wall_deadline, "yaw encoder count never stood still"
    true_yaw_rad = t1.motors[0].angle_rad / 60.0
    error_counts = (js.joints[0].position_rad - true_yaw_rad) / YAW_RAD_PER_COUNT
    print(f"yaw homing from {START_YAW_DEG:.0f} deg: {t1.step - s0} steps to READY; reported yaw "
          f"{math.degrees(js.joints[0].position_rad):.4f} deg, true (motor/ratio) {math.degrees(true_yaw_rad):.4f} deg, "
          f"joint {math.degrees(t1.joint_angle_rad[0]):.4f} deg; error {error_counts:.2f} counts")
    assert abs(error_counts) <= 2.0
    assert abs(t1.joint_angle_rad[0]) < math.radians(0.5), "yaw not at its true zero after homing"
