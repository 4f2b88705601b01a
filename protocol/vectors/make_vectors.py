"""Writes protocol/vectors/{can_frames,dds_samples}.yaml: the shared byte-level test vectors.

Run once when the protocol changes (``python protocol/vectors/make_vectors.py`` with
PANOHEAD_BUILD_DIR pointing at a build with the generated Python DDS types), review the diff, and
commit the YAML. The committed YAML is the reference: the C++ (protocol_vectors_test) and Python
(protocol/tests/test_vectors.py) tests BOTH check every vector against their own code, so any
change of bytes on either side fails a test.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from hil.protocol import can as pc  # noqa: E402


def can_vectors():
    db = pc.load_db()
    out = []

    def ok(name, message, signals, counter=None):
        data = pc.encode(db, message, signals, counter)
        msg = db.get_message_by_name(message)
        full = pc.decode(db, msg.frame_id, data)
        full.pop("crc8", None)
        out.append({"name": name, "id": msg.frame_id, "data": data.hex(), "result": "ok",
                    "signals": {k: (float(v) if isinstance(v, float) else int(v)) for k, v in full.items()}})
        return data

    def bad(name, frame_id, data: bytes, result):
        out.append({"name": name, "id": frame_id, "data": bytes(data).hex(), "result": result})

    def recrc(frame_id, data):
        d = bytearray(data)
        d[0] = pc.e2e_crc(frame_id, d)
        return bytes(d)

    ok("estop_active_gpio", "ESTOP", {"active": 1, "source": 1}, counter=5)
    ok("estop_released", "ESTOP", {"active": 0, "source": 0}, counter=15)
    ok("sync_zero", "SYNC", {"step": 0})
    ok("sync_max", "SYNC", {"step": 65535})
    cmd = ok("drive_cmd_typical", "DRIVE_CMD", {"enable_yaw": 1, "enable_a": 1, "enable_b": 1,
                                                "voltage_yaw": 1.5, "voltage_a": -3.0, "voltage_b": 0.36}, counter=1)
    ok("drive_cmd_limits", "DRIVE_CMD", {"enable_yaw": 1, "clear_fault": 1, "voltage_yaw": 24.0,
                                         "voltage_a": -24.0, "voltage_b": 0.012}, counter=15)
    ok("drive_cmd_off", "DRIVE_CMD", {}, counter=0)
    for n in (1, 2, 3):
        ok(f"drive_config_{n}", f"DRIVE_CONFIG_{n}", {"mode": n % 2, "current_limit": [0.0, 2.5, 12.75][n - 1]}, counter=n)
        ok(f"drive_fb_{n}", f"DRIVE_FB_{n}", {"state": n, "stop_pos": n == 2, "stop_neg": n == 3,
                                               "encoder_count": [0, 32768, 65535][n - 1]}, counter=n + 10)
        ok(f"drive_status_{n}", f"DRIVE_STATUS_{n}", {"index_valid": 1, "current": [-32.768, 0.001, 32.767][n - 1],
                                                       "index_latch": 1234 * n, "supply_voltage": [0.0, 24.2, 51.0][n - 1],
                                                       "faults": [0x01, 0x24, 0xFF][n - 1]}, counter=7)
    for n, state in ((0, 5), (1, 0), (2, 127), (3, 4)):
        ok(f"heartbeat_{n}", f"HEARTBEAT_{n}", {"state": state})

    # Invalid frames.
    c = bytearray(cmd)
    c[3] ^= 0x10
    bad("drive_cmd_bad_crc", 0x100, c, "bad_crc")
    bad("drive_cmd_short", 0x100, cmd[:6], "wrong_dlc")
    raw = bytearray(cmd)
    raw[2], raw[3] = 0xD1, (raw[3] & 0xF0) | 0x07  # voltage_yaw raw 2001 (> 2000)
    bad("drive_cmd_voltage_out_of_range", 0x100, recrc(0x100, raw), "out_of_range")
    raw = bytearray(cmd)
    raw[5], raw[6] = 0x00, (raw[6] & 0xF0) | 0x08  # voltage_b raw -2048
    bad("drive_cmd_voltage_min_raw", 0x100, recrc(0x100, raw), "out_of_range")
    es = pc.encode(db, "ESTOP", {"active": 1, "source": 1}, counter=0)
    e = bytearray(es)
    e[1] = (e[1] & 0x1F) | (7 << 5)  # source 7 is not defined
    bad("estop_unknown_source", 0x000, recrc(0x000, e), "out_of_range")
    cfg = bytearray(pc.encode(db, "DRIVE_CONFIG_1", {"mode": 0, "current_limit": 1.0}, counter=0))
    cfg[1] |= 0x20  # mode 2 is not defined
    bad("drive_config_unknown_mode", 0x111, recrc(0x111, cfg), "out_of_range")
    st = bytearray(pc.encode(db, "DRIVE_STATUS_2", {"supply_voltage": 24.0}, counter=0))
    st[6] ^= 0x01  # supply_voltage bit flipped, CRC left as it was
    bad("drive_status_bad_crc", 0x202, st, "bad_crc")
    bad("heartbeat_unknown_state", 0x701, bytes([6]), "out_of_range")
    fb = pc.encode(db, "DRIVE_FB_1", {"encoder_count": 1}, counter=0)
    bad("drive_fb_wrong_node_id", 0x184, fb, "wrong_id")
    bad("drive_fb_crc_of_other_id", 0x182, fb, "bad_crc")  # CRC covers the id

    # E2E counter sequences (one stream each).
    def fb_frame(counter, corrupt=False):
        d = bytearray(pc.encode(db, "DRIVE_FB_2", {"encoder_count": counter * 100}, counter=counter))
        if corrupt:
            d[2] ^= 0x01
        return d.hex()

    seqs = [
        {"name": "wrap_repeat_jump", "id": 0x182,
         "frames": [fb_frame(14), fb_frame(15), fb_frame(0), fb_frame(0), fb_frame(3), fb_frame(4, True), fb_frame(4)],
         "expect": ["first", "ok", "ok", "repeated", "jump:2", "bad_crc", "ok"]},
        {"name": "max_jump", "id": 0x182, "frames": [fb_frame(5), fb_frame(4), fb_frame(5)],
         "expect": ["first", "jump:14", "ok"]},
    ]
    return out, seqs


def dds_vectors():
    from hil.protocol.dds import types as T

    cid = list(bytes.fromhex("0123456789abcdef0123456789abcdef"))

    def hdr(seq, major=T.PROTOCOL_VERSION_MAJOR, minor=T.PROTOCOL_VERSION_MINOR):
        return T.RequestHeader(client_id=cid, sequence_number=seq, version_major=major, version_minor=minor)

    g0 = T.GazeTarget(0.0, 0.0, 0.0, 0.0, 0, 0)
    j0 = T.JointTarget([0.0, 0.0, 0.0], 0.0)
    P = T.Parameter
    samples = [
        ("request_enable", "Request", T.Request(cid, hdr(1), T.REQ_ENABLE, g0, j0, [])),
        ("request_gaze", "Request", T.Request(cid, hdr(2), T.REQ_GAZE_TARGET,
                                              T.GazeTarget(0.5, -0.25, 0.0625, 0.875, 123456789012, 42), j0, [])),
        ("request_joint_boundary", "Request", T.Request(cid, hdr(0xFFFFFFFF), T.REQ_JOINT_TARGET, g0,
                                                        T.JointTarget([math.pi / 2, -0.6981317007977318, 0.5235987755982988], 10.0), [])),
        ("request_set_parameters", "Request", T.Request(cid, hdr(3), T.REQ_SET_PARAMETERS, g0, j0,
                                                        [P("k_roll", 0.5, 0.0, 0.0), P("soft_margin_rad", 0.035, 0.0, 0.0)])),
        ("request_invalid_nan_and_version", "Request", T.Request(cid, hdr(4, major=2, minor=7), 999,
                                                                 T.GazeTarget(math.nan, math.inf, -math.inf, -1.0, -5, 0), j0, [])),
        ("reply_busy", "Reply", T.Reply(cid, 7, T.REQ_ENABLE, T.ResultCode.BUSY, "control is owned by client x",
                                        T.PROTOCOL_VERSION_MAJOR, T.PROTOCOL_VERSION_MINOR, T.Mode.READY, [])),
        ("reply_parameters", "Reply", T.Reply(cid, 8, T.REQ_GET_PARAMETERS, T.ResultCode.OK, "",
                                              1, 0, T.Mode.TRACKING, [P("k_roll", 0.3, 0.0, 1.0)])),
        ("gaze_stream_no_target", "GazeStream", T.GazeStream(cid, hdr(9), False, g0)),
        ("gaze_stream_target", "GazeStream", T.GazeStream(cid, hdr(10), True, T.GazeTarget(-3.0, 1.5, 0.1, 1.0, 1, 2))),
        ("joint_state", "JointState", T.JointState(
            -1, 2**64 - 1,
            [T.JointSample(0.1, -0.2, 0.15, T.LIMIT_SOFT_MAX), T.JointSample(-0.5, 0.0, -0.5, 0),
             T.JointSample(0.0, 1e-9, 0.0, T.LIMIT_HARD_MIN)],
            [T.MotorSample(1.25, -12.0, -123456789), T.MotorSample(0.0, 0.0, 0), T.MotorSample(-0.5, 24.0, 2**40)])),
        ("status_fault", "Status", T.Status(
            5_000_000_000, T.Mode.FAULT, True,
            [T.FaultEntry(3, "drive feedback timeout: yaw", 4_999_000_000), T.FaultEntry(7, "", 0)],
            1000, 2, 5, 1, 0, "panohead 0.1.0", True, cid)),
        ("status_idle", "Status", T.Status(0, T.Mode.DISABLED, False, [], 0, 0, 0, 1, 0, "", False, [0] * 16)),
    ]

    def plain(v):
        if hasattr(v, "__dataclass_fields__"):
            return {k: plain(getattr(v, k)) for k in v.__dataclass_fields__}
        if isinstance(v, list):
            return [plain(x) for x in v]
        if hasattr(v, "name") and hasattr(v, "value") and not isinstance(v, (int, float, str)):
            return v.name
        return v

    return [{"name": n, "type": t, "cdr": s.serialize().hex(), "value": plain(s)} for n, t, s in samples] + [
        {"name": "request_truncated", "type": "Request", "cdr": samples[1][2].serialize().hex()[:80], "invalid": True},
    ]


def main():
    frames, seqs = can_vectors()
    header = ("# GENERATED by protocol/vectors/make_vectors.py, then reviewed and committed: the reference.\n"
              "# Checked by protocol_vectors_test (C++) and protocol/tests/test_vectors.py (Python).\n")
    (HERE / "can_frames.yaml").write_text(header + yaml.safe_dump(
        {"frames": frames, "e2e_sequences": seqs}, sort_keys=False, width=120, default_flow_style=None))
    (HERE / "dds_samples.yaml").write_text(header + "# cdr: serialized payload incl. the 4-byte encapsulation header, without trailing alignment padding\n"
                                           "# (Cyclone C adds it and counts it in the header's option bits; readers accept both).\n" +
                                           yaml.safe_dump({"samples": dds_vectors()}, sort_keys=False, width=120, default_flow_style=None))


if __name__ == "__main__":
    main()
