"""Client of the sim_motor Modbus TCP test bench (docs/sim_motor_registers.md), on pymodbus 3.16.1.

Ground truth (input registers) and fault injection (holding registers) of the simulated neck::

    from hil.testbench import TestBench
    with TestBench("127.0.0.1", 15020) as tb:
        yaw, pitch, roll = tb.joint_angles_rad()
        tb.inject("mota", stall=True)               # jam motor A's rotor
        tb.inject("yaw", drop_permille=200)          # lose 20 % of the yaw node's frames
        tb.inject(supply_sag_v=8.0, estop_line=True) # whole-bench faults
        tb.inject(brake_release=True)                # pull the holding brakes' release lever
        tb.clear()                                   # everything back to normal

Nodes are "yaw", "mota", "motb" (or 0, 1, 2, or hil.protocol.can.Node.YAW/MOTA/MOTB).
The register addresses below mirror sim_motor/bench_server/include/panohead/sim/register_map.hpp;
``check_register_map(json)`` compares them with ``sim_motor --print-registers``.
"""
from __future__ import annotations

import struct
import time
from dataclasses import dataclass

from pymodbus.client import ModbusTcpClient

MAP_VERSION = 2

INPUT = {
    "map_version": 0, "clock_mode": 1, "step": 2, "time_ns": 6, "joint_angle": 10, "joint_speed": 16,
    "joint_contacts": 22, "estop_active": 23, "bus_voltage": 24, "overruns": 26, "max_wake_latency": 28,
    "sync_gaps": 30, "tx_errors": 32, "motor_base": 40, "motor_stride": 24, "m_angle": 0, "m_speed": 2, "m_current": 4,
    "m_applied_v": 6, "m_gear_torque": 8, "m_encoder_count": 10, "m_reported": 12, "m_state": 13, "m_faults": 14,
    "m_stops": 15, "m_frames_sent": 16, "m_commands_ok": 17, "m_crc_errors": 18, "m_stale": 19, "m_timeouts": 20,
    "m_brake": 21, "count": 112,
}
HOLDING = {
    "node_base": 0, "node_stride": 20, "n_stall": 0, "n_encoder_break": 1, "n_count_jump": 2,
    "n_glitch_permille": 3, "n_glitch_counts": 4, "n_drop_permille": 5, "n_corrupt_permille": 6,
    "n_repeat_permille": 7, "n_delay_permille": 8, "n_delay_steps": 9, "n_silent": 10, "supply_sag_mv": 60,
    "estop_line": 61, "clear_all": 62, "brake_release": 63, "count": 64,
}

NODE_INDEX = {"yaw": 0, "mota": 1, "motb": 2}
ENCODER_BREAK = {"none": 0, "reported": 1, "silent": 2}
DRIVE_STATES = ("disabled", "enabled", "fault", "estop")

# node-level injection keys -> (register offset, min, max, signed)
_NODE_KEYS = {
    "stall": ("n_stall", 0, 1, False),
    "encoder_break": ("n_encoder_break", 0, 2, False),
    "count_jump": ("n_count_jump", -32768, 32767, True),
    "glitch_permille": ("n_glitch_permille", 0, 1000, False),
    "glitch_counts": ("n_glitch_counts", -32768, 32767, True),
    "drop_permille": ("n_drop_permille", 0, 1000, False),
    "corrupt_permille": ("n_corrupt_permille", 0, 1000, False),
    "repeat_permille": ("n_repeat_permille", 0, 1000, False),
    "delay_permille": ("n_delay_permille", 0, 1000, False),
    "delay_steps": ("n_delay_steps", 0, 64, False),
    "silent": ("n_silent", 0, 1, False),
}


class TestBenchError(RuntimeError):
    """The bench is unreachable, refused a value, or speaks another register-map version."""


@dataclass(frozen=True)
class MotorTruth:
    angle_rad: float          # motor shaft (unbounded)
    speed_rad_s: float
    current_a: float
    applied_v: float          # bridge output
    gear_torque_nm: float     # at the gear output
    encoder_count: int        # true counts since start, including injected jumps
    reported_counter: int     # last DRIVE_FB encoder_count on the bus (16 bit)
    drive_state: str          # disabled | enabled | fault | estop
    faults: int               # DRIVE_STATUS fault bits (hil.protocol.can.Fault), live
    stop_pos: bool
    stop_neg: bool
    frames_sent: int          # 16-bit wrapping counters
    commands_ok: int
    crc_errors: int
    stale_commands: int
    timeouts: int
    brake_engaged: bool       # holding brake fitted (sim_motor config), drive unpowered, lever not pulled


@dataclass(frozen=True)
class Truth:
    step: int
    time_ns: int
    lockstep: bool
    joint_angle_rad: tuple[float, float, float]   # yaw, pitch, roll
    joint_speed_rad_s: tuple[float, float, float]
    contacts: dict                                # pitch_max, pitch_min, roll_max, roll_min -> bool
    estop_active: bool
    bus_voltage_v: float
    overruns: int
    max_wake_latency_us: float
    sync_gaps: int
    tx_errors: int                                # frames the CAN bus refused (lost)
    motors: tuple[MotorTruth, MotorTruth, MotorTruth]  # yaw, A, B


def node_index(node) -> int:
    """0 yaw, 1 motor A, 2 motor B from a name, an index or hil.protocol.can.Node."""
    if isinstance(node, str):
        if node.lower() not in NODE_INDEX:
            raise ValueError(f"unknown node {node!r}: use one of {sorted(NODE_INDEX)}")
        return NODE_INDEX[node.lower()]
    value = int(node)
    if hasattr(node, "name"):  # hil.protocol.can.Node: YAW=1, MOTA=2, MOTB=3
        value -= 1
    if not 0 <= value <= 2:
        raise ValueError(f"node {node!r} is not a drive (0 yaw, 1 A, 2 B)")
    return value


def _u32(r, i):
    return (r[i] << 16) | r[i + 1]


def _f32(r, i):
    return struct.unpack(">f", struct.pack(">HH", r[i], r[i + 1]))[0]


def _u64(r, i):
    return (r[i] << 48) | (r[i + 1] << 32) | (r[i + 2] << 16) | r[i + 3]


def decode_truth(r) -> Truth:
    """Decodes the whole input-register block (a list of INPUT['count'] uint16)."""
    I = INPUT
    if r[I["map_version"]] != MAP_VERSION:
        raise TestBenchError(f"bench register map version {r[I['map_version']]}, this client speaks {MAP_VERSION}")
    motors = []
    for k in range(3):
        b = I["motor_base"] + I["motor_stride"] * k
        count = _u32(r, b + I["m_encoder_count"])
        state = r[b + I["m_state"]]
        motors.append(MotorTruth(
            angle_rad=_f32(r, b + I["m_angle"]), speed_rad_s=_f32(r, b + I["m_speed"]),
            current_a=_f32(r, b + I["m_current"]), applied_v=_f32(r, b + I["m_applied_v"]),
            gear_torque_nm=_f32(r, b + I["m_gear_torque"]),
            encoder_count=count - (1 << 32) if count & 0x80000000 else count,
            reported_counter=r[b + I["m_reported"]],
            drive_state=DRIVE_STATES[state] if state < 4 else f"unknown({state})",
            faults=r[b + I["m_faults"]], stop_pos=bool(r[b + I["m_stops"]] & 1), stop_neg=bool(r[b + I["m_stops"]] & 2),
            frames_sent=r[b + I["m_frames_sent"]], commands_ok=r[b + I["m_commands_ok"]],
            crc_errors=r[b + I["m_crc_errors"]], stale_commands=r[b + I["m_stale"]], timeouts=r[b + I["m_timeouts"]],
            brake_engaged=bool(r[b + I["m_brake"]])))
    c = r[I["joint_contacts"]]
    return Truth(
        step=_u64(r, I["step"]), time_ns=_u64(r, I["time_ns"]), lockstep=r[I["clock_mode"]] == 1,
        joint_angle_rad=tuple(_f32(r, I["joint_angle"] + 2 * j) for j in range(3)),
        joint_speed_rad_s=tuple(_f32(r, I["joint_speed"] + 2 * j) for j in range(3)),
        contacts={"pitch_max": bool(c & 1), "pitch_min": bool(c & 2), "roll_max": bool(c & 4), "roll_min": bool(c & 8)},
        estop_active=bool(r[I["estop_active"]]), bus_voltage_v=_f32(r, I["bus_voltage"]),
        overruns=_u32(r, I["overruns"]), max_wake_latency_us=_f32(r, I["max_wake_latency"]),
        sync_gaps=_u32(r, I["sync_gaps"]), tx_errors=_u32(r, I["tx_errors"]), motors=tuple(motors))


def check_register_map(printed: dict) -> list[str]:
    """Differences between this client's addresses and ``sim_motor --print-registers`` (parsed JSON)."""
    problems = []
    if printed.get("version") != MAP_VERSION:
        problems.append(f"version {printed.get('version')} != {MAP_VERSION}")
    for section, ours in (("input", INPUT), ("holding", HOLDING)):
        theirs = printed.get(section, {})
        for key in sorted(set(ours) | set(theirs)):
            if ours.get(key) != theirs.get(key):
                problems.append(f"{section}.{key}: client {ours.get(key)} != server {theirs.get(key)}")
    return problems


class TestBench:
    """One Modbus TCP connection to a running sim_motor (``--modbus HOST:PORT``)."""

    __test__ = False  # not a pytest test class

    def __init__(self, host: str = "127.0.0.1", port: int = 15020, timeout_s: float = 2.0, connect_timeout_s: float = 10.0):
        self._client = ModbusTcpClient(host, port=port, timeout=timeout_s, retries=1)
        deadline = time.monotonic() + connect_timeout_s
        while not self._client.connect():
            if time.monotonic() > deadline:
                raise TestBenchError(f"cannot connect to the sim_motor test bench at {host}:{port}")
            time.sleep(0.05)
        self.address = f"{host}:{port}"
        self.truth()  # checks the map version

    def close(self) -> None:
        self._client.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---- ground truth ----
    def truth(self) -> Truth:
        rr = self._client.read_input_registers(0, count=INPUT["count"])
        if rr.isError():
            raise TestBenchError(f"{self.address}: reading ground truth failed: {rr}")
        return decode_truth(rr.registers)

    def joint_angles_rad(self) -> tuple[float, float, float]:
        """True (yaw, pitch, roll) joint angles."""
        return self.truth().joint_angle_rad

    def joint_speeds_rad_s(self) -> tuple[float, float, float]:
        return self.truth().joint_speed_rad_s

    def motor(self, node) -> MotorTruth:
        return self.truth().motors[node_index(node)]

    def step(self) -> int:
        return self.truth().step

    def time_ns(self) -> int:
        return self.truth().time_ns

    def wait_for(self, predicate, timeout_s: float = 5.0, poll_s: float = 0.01) -> Truth:
        """Polls truth() until predicate(truth) holds; raises TimeoutError with the last truth."""
        deadline = time.monotonic() + timeout_s
        while True:
            t = self.truth()
            if predicate(t):
                return t
            if time.monotonic() > deadline:
                raise TimeoutError(f"condition not reached within {timeout_s} s; last truth: {t}")
            time.sleep(poll_s)

    # ---- fault injection ----
    def inject(self, node=None, **faults) -> None:
        """Sets faults. With a node: stall, encoder_break ('none'|'reported'|'silent'), count_jump
        (one-shot counts), glitch_permille, glitch_counts, drop_permille, corrupt_permille,
        repeat_permille, delay_permille, delay_steps, silent. Without a node: supply_sag_v, estop_line,
        brake_release (the holding brakes' manual release lever: the unpowered head is free)."""
        writes = []
        if node is None:
            for key, value in faults.items():
                if key == "supply_sag_v":
                    mv = round(float(value) * 1000)
                    if not 0 <= mv <= 65535:
                        raise ValueError(f"supply_sag_v {value} out of range")
                    writes.append((HOLDING["supply_sag_mv"], mv))
                elif key in ("estop_line", "brake_release"):
                    writes.append((HOLDING[key], int(bool(value))))
                else:
                    raise ValueError(f"unknown bench-wide fault {key!r} (node faults need a node)")
        else:
            base = HOLDING["node_base"] + HOLDING["node_stride"] * node_index(node)
            for key, value in faults.items():
                if key not in _NODE_KEYS:
                    raise ValueError(f"unknown node fault {key!r}: use one of {sorted(_NODE_KEYS)}")
                reg, lo, hi, signed = _NODE_KEYS[key]
                if key == "encoder_break" and isinstance(value, str):
                    value = ENCODER_BREAK[value]
                value = int(value)
                if not lo <= value <= hi:
                    raise ValueError(f"{key} = {value} outside [{lo}, {hi}]")
                writes.append((base + HOLDING[reg], value & 0xFFFF if signed else value))
        for address, value in writes:
            rr = self._client.write_register(address, value)
            if rr.isError():
                raise TestBenchError(f"{self.address}: bench refused register {address} = {value}: {rr}")

    def clear(self) -> None:
        """Every injected fault back to normal."""
        rr = self._client.write_register(HOLDING["clear_all"], 1)
        if rr.isError():
            raise TestBenchError(f"{self.address}: clear failed: {rr}")

    def injection(self, node=None) -> dict:
        """Reads back the injection registers of a node (or the bench-wide ones)."""
        rr = self._client.read_holding_registers(0, count=HOLDING["count"])
        if rr.isError():
            raise TestBenchError(f"{self.address}: reading injection failed: {rr}")
        h = rr.registers
        if node is None:
            return {"supply_sag_v": h[HOLDING["supply_sag_mv"]] / 1000.0, "estop_line": bool(h[HOLDING["estop_line"]]),
                    "brake_release": bool(h[HOLDING["brake_release"]])}
        base = HOLDING["node_base"] + HOLDING["node_stride"] * node_index(node)
        out = {}
        for key, (reg, _lo, _hi, signed) in _NODE_KEYS.items():
            v = h[base + HOLDING[reg]]
            out[key] = v - 65536 if signed and v & 0x8000 else v
        return out
