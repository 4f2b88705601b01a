"""The DBC against the contract of docs/can_bus_design.md, and the Python E2E helpers."""
import math

import pytest

from hil.protocol import can as pc

# (id, name, senders, dlc, cycle ms) straight from the contract table.
CONTRACT = [
    (0x000, "ESTOP", {"ESTOP", "CTRL"}, 2, 100),
    (0x080, "SYNC", {"CTRL"}, 2, 1),
    (0x100, "DRIVE_CMD", {"CTRL"}, 7, 1),
    *[(0x110 + n, f"DRIVE_CONFIG_{n}", {"CTRL"}, 3, 100) for n in (1, 2, 3)],
    *[(0x180 + n, f"DRIVE_FB_{n}", {["", "YAW", "MOTA", "MOTB"][n]}, 4, 1) for n in (1, 2, 3)],
    *[(0x200 + n, f"DRIVE_STATUS_{n}", {["", "YAW", "MOTA", "MOTB"][n]}, 8, 100) for n in (1, 2, 3)],
    *[(0x700 + n, f"HEARTBEAT_{n}", {["CTRL", "YAW", "MOTA", "MOTB"][n]}, 1, 100) for n in (0, 1, 2, 3)],
]


@pytest.fixture(scope="module")
def db():
    return pc.load_db()


def test_nodes(db):
    assert [n.name for n in db.nodes] == ["CTRL", "YAW", "MOTA", "MOTB", "ESTOP"]


@pytest.mark.parametrize("frame_id,name,senders,dlc,cycle_ms", CONTRACT)
def test_message_matches_contract(db, frame_id, name, senders, dlc, cycle_ms):
    m = db.get_message_by_frame_id(frame_id)
    assert m.name == name
    assert not m.is_extended_frame
    assert set(m.senders) == senders
    assert m.length == dlc
    assert m.cycle_time == cycle_ms
    assert pc.is_e2e(m) == (not name.startswith(("SYNC", "HEARTBEAT")))
    for s in m.signals:
        assert s.byte_order == "little_endian"
        assert s.minimum is not None and s.maximum is not None, f"{name}.{s.name} has no range"
    if pc.is_e2e(m):
        crc, ctr = m.get_signal_by_name("crc8"), m.get_signal_by_name("counter")
        assert (crc.start, crc.length, ctr.start, ctr.length) == (0, 8, 8, 4)


def test_no_extra_messages(db):
    assert sorted(m.frame_id for m in db.messages) == sorted(c[0] for c in CONTRACT)


def test_units_and_scales(db):
    cmd = db.get_message_by_name("DRIVE_CMD")
    for sig in ("voltage_yaw", "voltage_a", "voltage_b"):
        s = cmd.get_signal_by_name(sig)
        assert (s.length, s.is_signed, s.scale, s.unit, s.minimum, s.maximum) == (12, True, 0.012, "V", -24, 24)
    st = db.get_message_by_name("DRIVE_STATUS_2")
    assert (st.get_signal_by_name("current").scale, st.get_signal_by_name("current").unit) == (0.001, "A")
    assert st.get_signal_by_name("supply_voltage").scale == 0.2
    cfg = db.get_message_by_name("DRIVE_CONFIG_3")
    assert (cfg.get_signal_by_name("current_limit").scale, cfg.get_signal_by_name("current_limit").maximum) == (0.05, 12.75)


def test_crc_check_value():
    assert pc.crc8_sae_j1850(b"123456789") == 0x4B


def test_encode_decode_drive_cmd(db):
    data = pc.encode(db, "DRIVE_CMD", {"enable_yaw": 1, "enable_b": 1, "voltage_yaw": -24.0,
                                       "voltage_a": 12.0, "voltage_b": 0.012}, counter=1)
    # Layout worked out by hand from the contract (see the C++ DriveCmd.LayoutMatchesContract).
    assert data[1:] == bytes([0x51, 0x30, 0x88, 0x3E, 0x01, 0x00])
    assert data[0] == pc.e2e_crc(0x100, data)
    back = pc.decode(db, 0x100, data)
    assert math.isclose(back["voltage_a"], 12.0) and back["enable_b"] == 1


@pytest.mark.parametrize("value", [24.02, -25.0, float("nan"), float("inf")])
def test_encode_refuses_out_of_range(db, value):
    with pytest.raises(pc.ProtocolError) as e:
        pc.encode(db, "DRIVE_CMD", {"voltage_a": value}, counter=0)
    assert e.value.kind == "out_of_range"


def test_decode_errors(db):
    data = bytearray(pc.encode(db, "DRIVE_FB_2", {"encoder_count": 0xBEEF, "state": 1}, counter=3))
    with pytest.raises(pc.ProtocolError, match="wrong_dlc"):
        pc.decode(db, 0x182, data[:3])
    with pytest.raises(pc.ProtocolError, match="wrong_id"):
        pc.decode(db, 0x184, data)
    data[3] ^= 1
    with pytest.raises(pc.ProtocolError, match="bad_crc"):
        pc.decode(db, 0x182, data)
    hb = bytes([6])
    with pytest.raises(pc.ProtocolError, match="out_of_range"):
        pc.decode(db, 0x701, hb)


def test_e2e_checker_sequence(db):
    def fb(c):
        return pc.encode(db, "DRIVE_FB_1", {}, counter=c)
    chk = pc.E2eChecker()
    assert chk.check(0x181, fb(14)).counter is pc.CounterStatus.FIRST
    assert chk.check(0x181, fb(15)).counter is pc.CounterStatus.OK
    assert chk.check(0x181, fb(0)).counter is pc.CounterStatus.OK
    rep = chk.check(0x181, fb(0))
    assert rep.counter is pc.CounterStatus.REPEATED and not rep.usable
    jump = chk.check(0x181, fb(3))
    assert (jump.counter, jump.lost_frames) == (pc.CounterStatus.JUMP, 2)
    bad = bytearray(fb(4))
    bad[2] ^= 0x80
    assert not chk.check(0x181, bad).crc_ok
    assert chk.check(0x181, fb(4)).counter is pc.CounterStatus.OK
    assert (chk.crc_errors, chk.repeated, chk.jumps, chk.lost_frames) == (1, 1, 1, 2)
