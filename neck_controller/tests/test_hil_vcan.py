"""HIL over vcan: the REAL neck_controller (``--backend can``, lockstep) against the REAL sim_motor
(lockstep), ground truth and fault injection over Modbus (hil.testbench), requests and joint state
over DDS (hil.client), reaction timing in steps read off the wire (candump of vcan0).

    ci/vcan-run '.venv/bin/python -m pytest -m vcan neck_controller -q'

Lockstep: neck_controller sends DRIVE_CMD(n) + SYNC(n), sim_motor integrates one 1 ms step and
answers DRIVE_FB(n); so every number here is in steps (= ms of simulated time) whatever the speed
of the (emulated, ~20-50 steps/s) VM. One rig serves the whole module, in the order written: homing,
step responses, then the faults (those that lose the position come last). Sine/gaze tracking is
measured in real time on the host (test_tracking.py): a Python stream cannot be paced per step.
Homing uses 57 deg/s search speed and 20 deg yaw search travel (config/neck_controller.yaml: 17.2, 9.2)
only to need fewer steps.

Start-up is step-exact: the rig's plant has spring-applied holding brakes on motors A and B
(sim_motor ``pitch_roll_motor.brake_holding_mnm``, engaged while a drive is unpowered), so the
DISABLED head stays where it is however many lockstep steps DDS start-up takes in wall time. (Without
them the unpowered head sank under gravity for that many steps and, on a fast VM, reached its pitch
stop just after ENABLE: FAULT "drive A: stop contact closed".) The unbraked case — a head powered up
resting on its stop — is reproduced step-exactly with the bench's brake release lever
(test_homing_from_resting_on_pitch_stop).
"""
from __future__ import annotations

import math
import subprocess
import threading
import time

import can
import pytest

from hil import testing
from hil.client.client import REQUEST_KINDS, Client, gaze_target, joint_target, mode_name
from hil.protocol import can as pc

from hil_rig import WALL_LIMIT_S, Rig

pytestmark = pytest.mark.vcan

JOINTS = ("yaw", "pitch", "roll")
CPR = 2000
RATIO = (60.0, 138.0, 138.0)
COUNTS_PER_RAD = [CPR * n / (2 * math.pi) for n in RATIO]  # joint rad -> motor counts (pitch/roll via the differential: per motor)
FB_IDS = [pc.DRIVE_FB_BASE + n for n in (1, 2, 3)]


@pytest.fixture(scope="module")
def rig(require_vcan0_module, tmp_path_factory):
    r = Rig(tmp_path_factory.mktemp("neck_hil"))
    yield r
    r.close()


@pytest.fixture(scope="module")
def require_vcan0_module():
    if not testing.interface_exists("vcan0"):
        pytest.skip("vcan0 does not exist on this kernel: run this test through ci/vcan-run")


# ------------------------------------------------------------------ wire log (candump) in steps
class Wire:
    """candump -L of vcan0 while a block runs; steps() splits it at the SYNC frames."""

    def __init__(self, rig):
        self.db = rig.db
        self.step0 = rig.sim_step()  # SYNC carries the step modulo 2^16: unwrapped near this one
        # Line-buffered, and drained by a thread all along: a pipe left unread fills (64 KB, ~300
        # steps of traffic), candump then blocks, its socket overflows and the log loses frames.
        self.proc = subprocess.Popen(["stdbuf", "-oL", "candump", "-L", "vcan0"], stdout=subprocess.PIPE, text=True)
        self._lines: list[str] = []
        self._listening = threading.Event()
        self._reader = threading.Thread(target=self._drain, daemon=True)
        self._reader.start()
        # Listening once it prints its first frame (the lockstep bus is never quiet): a fixed
        # sleep was not always enough for candump to start in the emulated VM.
        assert self._listening.wait(60.0), "candump printed nothing within 60 s"

    def _drain(self):
        for line in self.proc.stdout:
            self._lines.append(line)
            self._listening.set()

    def stop(self):
        time.sleep(0.3)
        self.proc.terminate()
        self.proc.wait(timeout=10)
        self._reader.join(10)
        self.frames = []
        for line in self._lines:
            parts = line.split()
            if len(parts) == 3 and "#" in parts[2]:
                fid, data = parts[2].split("#")
                self.frames.append((int(fid, 16), bytes.fromhex(data)))
        return self

    def steps(self):
        """[{step, enable (CMD before SYNC(step)), fb (node ids answering SYNC(step)), estop_before,
        frames (every drive frame after SYNC(step), before the next SYNC: (id, data))}].
        The controller computes the DRIVE_CMD before SYNC(step + 1) from the frames of step, so
        a reaction to a frame of step T shows first in the record of step T + 1."""
        out, cmd, cur, estops, step = [], None, None, 0, self.step0
        for fid, data in self.frames:
            if fid == pc.DRIVE_CMD_ID:
                cmd = pc.decode(self.db, fid, data, check_crc=False)
            elif fid == pc.SYNC_ID:
                step += ((data[0] | data[1] << 8) - step + 32768) % 65536 - 32768
                cur = {"step": step, "fb": set(), "estop_before": estops, "frames": [],
                       "enable": None if cmd is None else (cmd["enable_yaw"], cmd["enable_a"], cmd["enable_b"])}
                out.append(cur)
            elif fid == pc.ESTOP_ID:
                estops += 1
            elif cur is not None:
                if fid in FB_IDS:
                    cur["fb"].add(FB_IDS.index(fid))
                cur["frames"].append((fid, data))
        return out


def _decoded(db, fid, data):
    """The frame's signals, or None when its E2E CRC (or length) is bad."""
    try:
        return pc.decode(db, fid, data)
    except pc.ProtocolError:
        return None


def e2e_trigger(db, steps, drive, budget_frames=10.0, leak_per_cycle=0.01, timeout_cycles=3):
    """Replays the controller's per-drive watchdogs (config/neck_controller.yaml: e2e_budget_frames,
    e2e_leak_per_s x period, feedback_timeout_periods) on the wire log: a DRIVE_FB or DRIVE_STATUS
    with a bad CRC, a repeated (stale) counter, or a counter gap (lost frames) feeds the leaky
    bucket; a step without a valid DRIVE_FB counts as missing. Returns (step, 'no feedback' |
    'corrupt/stale/lost') of the first step that trips one, or (None, None)."""
    fb_id, st_id = pc.DRIVE_FB_BASE + drive + 1, pc.DRIVE_STATUS_BASE + drive + 1
    level, missed, last = 0.0, 0, {fb_id: None, st_id: None}
    for s in steps:
        if s["enable"] is None:
            continue
        bad, valid_fb = 0, False
        for fid, data in s["frames"]:
            if fid not in last:
                continue
            sig = _decoded(db, fid, data)
            if sig is None:
                bad += 1
                continue
            c, prev = sig["counter"], last[fid]
            if prev is not None and c == prev:
                bad += 1
                continue
            if fid == fb_id and prev is not None:
                bad += (c - prev - 1) % 16
            last[fid] = c
            valid_fb |= fid == fb_id
        missed = 0 if valid_fb else missed + 1
        level = max(0.0, level + bad - leak_per_cycle)
        if missed >= timeout_cycles:
            return s["step"], "no feedback"
        if level > budget_frames:
            return s["step"], "corrupt/stale/lost"
    return None, None


def reaction(steps, trigger_step):
    """Steps from the trigger to the first DRIVE_CMD with every output off (1 = the very next command)."""
    off = first(steps, outputs_off, after=trigger_step)
    return None if off is None else off - trigger_step


def fault_step(st, text_part):
    """Controller step of the first status fault whose text contains text_part (since_ns: lockstep ms)."""
    f = next((f for f in st.faults if text_part in f.text), None)
    return None if f is None else f.since_ns // 1_000_000


def first(steps, pred, after=None):
    for s in steps:
        if (after is None or s["step"] > after) and pred(s):
            return s["step"]
    return None


def outputs_off(s):
    return s["enable"] == (0, 0, 0)


# ------------------------------------------------------------------------------------- tests
def test_homing_then_ready(rig):
    rig.request("take_control")
    before = rig.tb.truth()
    # However long DDS start-up took (in steps, printed), the unpowered head stayed put: its brakes
    # hold it within the gears' play (0.1 deg total backlash) and no stop contact is near.
    print(f"start-up: ENABLE after {before.step} lockstep steps (wall-time dependent); pitch "
          f"{math.degrees(before.joint_angle_rad[1]):.4f} deg, roll {math.degrees(before.joint_angle_rad[2]):.4f} deg")
    assert before.motors[1].brake_engaged and before.motors[2].brake_engaged
    assert not before.motors[0].brake_engaged, "no brake on yaw"
    assert abs(before.joint_angle_rad[1]) < math.radians(0.1) and abs(before.joint_angle_rad[2]) < math.radians(0.1)
    assert not any(before.contacts.values())
    rig.request("enable")
    # Powered drives release their brakes (power-off brakes).
    rig.tb.wait_for(lambda t: not t.motors[1].brake_engaged and not t.motors[2].brake_engaged, timeout_s=60)
    s0 = rig.sim_step()
    rig.request("home")
    rig.status(mode="READY", homed=True, timeout_s=240)
    t = rig.tb.truth()
    print(f"homing: {t.step - s0} steps; truth joints {[round(math.degrees(a), 3) for a in t.joint_angle_rad]} deg")
    for j in range(3):
        assert abs(t.joint_angle_rad[j]) < math.radians(0.5), f"{JOINTS[j]} not at zero after homing"


def _count_offsets(rig):
    """(truth, true minus controller encoder count per motor), read while the counts stand still:
    truth and joint state are sampled at different steps, so a moving count would differ by the
    motion in between, not by lost counts."""
    wall_deadline = time.monotonic() + WALL_LIMIT_S
    while True:
        t0 = rig.tb.truth()
        js = rig.joint_state()
        t1 = rig.tb.truth()
        if all(t0.motors[m].encoder_count == t1.motors[m].encoder_count for m in range(3)) and js.stamp_ns // 1_000_000 >= t0.step - 1:
            return t1, [t1.motors[m].encoder_count - js.motors[m].encoder_count for m in range(3)]
        assert time.monotonic() < wall_deadline, "encoder counts never stood still"


def _step_response(rig, joint, size_rad, budget_steps):
    """Overshoot from ground truth (Modbus); settling and steady state in encoder counts from the
    controller's joint state (DDS, stamp = step x 1 ms in lockstep). Ground truth also carries the
    gears' compliance and backlash (~0.1 deg), so its final error is reported, not held to 2 counts."""
    target = [0.0, 0.0, 0.0]
    target[joint] = size_rad
    truth_before, offsets = _count_offsets(rig)
    s0 = truth_before.step
    rig.request("joint_target", joint=joint_target(position_rad=target))
    peak, measured = -1e9, {}
    wall_deadline = time.monotonic() + WALL_LIMIT_S
    while True:
        assert time.monotonic() < wall_deadline, f"lockstep stalled at step {rig.sim_step()} (neck alive: {rig.neck.alive()})"
        t = rig.tb.truth()
        peak = max(peak, t.joint_angle_rad[joint] * math.copysign(1, size_rad))
        js = rig.joint_state()
        measured[js.stamp_ns // 1_000_000 - s0] = js.joints[joint].position_rad
        if t.step - s0 > budget_steps:
            break
    t_end, end_offsets = _count_offsets(rig)
    js = rig.joint_state()
    overshoot = max(0.0, peak - abs(size_rad)) / abs(size_rad)
    err_counts = abs(js.joints[joint].position_rad - size_rad) * COUNTS_PER_RAD[joint]
    truth_err = abs(t_end.joint_angle_rad[joint] - size_rad)
    band = 2.0 / COUNTS_PER_RAD[joint]  # 2 encoder counts
    samples = sorted(measured.items())
    settle = next((k for k in range(len(samples)) if all(abs(q - size_rad) <= band for _, q in samples[k:])), None)
    settle_step = samples[settle][0] if settle is not None else None
    print(f"step {JOINTS[joint]} {math.degrees(size_rad):.0f} deg: overshoot {overshoot * 100:.3f} % (truth), settled (2 counts, DDS) "
          f"after {settle_step} steps, steady-state {err_counts:.2f} counts (DDS), truth error {math.degrees(truth_err):.4f} deg "
          f"({len(samples)} joint-state samples)")
    assert overshoot <= 0.02
    assert err_counts <= 2.0
    assert settle_step is not None and settle_step < budget_steps, "never settled within the budget"
    assert truth_err < math.radians(0.3)
    # The controller's encoder reading stayed consistent with the plant's true count (none lost).
    for m in range(3):
        assert abs(end_offsets[m] - offsets[m]) <= 2
    return settle_step


def test_step_pitch_10deg(rig):
    _step_response(rig, 1, math.radians(10), 600)


def _back_to_zero(rig, budget_steps=1500):
    rig.request("joint_target", joint=joint_target(position_rad=[0, 0, 0]))
    s0 = rig.sim_step()
    wall_deadline = time.monotonic() + WALL_LIMIT_S
    while True:
        assert time.monotonic() < wall_deadline, f"lockstep stalled at step {rig.sim_step()} (neck alive: {rig.neck.alive()})"
        t = rig.tb.truth()
        js = rig.joint_state()
        if t.step - s0 > 200 and all(abs(j.position_rad) < 2e-4 for j in js.joints):
            s = rig.client.status
            # A FAULT would also leave the braked head at zero: that is no return to zero.
            assert s is not None and mode_name(s.mode) in ("READY", "TRACKING"), (mode_name(s.mode), [f.text for f in s.faults])
            return
        assert t.step - s0 < budget_steps, f"not back at zero: {[j.position_rad for j in js.joints]}"


def test_step_roll_10deg(rig):
    _back_to_zero(rig)
    _step_response(rig, 2, math.radians(10), 600)


def test_step_yaw_60deg(rig):
    _back_to_zero(rig)
    _step_response(rig, 0, math.radians(60), 1000)


def test_homing_from_resting_on_pitch_stop(rig):
    """The start-up race made deterministic: the brakes released by hand, the unpowered head sinks
    onto its pitch stop and rests there (a head without brakes is powered up that way). ENABLE
    with the contact already closed is no fault (only a contact closing while active is); READY's
    hold set-point is clamped into the soft range, so the head is lifted to the soft limit (-38 deg)
    and held; homing then finds the + stops and returns to zero."""
    _back_to_zero(rig)
    rig.request("disable")
    rig.tb.inject(brake_release=True)
    t = rig.tb.wait_for(lambda t: t.contacts["pitch_min"] and abs(t.joint_speed_rad_s[1]) < 1e-3, timeout_s=WALL_LIMIT_S)
    rig.tb.wait_for(lambda u: u.step > t.step + 200, timeout_s=WALL_LIMIT_S)  # let it settle on the stop
    rig.tb.inject(brake_release=False)
    rest = rig.tb.truth()
    assert rest.contacts["pitch_min"] and abs(rest.joint_speed_rad_s[1]) < 1e-2, f"not resting on the stop: {rest}"
    rig.request("enable")
    st = rig.status(mode="READY")
    assert not st.faults, [f.text for f in st.faults]
    held = rig.tb.wait_for(lambda u: u.step > rest.step + 300, timeout_s=WALL_LIMIT_S)
    assert rig.client.status is not None and mode_name(rig.client.status.mode) == "READY", [f.text for f in rig.client.status.faults]
    assert abs(held.joint_angle_rad[1] - math.radians(-38.0)) < math.radians(0.2), "held at the soft limit"
    assert not held.contacts["pitch_min"]
    s0 = rig.sim_step()
    rig.request("home")
    rig.status(mode="HOMING", homed=False)  # the READY/homed status of before must not count
    rig.status(mode="READY", homed=True, timeout_s=400)
    t_end = rig.tb.truth()
    print(f"resting on the pitch stop at {math.degrees(rest.joint_angle_rad[1]):.3f} deg; ENABLE: READY, held "
          f"{math.degrees(held.joint_angle_rad[1]):.3f} deg; homing from there: {t_end.step - s0} steps, truth joints "
          f"{[round(math.degrees(a), 3) for a in t_end.joint_angle_rad]} deg")
    for j in range(3):
        assert abs(t_end.joint_angle_rad[j]) < math.radians(0.5), f"{JOINTS[j]} not at zero after homing from the stop"


def _recover(rig, rehome=False):
    rig.tb.clear()
    # A drive's E2E bucket drains 1 frame per 100 steps once the link is clean: retry until then.
    # Frames lost while a drive's feedback was corrupt are counted (counter gap) once it is clean
    # again, which can trip the budget anew just after a reset: reset until DISABLED holds.
    wall_deadline = time.monotonic() + WALL_LIMIT_S
    while True:
        rep = rig.client.request(REQUEST_KINDS["reset_fault"], timeout_s=10)
        if rep.code.name == "OK" and rig.client.wait_until(
                lambda c: c.status is not None and mode_name(c.status.mode) == "DISABLED", 10.0):
            s0 = rig.sim_step()
            rig.tb.wait_for(lambda t: t.step > s0 + 20, timeout_s=WALL_LIMIT_S)
            if mode_name(rig.status().mode) == "DISABLED":
                break
        assert time.monotonic() < wall_deadline, f"reset_fault still refused: {rep.message}"
        time.sleep(0.1)
    rig.status(mode="DISABLED")
    rig.request("enable")
    if rehome:
        rig.request("home")
        rig.status(mode="READY", homed=True, timeout_s=240)
    rig.status(mode="READY")


def test_estop_can_frame_stops_next_cycle(rig):
    rig.request("joint_target", joint=joint_target(position_rad=[0.5, 0, 0]))
    bus_counter = 0
    bus = can.Bus(interface="socketcan", channel="vcan0")
    wire = Wire(rig)
    try:
        bus.send(can.Message(arbitration_id=pc.ESTOP_ID, is_extended_id=False,
                             data=pc.encode(rig.db, "ESTOP", {"active": 1, "source": 2}, counter=bus_counter)))
        st = rig.status(mode="ESTOP")
    finally:
        steps = wire.stop().steps()
    hit = next((s for s in steps if s["estop_before"] > 0), None)
    assert hit is not None, "ESTOP frame not on the wire"
    off = first(steps, outputs_off, after=hit["step"] - 1)
    print(f"CAN E-stop: frame before SYNC({hit['step']}), outputs off in DRIVE_CMD of step {off}; faults {[f.text for f in st.faults]}")
    assert off is not None and off - hit["step"] <= 2
    assert any("stop" in f.text.lower() for f in st.faults)
    rep = rig.client.request(REQUEST_KINDS["reset_fault"], timeout_s=10)
    assert rep.code.name == "REJECTED_STATE"  # still active
    bus.send(can.Message(arbitration_id=pc.ESTOP_ID, is_extended_id=False,
                         data=pc.encode(rig.db, "ESTOP", {"active": 0, "source": 0}, counter=1)))
    bus.shutdown()
    _recover(rig)


def test_estop_modbus_line(rig):
    wire = Wire(rig)
    try:
        rig.tb.inject(estop_line=True)
        st = rig.status(mode="ESTOP")
    finally:
        steps = wire.stop().steps()
    t = rig.tb.truth()
    assert t.estop_active
    assert all(m.drive_state in ("estop", "disabled") for m in t.motors)
    hit = next((s for s in steps if s["estop_before"] > 0), None)
    off = first(steps, outputs_off, after=hit["step"] - 1) if hit else None
    print(f"Modbus E-stop line: ESTOP frame before SYNC({hit and hit['step']}), outputs off at step {off}")
    assert off is not None and off - hit["step"] <= 2
    assert st.faults
    _recover(rig)


def _stream_then_watch_hold(rig, client, silence, budget_steps=3000):
    """Streams one far gaze sample (yaw 1 rad: the trajectory needs ~500 steps to get there) from
    `client`, then `silence()` (stop streaming, or vanish). Returns ((last step seen without the
    sample's target, step it appeared in the joint state), step of the yaw speed peak, step at
    which the held trajectory came to rest and its target moved to the stopping point, the peak
    speed, the joint states' spacing in steps at the peak, (step of the first READY status after
    the sample, steps since the joint state seen before it)).
    An unheld trajectory to 1 rad would accelerate to ~3 rad/s and peak only ~300 steps in."""
    client.statuses.clear()
    # The last joint state before the sample is sent bounds the step it is applied at from below.
    js0 = rig.joint_state()
    before = js0.stamp_ns // 1_000_000 if js0 is not None and abs(js0.joints[0].target_rad - 1.0) > 1e-6 else None
    client.stream_gaze(gaze_target(azimuth_rad=1.0))
    samples, applied, held = [], None, None
    wall_deadline = time.monotonic() + WALL_LIMIT_S
    silenced = False
    while held is None:
        assert time.monotonic() < wall_deadline, f"no hold seen; last joint state {samples[-1:] }"
        js = rig.joint_state()
        if js is None:
            continue
        step, tgt = js.stamp_ns // 1_000_000, js.joints[0].target_rad
        samples.append((step, tgt, js.joints[0].position_rad, js.joints[0].velocity_rad_s))
        if applied is None and abs(tgt - 1.0) > 1e-6:
            before = step  # last joint state still without the sample: it was applied after this
        if applied is None and abs(tgt - 1.0) < 1e-6:
            applied = step
            silence()
            silenced = True
        elif applied is not None and abs(tgt - 1.0) > 1e-6:
            held = step
        assert not samples or samples[-1][0] - samples[0][0] < budget_steps, "hold not reached within the step budget"
    assert silenced
    after = [s for s in samples if s[0] >= applied]
    i = max(range(len(after)), key=lambda k: after[k][3])
    # Joint states arrive in wall time (100 Hz), so in steps they are sparse: the true peak lies
    # within one sample spacing of the sampled one.
    spacing = max(after[min(i + 1, len(after) - 1)][0] - after[i][0], after[i][0] - after[max(i - 1, 0)][0])
    # The hold as the controller reports it: the first status stamped after the sample that says
    # READY (tracking ends when the hold begins; the server checks the status with every joint
    # state it publishes, so the hold began after the joint states this test saw before it:
    # hold_gap bounds the delay; one step is the same reading, the two snapshots a moment apart).
    ready = [st.stamp_ns // 1_000_000 for st in client.statuses
             if mode_name(st.mode) == "READY" and st.stamp_ns // 1_000_000 > applied]
    hold_seen = min(ready) if ready else None
    earlier = [s[0] for s in samples if hold_seen is not None and s[0] < hold_seen - 1]
    hold_gap = hold_seen - max(earlier) if earlier else spacing
    return ((before if before is not None else applied, applied), after[i][0], held, after[i][3], spacing,
            (hold_seen, hold_gap))


def _settled_hold(rig, hold_target_rad, budget_steps=1500):
    """The decelerated head comes to rest at the hold target (not at the streamed 1 rad)."""
    s0 = rig.sim_step()
    while True:
        js = rig.joint_state()
        t = rig.tb.truth()
        if abs(js.joints[0].velocity_rad_s) < 1e-3 and abs(js.joints[0].position_rad - hold_target_rad) < 2e-3:
            return js
        assert t.step - s0 < budget_steps, f"not at rest at the hold point {hold_target_rad}: {js.joints[0]}"


def test_gaze_stream_deadline_decelerates_to_hold_in_steps(rig):
    """Owner's gaze stream deadline (step-based in lockstep; set to 100 ms = 100 steps here through
    set_parameters to keep the VM run short): the hold (status READY, published by the server with
    the joint state that first shows it) begins 100 steps after the last sample, to within the
    joint states' sampling in steps, and the head decelerates to rest short of the streamed target."""
    rep = rig.request("set_parameters", parameters=[("gaze_deadline_s", 0.1)])
    try:
        (applied_lo, applied), peak, rest, v_peak, spacing, (hold_seen, hold_gap) = \
            _stream_then_watch_hold(rig, rig.client, lambda: None)
    finally:
        rig.request("set_parameters", parameters=[("gaze_deadline_s", 0.5)])
    js = rig.joint_state()
    hold_target = js.joints[0].target_rad
    print(f"gaze deadline 100 steps: sample applied in steps ({applied_lo}, {applied}], hold (READY) seen at step "
          f"{hold_seen} ({hold_gap} steps after the joint state before it), deceleration from {v_peak:.3f} rad/s "
          f"at step {peak}, at rest at the hold point {hold_target:.4f} rad at step {rest}")
    assert hold_seen is not None, "no READY status after the sample"
    # The deadline counts cycles after the sample: the hold starts at (sample step) + 101 (the
    # cycle whose count passes 100), and is seen at most hold_gap later (+1: the joint state and
    # the status are read from snapshots a moment apart).
    assert hold_seen - applied_lo >= 100
    assert hold_seen - applied <= 101 + hold_gap + 1
    assert peak <= rest
    # An unheld trajectory would accelerate on to 3 rad/s.
    assert v_peak < 2.5
    assert hold_target < 1.0 - 1e-3, "held short of the streamed target (it was still moving)"
    rig.status(mode="READY")
    _settled_hold(rig, hold_target)
    assert rep.code.name == "OK"
    _back_to_zero(rig)


def test_owner_liveliness_lost_decelerates_to_hold(rig):
    """The owning client vanishes (its participant is deleted while it streams): the server sees
    the owner's liveliness lost and decelerates to hold. DDS delivers that in wall time: the bound
    asserted is 500 steps (0.5 s of simulated time; the VM runs ~20-50 steps/s, so that is 10-25 s
    of wall time for a notice that arrives in well under a second)."""
    rig.request("release_control")
    other = Client(domain_id=rig.domain)
    closed = {}

    def vanish():
        closed["step"] = rig.sim_step()
        other.close()
    try:
        assert other.wait_for_server(30.0)
        rep = other.request(REQUEST_KINDS["take_control"], timeout_s=10)
        assert rep.code.name == "OK", rep.message
        (_, applied), peak, rest, v_peak, spacing, _ = _stream_then_watch_hold(rig, other, vanish)
        st = rig.status(mode="READY")
        no_owner = not st.has_owner
    finally:
        if "step" not in closed:
            other.close()
        # The rig's client owns control again for the tests that follow (once the server has
        # noticed the other one gone).
        wall_deadline = time.monotonic() + WALL_LIMIT_S
        while rig.client.request(REQUEST_KINDS["take_control"], timeout_s=10).code.name != "OK":
            assert time.monotonic() < wall_deadline, "take_control refused after the owner vanished"
            time.sleep(0.2)
    print(f"owner vanished at step {closed['step']} (target applied at step {applied}), deceleration from "
          f"{v_peak:.3f} rad/s began at step {peak} ({peak - closed['step']} steps after the close), at rest at step {rest}")
    assert 0 <= peak - closed["step"] <= 500
    assert no_owner
    _settled_hold(rig, rig.joint_state().joints[0].target_rad)
    _back_to_zero(rig)


@pytest.mark.parametrize("freq_hz,amp_rad", [(0.5, 0.3), (1.0, 0.2)])
def test_gaze_sine_tracking_in_lockstep(rig, freq_hz, amp_rad):
    """Sine tracking in simulated time: the owner streams gaze samples every 20 steps (50 Hz of
    simulated time, as the host test streams in real time), each the sine (yaw amp, pitch amp/2)
    at the step read over Modbus just before sending; the error is the TRUE joint angle (Modbus,
    gears' play included) minus the sine at the truth's step, after a 1000-step start transient.
    Reports rms, max and the lag that best aligns truth and sine. The lag is bounded at 150 ms: the
    trajectory's triple pole (3/omega = 75 ms) and the 20-step staircase as on the host (implied
    lag ~84 ms there), plus, in lockstep, the samples' DDS delivery: wall latency x step rate
    (~10-25 steps in the emulated VM). Once the lag is taken out, the head follows the sine's shape
    (residual rms under 1 deg, gears' play included)."""
    w = 2 * math.pi * freq_hz / 1000.0  # rad per step
    s0 = rig.sim_step()
    next_sample, samples = s0, {}
    wall_deadline = time.monotonic() + WALL_LIMIT_S
    while True:
        assert time.monotonic() < wall_deadline, f"lockstep stalled at step {rig.sim_step()}"
        t = rig.tb.truth()
        k = t.step - s0
        if k > 4000:
            break
        if t.step >= next_sample:
            rig.client.stream_gaze(gaze_target(azimuth_rad=amp_rad * math.sin(w * k), elevation_rad=0.5 * amp_rad * math.sin(w * k)))
            next_sample = t.step + 20
        if k > 1000:
            samples[k] = (t.joint_angle_rad[0], t.joint_angle_rad[1])
    rig.request("stop")
    st_end = rig.status()
    assert mode_name(st_end.mode) in ("READY", "TRACKING") and not st_end.faults, [f.text for f in st_end.faults]
    ks = sorted(samples)

    def rms(joint, amp, lag):
        return math.sqrt(sum((samples[k][joint] - amp * math.sin(w * (k - lag))) ** 2 for k in ks) / len(ks))
    yaw_rms, pitch_rms = rms(0, amp_rad, 0), rms(1, 0.5 * amp_rad, 0)
    yaw_max = max(abs(samples[k][0] - amp_rad * math.sin(w * k)) for k in ks)
    best_lag = min(range(0, 201), key=lambda lag: rms(0, amp_rad, lag))
    implied_lag_s = yaw_rms * math.sqrt(2) / (amp_rad * 2 * math.pi * freq_hz)
    print(f"lockstep gaze sine {freq_hz} Hz, yaw amp {math.degrees(amp_rad):.1f} deg: yaw rms {math.degrees(yaw_rms):.3f} deg "
          f"max {math.degrees(yaw_max):.3f} deg, pitch rms {math.degrees(pitch_rms):.3f} deg; best-fit lag {best_lag} steps "
          f"(residual rms {math.degrees(rms(0, amp_rad, best_lag)):.3f} deg), implied lag {implied_lag_s * 1000:.0f} ms "
          f"({len(ks)} truth samples)")
    assert len(ks) > 200
    assert implied_lag_s < 0.15 and best_lag < 150
    assert rms(0, amp_rad, best_lag) < math.radians(1.0)
    assert pitch_rms * math.sqrt(2) / (0.5 * amp_rad * 2 * math.pi * freq_hz) < 0.15
    _back_to_zero(rig)


def test_stall_faults_within_3_cycles_of_the_stall_report(rig):
    before = rig.status()
    assert mode_name(before.mode) in ("READY", "TRACKING") and not before.faults, [f.text for f in before.faults]
    wire = Wire(rig)
    try:
        rig.tb.inject("mota", stall=True)
        rig.request("joint_target", joint=joint_target(position_rad=[0, math.radians(10), 0]))
        st = rig.status(mode="FAULT")
    finally:
        steps = wire.stop().steps()
    texts = [f.text for f in st.faults]
    status_a = pc.DRIVE_STATUS_BASE + 2
    stalled = first(steps, lambda s: any(fid == status_a and (sig := _decoded(rig.db, fid, d)) is not None
                                         and int(sig["faults"]) & int(pc.Fault.STALL) for fid, d in s["frames"]))
    n = reaction(steps, stalled) if stalled is not None else None
    print(f"stall: DRIVE_STATUS A with the stall bit after SYNC({stalled}), outputs off {n} cycles later, "
          f"FAULT at step {fault_step(st, 'drive A')}; faults {texts}; wire log steps "
          f"{steps[0]['step'] if steps else None}..{steps[-1]['step'] if steps else None}")
    assert stalled is not None, "no stall bit on the wire"
    assert n is not None and 1 <= n <= 3
    assert any(t.startswith("drive A") for t in texts)
    t = rig.tb.truth()
    # Never driven past the commanded side; with the outputs off the brakes hold the head.
    assert t.joint_angle_rad[1] < math.radians(11)
    assert all(m.drive_state != "enabled" for m in t.motors)
    assert t.motors[1].brake_engaged and t.motors[2].brake_engaged
    _recover(rig)


def _ready_and_drained(rig):
    """READY, with every drive's E2E bucket empty: a previous fault test leaves it up to one frame
    over the budget (11), draining 0.01 per step, and the replay below starts from zero."""
    if rig.client.status is not None and mode_name(rig.client.status.mode) in ("FAULT", "ESTOP"):
        _recover(rig)
    s0 = rig.sim_step()
    rig.tb.wait_for(lambda t: t.step > s0 + 1200, timeout_s=WALL_LIMIT_S)
    rig.status(mode="READY")


def _e2e_fault(rig, inject, expect_kind):
    _ready_and_drained(rig)
    wire = Wire(rig)
    try:
        rig.tb.inject("mota", **inject)
        st = rig.status(mode="FAULT")
    finally:
        steps = wire.stop().steps()
    texts = [f.text for f in st.faults]
    trig, kind = e2e_trigger(rig.db, steps, 1)
    n = reaction(steps, trig) if trig is not None else None
    print(f"{inject}: watchdog replay trips '{kind}' at step {trig}, outputs off {n} cycles later, "
          f"FAULT at step {fault_step(st, 'drive A')}; faults {texts}")
    assert trig is not None, "the replayed watchdog never tripped"
    if expect_kind is not None:
        assert kind == expect_kind
    assert texts and texts[0].startswith("drive A") and kind in texts[0], f"first fault {texts[0]!r}, replay says {kind!r}"
    assert n is not None and 1 <= n <= 3
    fs = fault_step(st, kind)
    assert fs is not None and 0 <= fs - trig <= 3
    return st


def test_stale_frames_beyond_budget_fault_within_3_cycles(rig):
    # Every frame of drive A sent twice: the copies repeat the counter (stale), the originals keep
    # the feedback alive, so only the E2E budget (10 frames, leaking 10/s) can trip.
    _e2e_fault(rig, {"repeat_permille": 1000}, "corrupt/stale/lost")
    _recover(rig)


def test_corrupt_frames_beyond_budget_fault_within_3_cycles(rig):
    # 30 % of drive A's frames corrupt (seeded, so the same frames every run): each costs the CRC
    # error and then the counter gap; whichever watchdog the replay says trips first must be the
    # one reported, within 3 cycles.
    _e2e_fault(rig, {"corrupt_permille": 300}, None)
    _recover(rig)


def test_corrupt_every_frame_feedback_timeout_within_3_cycles(rig):
    # Every frame corrupt: discarded frames are missing feedback, so the 3-cycle timeout fires
    # before the error budget (3 frames + 0 gaps < 10).
    _e2e_fault(rig, {"corrupt_permille": 1000}, "no feedback")
    _recover(rig)


def test_silent_node_feedback_timeout_within_3_steps(rig):
    _ready_and_drained(rig)
    wire = Wire(rig)
    try:
        rig.tb.inject("motb", silent=True)
        st = rig.status(mode="FAULT")
    finally:
        steps = wire.stop().steps()
    lost = first(steps, lambda s: 2 not in s["fb"] and s["enable"] is not None)
    off = first(steps, outputs_off, after=lost)
    print(f"silent drive B: first step without its DRIVE_FB {lost}, outputs off in DRIVE_CMD of step {off}; {[f.text for f in st.faults]}")
    assert lost is not None and off is not None
    assert off - lost <= 3
    assert any("no feedback" in f.text for f in st.faults)
    _recover(rig)
    assert not rig.status().homed  # position continuity lost: homing needed again


def test_encoder_jump_faults_within_3_cycles(rig):
    _ready_and_drained(rig)
    wire = Wire(rig)
    try:
        rig.tb.inject("yaw", count_jump=20000)
        st = rig.status(mode="FAULT")
    finally:
        steps = wire.stop().steps()
    texts = [f.text for f in st.faults]
    fb_yaw, prev, jumped = pc.DRIVE_FB_BASE + 1, None, None
    for s in steps:
        for fid, d in s["frames"]:
            sig = _decoded(rig.db, fid, d) if fid == fb_yaw else None
            if sig is None:
                continue
            c = int(sig["encoder_count"])
            if prev is not None and jumped is None and abs((c - prev + 32768) % 65536 - 32768) > 16384:
                jumped = s["step"]
            prev = c
    n = reaction(steps, jumped) if jumped is not None else None
    print(f"encoder jump: jumped DRIVE_FB yaw after SYNC({jumped}), outputs off {n} cycles later, "
          f"FAULT at step {fault_step(st, 'jump')}; {texts}")
    assert any("jump" in t for t in texts)
    assert jumped is not None and n is not None and 1 <= n <= 3
    fs = fault_step(st, "jump")
    assert fs is not None and 0 <= fs - jumped <= 3
    rig.tb.clear()
