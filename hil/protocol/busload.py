"""Worst-case CAN bus load of a DBC at its own cycle times (GenMsgCycleTime).

    python -m hil.protocol.busload protocol/can/panohead.dbc --bitrate 1000000 [--max-load-percent 50] [--json]

Frame length with worst-case bit stuffing, classic CAN, 11-bit identifier (Davis, Burns, Bril,
Lukkien 2007, "Controller Area Network (CAN) schedulability analysis: refuted, revisited and
revised", eq. 1 with g = 34 and the 3-bit inter-frame space included):

    bits(n) = 8n + 47 + floor((34 + 8n - 1) / 4)          n = data bytes

(29-bit identifiers: 8n + 67 + floor((54 + 8n - 1) / 4).) Event frames sent "while active" (ESTOP)
count at their cycle time: the budget must hold while they are active. Exit code 1 when the total
exceeds --max-load-percent, 2 on a bad DBC (a frame without a cycle time).
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass

import cantools


def frame_bits(dlc: int, extended: bool = False) -> int:
    if not 0 <= dlc <= 8:
        raise ValueError(f"classic CAN dlc {dlc} outside 0..8")
    if extended:
        return 8 * dlc + 67 + (54 + 8 * dlc - 1) // 4
    return 8 * dlc + 47 + (34 + 8 * dlc - 1) // 4


@dataclass
class FrameLoad:
    id: int
    name: str
    dlc: int
    cycle_ms: float
    bits: int
    bits_per_s: float
    load_percent: float


def bus_load(db, bitrate_bps: int) -> list[FrameLoad]:
    out = []
    for m in sorted(db.messages, key=lambda m: m.frame_id):
        if not m.cycle_time:
            raise ValueError(f"{m.name} (0x{m.frame_id:03X}) has no GenMsgCycleTime")
        bits = frame_bits(m.length, m.is_extended_frame)
        bps = bits * 1000.0 / m.cycle_time
        out.append(FrameLoad(m.frame_id, m.name, m.length, float(m.cycle_time), bits, bps, 100.0 * bps / bitrate_bps))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.protocol.busload", description=__doc__.split("\n\n")[0])
    ap.add_argument("dbc")
    ap.add_argument("--bitrate", type=int, default=1_000_000, help="bit/s (default 1000000)")
    ap.add_argument("--max-load-percent", type=float, default=50.0)
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    a = ap.parse_args(argv)
    if a.bitrate <= 0:
        print("busload: --bitrate must be > 0", file=sys.stderr)
        return 2
    try:
        db = cantools.database.load_file(a.dbc, strict=True)
        loads = bus_load(db, a.bitrate)
    except (OSError, ValueError, cantools.database.UnsupportedDatabaseFormatError) as e:
        print(f"busload: {a.dbc}: {e}", file=sys.stderr)
        return 2
    total = sum(f.load_percent for f in loads)
    ok = total <= a.max_load_percent
    if a.json:
        print(json.dumps({"bitrate_bps": a.bitrate, "frames": [asdict(f) for f in loads],
                          "total_load_percent": total, "max_load_percent": a.max_load_percent, "ok": ok}, indent=1))
    else:
        print(f"{'id':>5}  {'name':<16} {'dlc':>3} {'cycle ms':>8} {'bits':>5} {'bit/s':>9} {'load %':>7}")
        for f in loads:
            print(f"0x{f.id:03X}  {f.name:<16} {f.dlc:>3} {f.cycle_ms:>8g} {f.bits:>5} {f.bits_per_s:>9.0f} {f.load_percent:>7.3f}")
        print(f"total worst-case load at {a.bitrate} bit/s: {total:.2f} % (limit {a.max_load_percent:g} %): "
              f"{'OK' if ok else 'OVER BUDGET'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
