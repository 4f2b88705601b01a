"""Python scripted client <-> C++ responder (panohead_dds_server) over Cyclone DDS on loopback."""
import os
import time

import pytest

from hil.client import testing as H
from hil.protocol import REPO_ROOT

SCRIPTS = REPO_ROOT / "hil" / "scripts"

pytestmark = pytest.mark.skipif(not H.responder_path().exists(),
                                reason=f"{H.responder_path()} not built (cmake --build <dir> --target "
                                       "dds_test_responder panohead_dds_python; set PANOHEAD_BUILD_DIR)")


@pytest.fixture
def server():
    domain = H.random_domain()
    env = H.dds_env()
    proc = H.ServerProcess([str(H.responder_path()), "--domain", str(domain), "--homing-ms", "100"], env)
    yield domain, env
    proc.stop()


@pytest.mark.parametrize("script", ["conformance.yaml", "errors.yaml", "faults.yaml"])
def test_script_passes(server, script):
    domain, env = server
    r = H.run_client(["--domain", str(domain), "run", str(SCRIPTS / script)], env)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "PASSED" in r.stdout


def test_failing_script_reports_first_unmet_expectation(server, tmp_path):
    domain, env = server
    script = tmp_path / "bad.yaml"
    script.write_text("steps:\n  - request: get_parameters\n  - request: enable\n  - request: home\n")
    r = H.run_client(["--domain", str(domain), "run", str(script)], env)
    assert r.returncode == 1
    assert "FAILED at step 2" in r.stdout
    assert "expected OK" in r.stdout and "REJECTED_STATE" in r.stdout and "TAKE_CONTROL" in r.stdout
    assert "step 3" not in r.stdout  # stops at the first unmet expectation


@pytest.mark.parametrize("text,fragment", [
    ("steps:\n  - request: enable\n    expectt: OK\n", "step 1: unknown key(s) ['expectt']"),
    ("steps:\n  - request: fly\n", "unknown request 'fly'"),
    ("steps:\n  - expect_status: {mode: FLYING}\n", "mode 'FLYING'"),
    ("steps: []\n", "non-empty list"),
    ("steps:\n  - request: enable\n    expect: FINE\n", "not a ResultCode"),
])
def test_malformed_script_exits_2(tmp_path, text, fragment):
    script = tmp_path / "bad.yaml"
    script.write_text(text)
    r = H.run_client(["run", str(script)], H.dds_env())
    assert r.returncode == 2
    assert fragment in r.stderr


def test_send_cli(server):
    domain, env = server
    r = H.run_client(["--domain", str(domain), "send", "set_parameters", "k_roll=0.6"], env)
    assert r.returncode == 0, r.stderr
    assert "set_parameters: OK" in r.stdout and "k_roll = 0.6" in r.stdout
    r = H.run_client(["--domain", str(domain), "send", "joint_target", "position_rad=0,3,0"], env)
    assert r.returncode == 1 and "REJECTED_RANGE" in r.stdout
    r = H.run_client(["--domain", str(domain), "send", "status"], env)
    assert r.returncode == 2 and "unknown request" in r.stderr  # 'status' is a subcommand, not a request
    r = H.run_client(["--domain", str(domain), "status"], env)
    assert r.returncode == 0 and "Status(" in r.stdout and "JointState(" in r.stdout


def _client(domain, env):
    # Client in this process: Cyclone reads CYCLONEDDS_URI at participant creation.
    os.environ["CYCLONEDDS_URI"] = env["CYCLONEDDS_URI"]
    from hil.client.client import Client
    c = Client(domain)
    assert c.wait_for_server(10), "no server"
    return c


def test_owner_lost_releases_control(server):
    from hil.protocol.dds import types as T
    domain, env = server
    a = _client(domain, env)
    assert a.request(T.REQ_TAKE_CONTROL).code == T.ResultCode.OK
    b = _client(domain, env)
    assert b.request(T.REQ_TAKE_CONTROL).code == T.ResultCode.BUSY
    a.close()  # vanishes without RELEASE_CONTROL
    assert b.wait_until(lambda c: c.status is not None and not c.status.has_owner, 5), "owner loss not detected"
    assert b.request(T.REQ_TAKE_CONTROL).code == T.ResultCode.OK
    b.close()


def test_gaze_stream_deadline_holds(server):
    from hil.client.client import gaze_target
    from hil.protocol.dds import types as T
    domain, env = server
    c = _client(domain, env)
    for kind in (T.REQ_TAKE_CONTROL, T.REQ_ENABLE, T.REQ_HOME):
        assert c.request(kind).code == T.ResultCode.OK
    assert c.wait_until(lambda cl: cl.status and cl.status.homed and cl.status.mode == T.Mode.READY, 5)
    for _ in range(5):
        c.stream_gaze(gaze_target(0.4, 0.0, 0.0))
        c._pump(0.05)
    assert c.wait_until(lambda cl: cl.status and cl.status.mode == T.Mode.TRACKING, 2), "stream did not start tracking"
    assert c.wait_until(lambda cl: cl.joint_state and abs(cl.joint_state.joints[0].position_rad - 0.4) < 1e-9, 2)
    t0 = time.monotonic()
    # Stream stops: the 500 ms deadline (qos.xml) must bring the neck back to READY (hold).
    assert c.wait_until(lambda cl: cl.status and cl.status.mode == T.Mode.READY, 3), "deadline miss not handled"
    assert time.monotonic() - t0 >= 0.3
    # Client.statuses keeps every status taken, in order: tracking, then the hold's READY.
    modes = [st.mode for st in c.statuses]
    i = modes.index(T.Mode.TRACKING)
    assert T.Mode.READY in modes[i:], modes
    assert [st.stamp_ns for st in c.statuses] == sorted(st.stamp_ns for st in c.statuses)
    # A stream sample from a non-owner is rejected and counted, not applied.
    other = _client(domain, env)
    before = c.status.rejected_stream_samples
    other.stream_gaze(gaze_target(-0.4, 0.0, 0.0))
    assert c.wait_until(lambda cl: cl.status and cl.status.rejected_stream_samples > before, 3)
    assert abs(c.joint_state.joints[0].position_rad - 0.4) < 1e-9
    other.close()
    c.close()
