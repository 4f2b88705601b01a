"""panohead CAN protocol for Python: cantools database + E2E helpers.

The DBC (``protocol/can/panohead.dbc``) is the single source of the layout; this module adds the
E2E protection of docs/can_bus_design.md, identical to the C++ ``panohead/can_protocol.hpp``:

- byte 0: CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF) over
  ``[id & 0xFF, id >> 8, data[1] .. data[dlc-1]]``;
- low nibble of byte 1: rolling counter, +1 mod 16 per frame sent.

Frames whose DBC attribute ``E2EProtected`` is ``No`` (SYNC, HEARTBEAT_n) carry neither.

Typical use::

    from hil.protocol import can as pc
    db = pc.load_db()
    data = pc.encode(db, "DRIVE_CMD", {"voltage_yaw": 1.5, "enable_yaw": 1}, counter=3)
    msg = pc.decode(db, 0x100, data)           # raises ProtocolError(kind=...) on bad input
    chk = pc.E2eChecker();  chk.check(0x181, data_fb)   # -> E2eStatus(crc_ok, counter, lost_frames)
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import cantools

from hil.protocol import REPO_ROOT

DBC_PATH = REPO_ROOT / "protocol" / "can" / "panohead.dbc"

# Identifiers (mirror panohead::can::proto::id; checked against the DBC by the tests).
ESTOP_ID = 0x000
SYNC_ID = 0x080
DRIVE_CMD_ID = 0x100
DRIVE_CONFIG_BASE = 0x110
DRIVE_FB_BASE = 0x180
DRIVE_STATUS_BASE = 0x200
HEARTBEAT_BASE = 0x700


class Node(enum.IntEnum):
    CTRL = 0
    YAW = 1
    MOTA = 2
    MOTB = 3


class Fault(enum.IntFlag):
    """DRIVE_STATUS_n.faults bits."""
    OVERCURRENT = 1 << 0
    UNDERVOLTAGE = 1 << 1
    COMMAND_TIMEOUT = 1 << 2
    COMMAND_CRC = 1 << 3
    STALE_COMMAND = 1 << 4
    ENCODER = 1 << 5
    STALL = 1 << 6
    OVERTEMPERATURE = 1 << 7


class ProtocolError(ValueError):
    """A frame or value the protocol refuses. ``kind`` matches the C++ ``proto::Result`` names:
    ``wrong_id``, ``wrong_dlc``, ``bad_crc``, ``out_of_range``."""

    def __init__(self, kind: str, message: str):
        super().__init__(f"{kind}: {message}")
        self.kind = kind


@lru_cache(maxsize=4)
def load_db(path: str | Path = DBC_PATH) -> cantools.database.can.Database:
    """Loads the DBC strictly (overlapping signals or bad ranges raise)."""
    return cantools.database.load_file(str(path), strict=True)


def crc8_sae_j1850(data: bytes | bytearray) -> int:
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def e2e_crc(frame_id: int, data: bytes | bytearray) -> int:
    """E2E CRC of a frame (byte 0 excluded from the input)."""
    return crc8_sae_j1850(bytes([frame_id & 0xFF, (frame_id >> 8) & 0xFF]) + bytes(data[1:]))


def next_counter(counter: int) -> int:
    return (counter + 1) & 0x0F


def is_e2e(message) -> bool:
    """Whether the DBC marks this message as CRC + counter protected."""
    attr = message.dbc.attributes.get("E2EProtected") if message.dbc else None
    if attr is None:
        return True  # DBC default is "Yes"
    return attr.value in (1, "Yes")


def encode(db, name: str, signals: dict | None = None, counter: int | None = None) -> bytes:
    """Encodes message ``name`` from physical values; unspecified signals are 0. For E2E messages
    ``counter`` (0..15) is required and the CRC is filled in. Out-of-range or non-finite values
    raise ProtocolError('out_of_range') (never clamped)."""
    msg = db.get_message_by_name(name)
    values = {s.name: 0 for s in msg.signals}
    for key, value in (signals or {}).items():
        if key not in values:
            raise ProtocolError("wrong_id", f"{name} has no signal {key!r}")
        values[key] = value
    if is_e2e(msg):
        if counter is None or not 0 <= counter <= 15:
            raise ProtocolError("out_of_range", f"{name}: counter {counter!r} not in 0..15")
        values["counter"] = counter
        values["crc8"] = 0
    for sig in msg.signals:
        v = values[sig.name]
        if isinstance(v, float) and not math.isfinite(v):
            raise ProtocolError("out_of_range", f"{name}.{sig.name} = {v} is not finite")
        lo, hi = sig.minimum, sig.maximum
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ProtocolError("out_of_range", f"{name}.{sig.name} = {v} outside [{lo}, {hi}] {sig.unit or ''}")
    data = bytearray(msg.encode(values, scaling=True, strict=False))
    if is_e2e(msg):
        data[0] = e2e_crc(msg.frame_id, data)
    return bytes(data)


def decode(db, frame_id: int, data: bytes | bytearray, check_crc: bool = True) -> dict:
    """Decodes a frame to physical values (enumerations as ints). Checks, in the C++ order: id
    known, dlc, CRC, raw ranges."""
    try:
        msg = db.get_message_by_frame_id(frame_id)
    except KeyError:
        raise ProtocolError("wrong_id", f"unknown frame id 0x{frame_id:03X}") from None
    if len(data) != msg.length:
        raise ProtocolError("wrong_dlc", f"{msg.name}: dlc {len(data)}, expected {msg.length}")
    if check_crc and is_e2e(msg) and data[0] != e2e_crc(frame_id, data):
        raise ProtocolError("bad_crc", f"{msg.name}: CRC 0x{data[0]:02X}, expected 0x{e2e_crc(frame_id, data):02X}")
    raw = msg.decode(bytes(data), decode_choices=False, scaling=False)
    for sig in msg.signals:
        v = raw[sig.name]
        allowed = set(sig.choices) if sig.choices else None
        phys = sig.conversion.raw_to_scaled(v, decode_choices=False)
        out_of_range = (sig.minimum is not None and phys < sig.minimum - 1e-9) or \
                       (sig.maximum is not None and phys > sig.maximum + 1e-9)
        if allowed is not None and v not in allowed:
            out_of_range = True
        if out_of_range:
            raise ProtocolError("out_of_range", f"{msg.name}.{sig.name}: raw {v} outside the DBC range")
    return msg.decode(bytes(data), decode_choices=False, scaling=True)


class CounterStatus(enum.Enum):
    FIRST = "first"
    OK = "ok"
    REPEATED = "repeated"
    JUMP = "jump"


@dataclass(frozen=True)
class E2eStatus:
    crc_ok: bool
    counter: CounterStatus = CounterStatus.FIRST
    lost_frames: int = 0

    @property
    def usable(self) -> bool:
        return self.crc_ok and self.counter is not CounterStatus.REPEATED


class E2eChecker:
    """Receiver-side check of one stream (one frame id), as C++ ``proto::E2eChecker``: a bad CRC
    does not advance the counter history."""

    def __init__(self):
        self.reset()
        self.crc_errors = self.repeated = self.jumps = self.lost_frames = 0

    def reset(self) -> None:
        self._last: int | None = None

    def check(self, frame_id: int, data: bytes | bytearray) -> E2eStatus:
        if not 2 <= len(data) <= 8 or data[0] != e2e_crc(frame_id, data):
            self.crc_errors += 1
            return E2eStatus(crc_ok=False)
        counter = data[1] & 0x0F
        status, lost = CounterStatus.FIRST, 0
        if self._last is not None:
            delta = (counter - self._last) & 0x0F
            if delta == 0:
                status = CounterStatus.REPEATED
                self.repeated += 1
            elif delta == 1:
                status = CounterStatus.OK
            else:
                status, lost = CounterStatus.JUMP, delta - 1
                self.jumps += 1
                self.lost_frames += lost
        self._last = counter
        return E2eStatus(True, status, lost)
