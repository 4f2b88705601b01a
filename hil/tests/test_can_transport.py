"""First HIL suite (issue #2): python-can on vcan0 talks both ways with the C++ SocketCAN CanBus
(the can_peer tool), candump sees the traffic, and missing or down interfaces give clear errors.

Transport-generic tests run over every python-can transport (see conftest.CAN_TRANSPORTS); the
tests that involve the C++ peer or can-utils need the kernel stack and are marked vcan."""
from __future__ import annotations

import subprocess
import time

import can
import pytest

from hil import testing


def open_bus(transport: str) -> can.BusABC:
    return can.Bus(interface=transport, channel="vcan0", receive_own_messages=False)


def test_transport_delivers_frames_between_two_buses(can_transport):
    with open_bus(can_transport) as a, open_bus(can_transport) as b:
        sent = [can.Message(arbitration_id=0x100 + i, data=bytes([i, 0xAA, 0x55]), is_extended_id=False) for i in range(5)]
        for m in sent:
            a.send(m)
        got = [b.recv(timeout=2.0) for _ in sent]
        assert all(g is not None for g in got), "a frame was lost"
        assert [(g.arbitration_id, bytes(g.data)) for g in got] == [(m.arbitration_id, bytes(m.data)) for m in sent]
        assert a.recv(timeout=0.05) is None, "sender received its own frame"


def test_transport_extended_ids_and_empty_payload(can_transport):
    with open_bus(can_transport) as a, open_bus(can_transport) as b:
        a.send(can.Message(arbitration_id=0x1ABCDEF0, data=b"", is_extended_id=True))
        g = b.recv(timeout=2.0)
        assert g is not None and g.is_extended_id and g.arbitration_id == 0x1ABCDEF0 and g.dlc == 0


def _peer(*args: str) -> list[str]:
    return [str(testing.binary("protocol/can_peer")), *args]


@pytest.mark.vcan
def test_python_to_cpp_and_back(require_vcan0):
    """python-can sends, the C++ SocketCanBus echoes with id+1: both directions over the kernel."""
    peer = subprocess.Popen(_peer("echo", "--can", "vcan0", "--count", "3", "--timeout-ms", "20000"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with can.Bus(interface="socketcan", channel="vcan0") as bus:
            time.sleep(0.5)  # let the peer bind before the first frame (slow emulated VM)
            replies = []
            for i in range(3):
                bus.send(can.Message(arbitration_id=0x120 + i, data=bytes([0xDE, 0xAD, i]), is_extended_id=False))
                deadline = time.monotonic() + 10
                while time.monotonic() < deadline:
                    r = bus.recv(timeout=1.0)
                    if r is not None and r.arbitration_id == 0x121 + i:
                        replies.append(r)
                        break
            assert [bytes(r.data) for r in replies] == [bytes([0xDE, 0xAD, i]) for i in range(3)]
        out, err = peer.communicate(timeout=20)
        assert peer.returncode == 0, err
        lines = out.strip().splitlines()
        assert lines == [f"{0x120 + i:03X} [3] DE AD {i:02X} stamp=kernel" for i in range(3)]
    finally:
        if peer.poll() is None:
            peer.kill()
            peer.wait()


@pytest.mark.vcan
def test_cpp_send_seen_by_python_and_candump(require_vcan0):
    dump = subprocess.Popen(["candump", "-L", "-n", "2", "vcan0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with can.Bus(interface="socketcan", channel="vcan0") as bus:
            time.sleep(0.5)
            r = testing.run(_peer("send", "--can", "vcan0", "--id", "0x7FF", "--data", "0102030405060708", "--count", "2"), timeout_s=20)
            assert r.returncode == 0, r.stderr
            got = [bus.recv(timeout=5.0) for _ in range(2)]
        assert all(g is not None and g.arbitration_id == 0x7FF and bytes(g.data) == bytes(range(1, 9)) for g in got)
        out, _ = dump.communicate(timeout=20)
        lines = out.strip().splitlines()
        assert len(lines) == 2 and all(line.endswith("vcan0 7FF#0102030405060708") for line in lines), lines
    finally:
        if dump.poll() is None:
            dump.kill()
            dump.wait()


@pytest.mark.vcan
def test_cpp_filter_passes_only_matching_ids(require_vcan0):
    peer = subprocess.Popen(_peer("recv", "--can", "vcan0", "--count", "1", "--filter", "0x180:0x7F0", "--timeout-ms", "20000"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(0.5)
        with can.Bus(interface="socketcan", channel="vcan0") as bus:
            bus.send(can.Message(arbitration_id=0x200, data=b"\x01", is_extended_id=False))
            bus.send(can.Message(arbitration_id=0x183, data=b"\x02", is_extended_id=False))
        out, err = peer.communicate(timeout=20)
        assert peer.returncode == 0, err
        assert out.strip() == "183 [1] 02 stamp=kernel"
    finally:
        if peer.poll() is None:
            peer.kill()
            peer.wait()


@pytest.mark.vcan
def test_missing_interface_is_a_clear_error(require_vcan0):
    r = testing.run(_peer("recv", "--can", "vcan9", "--timeout-ms", "100"))
    assert r.returncode == 2
    assert "vcan9" in r.stderr and "no such network interface" in r.stderr
    with pytest.raises(OSError):
        can.Bus(interface="socketcan", channel="vcan9")


@pytest.mark.vcan
def test_interface_down_is_a_clear_error(require_vcan0):
    if not testing.interface_exists("vcan1"):
        pytest.skip("vcan1 does not exist: ci/vcan-run creates vcan0 and vcan1")
    subprocess.run(["ip", "link", "set", "vcan1", "down"], check=True)
    try:
        r = testing.run(_peer("recv", "--can", "vcan1", "--timeout-ms", "100"))
        assert r.returncode == 2
        assert "vcan1" in r.stderr and "interface is down" in r.stderr
    finally:
        subprocess.run(["ip", "link", "set", "vcan1", "up"], check=True)


def test_host_without_can_support_says_so():
    """On a kernel without CAN the C++ backend names the reason instead of failing obscurely."""
    if testing.kernel_has_can():
        pytest.skip("this kernel has CAN support; the no-CAN message cannot occur here")
    r = testing.run(_peer("recv", "--can", "vcan0", "--timeout-ms", "100"))
    assert r.returncode == 2
    assert "vcan0" in r.stderr and "no CAN support" in r.stderr and "ci/vcan-run" in r.stderr
