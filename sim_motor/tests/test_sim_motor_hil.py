"""sim_motor over real SocketCAN (vcan0), decoded with the DBC (hil.protocol.can), with ground
truth and fault injection over Modbus TCP (hil.testbench). Run through ci/vcan-run:

    ci/vcan-run '.venv/bin/python -m pytest -m vcan sim_motor -p no:cacheprovider'

Most tests drive the lockstep clock (one plant step per SYNC), so their results do not depend on
the (emulated, slow) machine; the real-time clock is checked with tolerant rates only.

The schedule, command and timeout tests use the shipped config (1 ms period, slow frames every
100 steps, 10 ms timeout). The fault tests use the same plant with a 10 ms period (slow frames
every 10 steps, timeout 100 ms = 10 steps, stall 200 ms = 20 steps), only so that they need ten
times fewer steps in the emulated VM; what they check is stated in steps, not seconds.
"""
from __future__ import annotations

import math
import time

import can
import pytest
import yaml

from hil.protocol import can as pc
from hil.testbench import DRIVE_STATES
from hil.testbench.lockstep import LockstepController
from hil.testbench.process import DEFAULT_CONFIG, SimMotor, free_tcp_port

pytestmark = pytest.mark.vcan

YAW, A, B = 0, 1, 2
FB = [pc.DRIVE_FB_BASE + n for n in (1, 2, 3)]
STATUS = [pc.DRIVE_STATUS_BASE + n for n in (1, 2, 3)]
HB = [pc.HEARTBEAT_BASE + n for n in (1, 2, 3)]
ALL_ON = (True, True, True)
ALL_OFF = (False, False, False)
STATE = {name: i for i, name in enumerate(DRIVE_STATES)}


@pytest.fixture
def bus(require_vcan0):
    b = can.Bus(interface="socketcan", channel="vcan0", receive_own_messages=False)
    b.set_filters([{"can_id": i, "can_mask": 0x7FF} for i in (pc.ESTOP_ID, *FB, *STATUS, *HB)])
    yield b
    b.shutdown()


def _start(clock="lockstep", **kw) -> SimMotor:
    return SimMotor(clock=clock, can="vcan0", **kw).start()


@pytest.fixture
def sim(bus):
    s = _start()
    yield s
    assert s.stop() == 0, s.output
    assert "stopped after" in s.output


@pytest.fixture
def ctrl(bus, sim):
    c = LockstepController(bus)
    c.drain(0.3)  # boot-up heartbeats
    return c


@pytest.fixture
def fast_config(tmp_path):
    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())
    cfg["plant"].update(period_us=10000, substeps=200)  # same 50 µs integration sub-step
    cfg["drive"].update(command_timeout_ms=100.0, stall_time_ms=200.0)
    path = tmp_path / "sim_motor_10ms.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


@pytest.fixture
def fsim(bus, fast_config):
    s = _start(config=fast_config)
    yield s
    assert s.stop() == 0, s.output


@pytest.fixture
def fctrl(bus, fsim):
    c = LockstepController(bus)
    c.drain(0.3)
    return c


def s16(x: int) -> int:
    return x - 65536 if x & 0x8000 else x


def fb_counts(ctrl, drive, since=0):
    return [m["encoder_count"] for m in ctrl.decoded(FB[drive], since)]


def run_until_status(ctrl, drive, enable=ALL_ON, volts=(0.0, 0.0, 0.0), max_steps=110) -> dict:
    """Steps until DRIVE_STATUS of `drive` arrives; returns it decoded."""
    start = ctrl.step
    for _ in range(max_steps):
        ctrl.command(enable, volts)
        ctrl.sync()
        got = ctrl.decoded(STATUS[drive], start)
        if got:
            return got[-1]
    raise AssertionError(f"no DRIVE_STATUS from drive {drive} within {max_steps} steps")


def test_boot_heartbeats_feedback_per_sync_slow_frames_every_100_steps(sim, bus):
    ctrl = LockstepController(bus)
    ctrl.drain(0.5)
    boot = [pc.decode(ctrl.db, rx.id, rx.data)["state"] for rx in ctrl.frames if rx.id in HB]
    assert boot == [0, 0, 0], "CANopen boot-up heartbeat from each node"
    ctrl.run(105, ALL_OFF)
    ctrl.drain(0.2)
    for step in range(105):
        frames = [rx.id for rx in ctrl.frames if rx.step == step]
        for d in range(3):
            assert frames.count(FB[d]) == 1, (step, frames)
            slow = 1 if step % 100 == d + 1 else 0
            assert frames.count(STATUS[d]) == slow, (step, d, frames)
            assert frames.count(HB[d]) == slow, (step, d, frames)
    # Lockstep: without SYNC nothing steps and nothing is sent.
    tb = sim.bench()
    assert tb.step() == 105
    n = len(ctrl.frames)
    time.sleep(0.3)
    ctrl.drain()
    assert len(ctrl.frames) == n
    t = tb.truth()
    assert t.lockstep and t.step == 105 and t.time_ns == 105 * 1_000_000


def test_commands_move_the_neck_and_truth_matches_the_bus(sim, ctrl):
    tb = sim.bench()
    ctrl.run(150, ALL_ON, (6.0, 3.0, 3.0))
    t = tb.truth()
    yaw_counts = fb_counts(ctrl, YAW)
    assert s16(yaw_counts[-1] - yaw_counts[0]) > 1000
    assert t.joint_angle_rad[0] > 0.02, "positive voltage turns yaw positive"
    assert t.joint_angle_rad[1] > 0.02, "equal A/B voltages raise pitch"
    assert abs(t.joint_angle_rad[2]) < 0.005, "... without roll"
    # The yaw motor turned several revolutions before its DRIVE_STATUS at step 101: the index is
    # latched, at most one revolution (2000 counts) behind the count of the same step.
    status = ctrl.decoded(STATUS[YAW])
    assert status and status[-1]["index_valid"] == 1
    assert 0 <= s16(yaw_counts[101] - status[-1]["index_latch"]) <= 2000
    for d in range(3):
        assert t.motors[d].drive_state == "enabled"
        assert t.motors[d].reported_counter == fb_counts(ctrl, d)[-1]
        assert t.motors[d].encoder_count & 0xFFFF == fb_counts(ctrl, d)[-1], "bus count = true count"
    # Differential: opposite A/B voltages roll the head.
    ctrl.run(100, ALL_ON, (0.0, 3.0, -3.0))
    assert tb.truth().joint_angle_rad[2] > 0.02
    # Disable: drives report disabled and carry no current.
    ctrl.run(5, ALL_OFF, (6.0, 3.0, 3.0))
    t = tb.truth()
    assert all(m.drive_state == "disabled" and m.current_a == 0.0 for m in t.motors)
    assert all(m["state"] == STATE["disabled"] for m in ctrl.decoded(FB[YAW], ctrl.step - 1))


def test_drive_config_current_limit_and_duty_mode(fsim, fctrl):
    tb = fsim.bench()
    tb.inject("yaw", stall=True)
    fctrl.config(YAW, mode=0, current_limit_a=1.0)
    fctrl.run(30, ALL_ON, (24.0, 0.0, 0.0))
    assert tb.motor("yaw").current_a == pytest.approx(1.0, abs=0.005)
    status = run_until_status(fctrl, YAW, ALL_ON, (24.0, 0.0, 0.0))
    assert status["current"] == pytest.approx(1.0, abs=0.005)
    # Duty mode: the output follows the (sagging) supply; voltage mode compensates it.
    fctrl.config(YAW, mode=1, current_limit_a=12.0)
    tb.inject(supply_sag_v=4.0)
    fctrl.run(5, ALL_ON, (12.0, 0.0, 0.0))
    assert tb.motor("yaw").applied_v == pytest.approx(12.0 / 24.0 * 20.0, abs=0.02)
    fctrl.config(YAW, mode=0, current_limit_a=12.0)
    fctrl.run(5, ALL_ON, (12.0, 0.0, 0.0))
    assert tb.motor("yaw").applied_v == pytest.approx(12.0, abs=0.02)


def test_command_timeout_turns_drive_off_after_10_steps(sim, ctrl):
    tb = sim.bench()
    ctrl.run(20, ALL_ON, (6.0, 2.0, 2.0))
    since = ctrl.step
    for _ in range(12):
        ctrl.sync()  # SYNC without DRIVE_CMD
    states = [m["state"] for m in ctrl.decoded(FB[YAW], since)]
    assert states[:9] == [STATE["enabled"]] * 9
    assert states[9:] == [STATE["fault"]] * 3, states
    t = tb.truth()
    assert all(m.drive_state == "fault" and m.current_a == 0.0 for m in t.motors)
    assert t.motors[YAW].timeouts == 1
    status = run_until_status(ctrl, YAW, ALL_ON, (0.0, 0.0, 0.0))
    assert status["faults"] & pc.Fault.COMMAND_TIMEOUT
    ctrl.command(ALL_ON, (1.0, 0.0, 0.0), clear_fault=True)
    ctrl.sync()
    assert ctrl.decoded(FB[YAW], ctrl.step - 1)[-1]["state"] == STATE["enabled"]


def test_stale_and_corrupt_commands_are_counted_ignored_and_reported(fsim, fctrl):
    tb = fsim.bench()
    fctrl.run(5, ALL_ON, (2.0, 0.0, 0.0))
    fctrl.send(pc.DRIVE_CMD_ID, fctrl.last_cmd)  # same counter twice: stale
    fctrl.send(pc.DRIVE_CMD_ID, fctrl.last_cmd)
    bad = bytearray(fctrl.last_cmd)
    bad[4] ^= 0x01
    fctrl.send(pc.DRIVE_CMD_ID, bytes(bad))
    fctrl.send(pc.DRIVE_CMD_ID, b"\x00\x01")  # wrong length
    status = run_until_status(fctrl, YAW, ALL_ON, (2.0, 0.0, 0.0))
    assert status["faults"] & pc.Fault.STALE_COMMAND
    assert status["faults"] & pc.Fault.COMMAND_CRC
    assert not status["faults"] & pc.Fault.COMMAND_TIMEOUT
    for m in tb.truth().motors:
        assert (m.stale_commands, m.crc_errors) == (2, 2)
        assert m.drive_state == "enabled"


def test_injected_frame_faults_drop_corrupt_repeat_delay(fsim, fctrl):
    tb = fsim.bench()
    tb.inject("yaw", drop_permille=1000)
    tb.inject("mota", corrupt_permille=1000)
    tb.inject("motb", repeat_permille=1000)
    since = fctrl.step
    fctrl.run(30, ALL_OFF, expect=(A, B))
    fctrl.drain(0.1)  # the last duplicate may trail its step
    assert fctrl.count(FB[YAW], since) == 0
    assert fctrl.count(FB[A], since) == 30 and fctrl.decoded(FB[A], since) == [], "every A frame fails its CRC"
    assert fctrl.count(FB[B], since) == 60
    chk = pc.E2eChecker()
    for rx in fctrl.frames:
        if rx.id == FB[B] and rx.step >= since:
            chk.check(rx.id, rx.data)
    assert chk.repeated == 30
    tb.clear()
    tb.inject("yaw", delay_permille=1000, delay_steps=5)
    since = fctrl.step
    fctrl.run(20, ALL_OFF, expect=(A, B))
    fctrl.drain(0.1)
    per_step = [sum(1 for rx in fctrl.frames if rx.id == FB[YAW] and rx.step == s) for s in range(since, since + 20)]
    assert tb.truth().tx_errors == 0, "no frame lost to a full queue"
    assert per_step == [0] * 5 + [1] * 15, per_step


def test_injected_silent_node_is_bus_off_and_times_out(fsim, fctrl):
    tb = fsim.bench()
    fctrl.run(5, ALL_ON, (0.0, 0.0, 1.0))
    tb.inject("motb", silent=True)
    since = fctrl.step
    fctrl.run(25, ALL_ON, (0.0, 0.0, 1.0), expect=(YAW, A))
    assert sum(fctrl.count(i, since) for i in (FB[B], STATUS[B], HB[B])) == 0
    t = tb.truth()
    assert t.motors[B].drive_state == "fault", "a bus-off node hears no commands either"
    assert t.motors[YAW].drive_state == "enabled"
    tb.inject("motb", silent=False)
    fctrl.command(ALL_ON, (0.0, 0.0, 0.0), clear_fault=True)
    fctrl.sync()
    assert fctrl.decoded(FB[B], fctrl.step - 1)[-1]["state"] == STATE["enabled"]


def test_injected_encoder_faults_stall_break_jump_glitch(fsim, fctrl):
    tb = fsim.bench()
    tb.inject("yaw", stall=True)
    tb.inject("mota", encoder_break="reported")
    tb.inject("motb", encoder_break="silent")
    since = fctrl.step
    fctrl.run(25, ALL_ON, (12.0, 4.0, 4.0))
    yaw = fb_counts(fctrl, YAW, since)
    assert len(set(yaw)) == 1, "jammed rotor: the counter stands"
    a, b = fb_counts(fctrl, A, since), fb_counts(fctrl, B, since)
    assert len(set(a)) == 1 and len(set(b)) == 1, "broken encoders: frozen counters"
    t = tb.truth()
    assert abs(t.motors[A].speed_rad_s) > 10 and abs(t.motors[B].speed_rad_s) > 10, "while the motors turn"
    assert t.motors[YAW].faults & pc.Fault.STALL
    status = run_until_status(fctrl, YAW, ALL_ON, (12.0, 4.0, 4.0))
    assert status["faults"] & pc.Fault.STALL
    assert run_until_status(fctrl, A, ALL_ON, (12.0, 4.0, 4.0))["faults"] & pc.Fault.ENCODER
    assert not run_until_status(fctrl, B, ALL_ON, (12.0, 4.0, 4.0))["faults"] & pc.Fault.ENCODER
    tb.clear()
    # Count jump and glitches on yaw (drives off: yaw has no gravity, so it stands still).
    fctrl.run(3, ALL_OFF)
    base = tb.motor("yaw").encoder_count
    tb.inject("yaw", count_jump=-700)
    since = fctrl.step
    fctrl.run(3, ALL_OFF)
    assert [s16(c - (base & 0xFFFF)) for c in fb_counts(fctrl, YAW, since)] == [-700] * 3
    assert tb.motor("yaw").encoder_count == base - 700
    assert tb.injection("yaw")["count_jump"] == 0, "one-shot"
    tb.inject("yaw", glitch_permille=500, glitch_counts=40)
    since = fctrl.step
    fctrl.run(60, ALL_OFF)
    offsets = [s16(c - (base & 0xFFFF)) for c in fb_counts(fctrl, YAW, since)]
    assert set(offsets) == {-700, -660}
    assert 10 < offsets.count(-660) < 50


def test_injected_supply_sag_and_estop_line(fsim, fctrl):
    tb = fsim.bench()
    fctrl.run(5, ALL_ON, (3.0, 3.0, 3.0))
    tb.inject(estop_line=True)
    since = fctrl.step
    fctrl.run(15, ALL_ON, (3.0, 3.0, 3.0))
    estops = fctrl.decoded(pc.ESTOP_ID, since)
    assert len(estops) == 2, "at once, then every 100 ms (10 steps here) while active"
    assert all(e["active"] == 1 and e["source"] == 4 for e in estops)
    assert fctrl.decoded(FB[A], fctrl.step - 1)[-1]["state"] == STATE["estop"]
    assert tb.truth().estop_active and all(m.current_a == 0.0 for m in tb.truth().motors)
    tb.inject(estop_line=False)
    since = fctrl.step
    fctrl.run(2, ALL_ON, (3.0, 3.0, 3.0))
    assert [e["active"] for e in fctrl.decoded(pc.ESTOP_ID, since)] == [0]
    assert fctrl.decoded(FB[A], fctrl.step - 1)[-1]["state"] == STATE["disabled"], "re-arm needs enable low once"
    fctrl.run(1, ALL_OFF)
    fctrl.run(1, ALL_ON, (3.0, 3.0, 3.0))
    assert fctrl.decoded(FB[A], fctrl.step - 1)[-1]["state"] == STATE["enabled"]
    tb.inject(supply_sag_v=8.0)  # 16 V, below the 18 V undervoltage trip
    status = run_until_status(fctrl, YAW, ALL_ON, (3.0, 3.0, 3.0))
    assert status["faults"] & pc.Fault.UNDERVOLTAGE
    assert status["supply_voltage"] == pytest.approx(16.0, abs=0.2)
    assert fctrl.decoded(FB[YAW], fctrl.step - 1)[-1]["state"] == STATE["fault"]


def _scripted_run(bus) -> list[tuple[int, int, bytes]]:
    with SimMotor(clock="lockstep", can="vcan0") as s:
        tb = s.bench()
        tb.inject("yaw", glitch_permille=30, glitch_counts=5)
        tb.inject("motb", drop_permille=20)
        ctrl = LockstepController(bus)
        ctrl.drain(0.3)
        ctrl.frames.clear()
        for k in range(100):
            t = k * 1e-3
            ctrl.command(ALL_ON, (round(6 * math.sin(7 * t), 2), round(4 * math.cos(5 * t), 2), -2.0))
            ctrl.sync(expect=(YAW, A))
        ctrl.drain(0.2)
        assert s.stop() == 0
    return [(rx.step, rx.id, rx.data) for rx in ctrl.frames]


def test_lockstep_same_commands_give_bit_identical_feedback(bus):
    first, second = _scripted_run(bus), _scripted_run(bus)
    assert len(first) > 250
    assert first == second


def test_realtime_clock_one_feedback_per_step_and_timeout(bus):
    """Real time in an emulated VM: only tolerant checks (SPEC §7 leaves exact timing to lockstep)."""
    with SimMotor(clock="realtime", can="vcan0") as s:
        tb = s.bench()
        ctrl = LockstepController(bus)
        t0, truth0 = time.monotonic(), tb.truth()
        while time.monotonic() - t0 < 1.0:  # command at up to ~1 kHz (the VM may manage less)
            ctrl.command(ALL_ON, (3.0, 0.0, 0.0))
            ctrl.drain(max_frames=10)
            time.sleep(0.0005)
        truth1, t1 = tb.truth(), time.monotonic()
        ctrl.drain(max_frames=10000)
        steps = truth1.step - truth0.step
        assert 0 < steps <= 1.1 * (t1 - t0) * 1000 + 10, "never faster than the 1 ms period"
        # One DRIVE_FB per step, plus DRIVE_STATUS and HEARTBEAT every 100 steps (sim's own count).
        sent = (truth1.motors[YAW].frames_sent - truth0.motors[YAW].frames_sent) & 0xFFFF
        assert abs(sent - steps * 1.02) <= 4, (sent, steps)
        fb = ctrl.decoded(FB[YAW], since=-1)  # no SYNC in real time: frames carry step -1
        assert fb and any(m["state"] == STATE["enabled"] for m in fb), "commands enabled the drive"
        # Stop commanding: the drive switches itself off (10 ms; generous wait for the VM).
        tb.wait_for(lambda t: t.motors[YAW].drive_state == "fault", timeout_s=3.0)
        truth = tb.truth()
        assert truth.motors[YAW].current_a == 0.0 and truth.motors[YAW].timeouts >= 1
        print(f"realtime: {steps} steps in {t1 - t0:.2f} s, {truth.overruns} overruns, "
              f"max wake latency {truth.max_wake_latency_us:.0f} us, {len(fb)} yaw DRIVE_FB received")


def test_modbus_port_in_use_exits_2(bus):
    port = free_tcp_port()
    with SimMotor(clock="lockstep", can="vcan0", modbus_port=port):
        second = SimMotor(clock="lockstep", can="vcan0", modbus_port=port)
        with pytest.raises(Exception) as err:
            second.start()
        assert "cannot listen" in str(err.value) and str(port) in str(err.value)
        assert second.proc is None or second.proc.returncode == 2
