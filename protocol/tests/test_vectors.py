"""Python side of the shared vectors (protocol/vectors/*.yaml); the C++ side is protocol_vectors_test."""
import math

import pytest
import yaml

from hil.protocol import REPO_ROOT
from hil.protocol import can as pc

VEC = REPO_ROOT / "protocol" / "vectors"
CAN = yaml.safe_load((VEC / "can_frames.yaml").read_text())
DDS = yaml.safe_load((VEC / "dds_samples.yaml").read_text())


@pytest.fixture(scope="module")
def db():
    return pc.load_db()


def test_vector_set_covers_every_message_and_error(db):
    ids = {f["id"] for f in CAN["frames"] if f["result"] == "ok"}
    assert ids == {m.frame_id for m in db.messages}
    assert {f["result"] for f in CAN["frames"]} == {"ok", "bad_crc", "wrong_dlc", "out_of_range", "wrong_id"}
    assert {s["type"] for s in DDS["samples"]} == {"Request", "Reply", "GazeStream", "JointState", "Status"}


@pytest.mark.parametrize("vec", CAN["frames"], ids=lambda v: v["name"])
def test_can_frame(db, vec):
    data = bytes.fromhex(vec["data"])
    if vec["result"] != "ok":
        with pytest.raises(pc.ProtocolError) as e:
            pc.decode(db, vec["id"], data)
        assert e.value.kind == vec["result"]
        return
    got = pc.decode(db, vec["id"], data)
    for name, want in vec["signals"].items():
        assert math.isclose(got[name], want, rel_tol=0, abs_tol=1e-9), name
    msg = db.get_message_by_frame_id(vec["id"])
    signals = dict(vec["signals"])
    counter = signals.pop("counter", None)
    assert pc.encode(db, msg.name, signals, counter) == data


@pytest.mark.parametrize("seq", CAN["e2e_sequences"], ids=lambda v: v["name"])
def test_e2e_sequence(seq):
    chk = pc.E2eChecker()
    for frame, want in zip(seq["frames"], seq["expect"], strict=True):
        st = chk.check(seq["id"], bytes.fromhex(frame))
        if want == "bad_crc":
            assert not st.crc_ok
            continue
        assert st.crc_ok
        kind, _, lost = want.partition(":")
        assert st.counter.value == kind
        assert st.lost_frames == (int(lost) if lost else 0)


def _plain(v):
    if hasattr(v, "__dataclass_fields__"):
        return {k: _plain(getattr(v, k)) for k in v.__dataclass_fields__}
    if isinstance(v, (list, bytes)):
        return [_plain(x) for x in v]
    if hasattr(v, "name") and hasattr(v, "value") and not isinstance(v, (int, float, str)):
        return v.name
    return v


def _same(a, b, path="value"):
    if isinstance(b, dict):
        assert isinstance(a, dict) and set(a) == set(b), path
        for k in b:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(b, list):
        assert isinstance(a, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{i}]")
    elif isinstance(b, float) and math.isnan(b):
        assert isinstance(a, float) and math.isnan(a), path
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


@pytest.mark.parametrize("vec", DDS["samples"], ids=lambda v: v["name"])
def test_dds_sample(vec):
    from hil.protocol.dds import types as T
    typ = getattr(T, vec["type"])
    cdr = bytes.fromhex(vec["cdr"])
    if vec.get("invalid"):
        with pytest.raises(Exception):
            typ.deserialize(cdr)
        return
    sample = typ.deserialize(cdr)
    _same(_plain(sample), vec["value"])
    assert sample.serialize() == cdr
