"""A minimal lockstep CAN controller for sim_motor tests (python-can + the DBC via hil.protocol.can).

Step n (SPEC §7): ``command(...)`` sends DRIVE_CMD, ``sync()`` sends SYNC(n) and waits for the
DRIVE_FB frames of step n; every frame received is kept in ``frames`` with the step it belongs to.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import can

from hil.protocol import can as pc

FB_IDS = {pc.DRIVE_FB_BASE + n: n - 1 for n in (1, 2, 3)}  # id -> drive index


@dataclass
class Rx:
    step: int       # the SYNC step whose processing produced the frame (-1: before the first SYNC)
    id: int
    data: bytes


class LockstepController:
    def __init__(self, bus: can.BusABC, step_timeout_s: float = 2.0):
        self.bus = bus
        self.db = pc.load_db()
        self.step = 0
        self.counter = 0
        self.cfg_counter = [0, 0, 0]
        self.frames: list[Rx] = []
        self.step_timeout_s = step_timeout_s
        self.last_cmd: bytes | None = None
        self._cmd_cache: dict[tuple, bytes] = {}  # encoding is the slow part in an emulated VM
        self._sync_cache: dict[int, bytes] = {}

    def send(self, frame_id: int, data: bytes) -> None:
        self.bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))

    def command(self, enable=(True, True, True), volts=(0.0, 0.0, 0.0), clear_fault=False) -> bytes:
        key = (tuple(bool(e) for e in enable), tuple(volts), bool(clear_fault), self.counter)
        data = self._cmd_cache.get(key)
        if data is None:
            data = pc.encode(self.db, "DRIVE_CMD", {
                "enable_yaw": int(enable[0]), "enable_a": int(enable[1]), "enable_b": int(enable[2]),
                "clear_fault": int(clear_fault), "voltage_yaw": volts[0], "voltage_a": volts[1], "voltage_b": volts[2],
            }, counter=self.counter)
            if len(self._cmd_cache) < 4096:
                self._cmd_cache[key] = data
        self.counter = pc.next_counter(self.counter)
        self.send(pc.DRIVE_CMD_ID, data)
        self.last_cmd = data
        return data

    def config(self, drive: int, mode: int = 0, current_limit_a: float = 2.0) -> None:
        name = f"DRIVE_CONFIG_{drive + 1}"
        data = pc.encode(self.db, name, {"mode": mode, "current_limit": current_limit_a}, counter=self.cfg_counter[drive])
        self.cfg_counter[drive] = pc.next_counter(self.cfg_counter[drive])
        self.send(pc.DRIVE_CONFIG_BASE + drive + 1, data)

    def _receive(self, timeout_s: float, step: int | None = None):
        msg = self.bus.recv(timeout_s)
        if msg is not None and not msg.is_error_frame:
            self.frames.append(Rx(self.step - 1 if step is None else step, msg.arbitration_id, bytes(msg.data)))
            return self.frames[-1]
        return None

    def drain(self, quiet_s: float = 0.0, max_frames: int | None = None) -> None:
        """Collects every frame already received (and, with quiet_s, until the bus is quiet that
        long), at most max_frames (a real-time sim never goes quiet)."""
        n = 0
        while (max_frames is None or n < max_frames) and self._receive(quiet_s) is not None:
            n += 1

    def sync(self, expect=(0, 1, 2)) -> list[Rx]:
        """SYNC(step); waits for DRIVE_FB of the drives in ``expect``; returns this step's frames so far."""
        self.drain()
        n = self.step & 0xFFFF
        if n not in self._sync_cache:
            self._sync_cache[n] = pc.encode(self.db, "SYNC", {"step": n})
        self.send(pc.SYNC_ID, self._sync_cache[n])
        self.step += 1
        first = len(self.frames)
        missing = set(expect)
        seen_fb = False
        deadline = time.monotonic() + self.step_timeout_s
        while missing:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"step {self.step - 1}: no DRIVE_FB from drives {sorted(missing)}")
            # sim_motor sends a step's DRIVE_FB first: anything before them is the previous step's tail.
            rx = self._receive(left, None if seen_fb else self.step - 2)
            if rx is not None and rx.id in FB_IDS:
                seen_fb = True
                rx.step = self.step - 1
                missing.discard(FB_IDS[rx.id])
        return [rx for rx in self.frames[first:] if rx.step == self.step - 1]

    def run(self, steps: int, enable=(True, True, True), volts=(0.0, 0.0, 0.0), expect=(0, 1, 2)) -> None:
        for _ in range(steps):
            self.command(enable, volts)
            self.sync(expect)

    def decoded(self, frame_id: int, since: int = 0) -> list[dict]:
        """Decoded frames of one id (bad CRC ones skipped) from step ``since`` on."""
        out = []
        for rx in self.frames:
            if rx.id == frame_id and rx.step >= since:
                try:
                    out.append(pc.decode(self.db, rx.id, rx.data))
                except pc.ProtocolError:
                    pass
        return out

    def count(self, frame_id: int, since: int = 0) -> int:
        return sum(1 for rx in self.frames if rx.id == frame_id and rx.step >= since)
