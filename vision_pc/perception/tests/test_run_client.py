"""`vision_pc run` as the DDS client of the neck (issue #8 item 5), on the real binaries over
Cyclone DDS on loopback (host, no vcan): the protocol's fake neck `dds_test_responder` is the server,
frames come from a renderer spool (case 2 at 640x480) that the test writes the way the renderer
does (PNGs first, the times.csv line last)."""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[3]
BUILD = Path(os.environ.get("PANOHEAD_BUILD_DIR", REPO / "build" / "release"))
if not BUILD.is_absolute():
    BUILD = REPO / BUILD
BIN = BUILD / "vision_pc" / "vision_pc"
RESPONDER = BUILD / "protocol" / "dds_test_responder"
sys.path.insert(0, str(Path(__file__).parent))
os.environ.setdefault("PANOHEAD_BUILD_DIR", str(BUILD))

from hil.client import testing as H  # noqa: E402
from test_cli import scaled_calib  # noqa: E402

pytestmark = pytest.mark.skipif(not (BIN.exists() and RESPONDER.exists()),
                                reason=f"{BIN} or {RESPONDER} not built (targets vision_pc dds_test_responder; "
                                       "set PANOHEAD_BUILD_DIR)")
SOFT_MARGIN_RAD = 0.035  # the responder's soft margin inside the joint ranges
FRAMES = 8


@pytest.fixture(scope="module")
def rendered(tmp_path_factory) -> Path:
    if not (BUILD / "hil" / "render" / "native" / "libpanohead_render.so").exists():
        pytest.skip("renderer native core not built in PANOHEAD_BUILD_DIR (target panohead_render)")
    out = tmp_path_factory.mktemp("render") / "case2"
    env = dict(os.environ, PANOHEAD_BUILD_DIR=str(BUILD))
    r = subprocess.run([sys.executable, "-m", "hil.render", str(REPO / "hil/scenarios/case2_near_mover_far_others.yaml"),
                        "--out", str(out), "--size", "640x480", "--frames", str(FRAMES), "--no-cache"],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def config(tmp_path_factory) -> Path:
    """Shipped config at 640x480; frames stamped on arrival (the responder's clock is CLOCK_MONOTONIC,
    the renderer's stamps are scenario time); short retries so the tests stay short."""
    tmp = tmp_path_factory.mktemp("cfg")
    text = (REPO / "config" / "vision_pc.yaml").read_text()
    for old, new in [("  level: 2 ", "  level: 0 "), ("calib_file: calib/default_rig.yaml", f"calib_file: {scaled_calib(tmp)}"),
                     ("  stamps: source ", "  stamps: arrival "), ("  reconnect_period_ms: 1000 ", "  reconnect_period_ms: 200 "),
                     ("  retry_max_ms: 5000 ", "  retry_max_ms: 1000 ")]:
        assert old in text, old
        text = text.replace(old, new)
    p = tmp / "vision_pc.yaml"
    p.write_text(text)
    return p


def feed(src: Path, dst: Path, period_s: float = 0.0) -> None:
    """Writes src's frames into the spool dst as the renderer does: images, then the times.csv line."""
    for sub in ("cam1", "cam3"):
        (dst / sub).mkdir(parents=True, exist_ok=True)
    lines = (src / "times.csv").read_text().splitlines()
    with open(dst / "times.csv", "a") as times:
        times.write(lines[0] + "\n")
        times.flush()
        for line in lines[1:]:
            name = line.split(",")[0]
            for sub in ("cam1", "cam3"):
                if not (src / sub / f"{name}.png").exists():
                    continue  # a deliberately broken times.csv line: the line alone
                shutil.copy(src / sub / f"{name}.png", dst / sub / f".{name}.tmp")
                os.rename(dst / sub / f".{name}.tmp", dst / sub / f"{name}.png")
            times.write(line + "\n")
            times.flush()
            time.sleep(period_s)


class Vision:
    """`vision_pc run` in the background; its stderr collected by a thread for wait_for()."""

    def __init__(self, config: Path, domain: int, spool: Path, record: Path, env: dict, *extra: str):
        self.lines: list[str] = []
        self.proc = subprocess.Popen([str(BIN), "run", "--config", str(config), "--dds-domain", str(domain), "--spool", str(spool),
                                      "--record", str(record), "--max-frames", str(FRAMES), *extra],
                                     cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stderr:
            self.lines.append(line.rstrip("\n"))

    @property
    def log(self) -> str:
        return "\n".join(self.lines)

    def wait_for(self, text: str, timeout_s: float = 30.0, count: int = 1) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if sum(text in x for x in self.lines) >= count:
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f"vision_pc never logged '{text}' (x{count}); log:\n{self.log}")

    def finish(self, timeout_s: float = 120.0) -> int:
        try:
            rc = self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.terminate()
            rc = self.proc.wait(10)
        self._reader.join(5)
        return rc


def records(path: Path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines()]


def responder(domain: int, env: dict) -> H.ServerProcess:
    return H.ServerProcess([str(RESPONDER), "--domain", str(domain), "--homing-ms", "100"], env)


def stream_count(stderr: str) -> int:
    """`responder: ... stream=N ...` printed by the responder on exit."""
    tail = [x for x in stderr.splitlines() if x.startswith("responder: requests=")]
    assert tail, stderr
    return int(tail[-1].split("stream=")[1].split()[0])


@pytest.fixture
def dds(monkeypatch):
    domain, env = H.random_domain(), H.dds_env()
    monkeypatch.setenv("CYCLONEDDS_URI", env["CYCLONEDDS_URI"])  # for the in-process hil.client
    return domain, env


def clamp(v, lo, hi):
    return min(max(v, lo), hi)


def test_run_takes_control_streams_base_frame_gaze_and_records_every_frame(rendered, config, dds, tmp_path):
    from hil.client.client import Client
    domain, env = dds
    server = responder(domain, env)
    spool, rec, video = tmp_path / "spool", tmp_path / "rec.jsonl", tmp_path / "annotated.avi"
    cfg = tmp_path / "vision_pc.yaml"
    cfg.write_text(config.read_text().replace('  annotated_video: "" ', f'  annotated_video: "{video}" '))
    try:
        vision = Vision(cfg, domain, spool, rec, env)
        vision.wait_for("streaming gaze targets")  # TAKE_CONTROL, ENABLE, HOME done before any frame
        feed(rendered, spool)
        assert vision.finish() == 0, vision.log
        with Client(domain) as probe:
            assert probe.wait_for_server(10), "responder not seen by the probe client"
            js = probe.wait_until(lambda c: c.joint_state, 5)
    finally:
        stream = stream_count(server.stop())
    log = vision.log
    assert "control taken" in log and "RELEASE_CONTROL: OK" in log, log
    assert video.read_bytes()[:4] == b"RIFF" and video.stat().st_size > 10_000  # MJPG AVI with the frames
    lines = records(rec)
    names = [x.split(",")[0] for x in (rendered / "times.csv").read_text().splitlines()[1:]]
    assert [x["frame"] for x in lines] == names  # one flushed line per frame, in order
    sent = [x for x in lines if x["sent"]]
    assert len(sent) == FRAMES, log  # streaming from the first frame: every frame has a pose
    assert stream == len(sent)  # loopback: every best-effort sample arrived
    targets = [x for x in sent if x["gaze"] is not None]
    assert targets, "no frame of case 2 produced a target"
    for x in targets:
        assert x["gaze"]["target_id"] == x["target"]
        assert -math.pi <= x["gaze"]["azimuth_rad"] <= math.pi and 0.0 <= x["gaze"]["confidence"] <= 1.0
    # The responder jumps to the (clamped) target: the head now looks where the last target said.
    last = targets[-1]["gaze"]
    assert js.joints[0].position_rad == pytest.approx(clamp(last["azimuth_rad"], -math.pi / 2 + SOFT_MARGIN_RAD,
                                                            math.pi / 2 - SOFT_MARGIN_RAD), abs=1e-8)
    assert js.joints[1].position_rad == pytest.approx(clamp(last["elevation_rad"], -0.6981317007977318 + SOFT_MARGIN_RAD,
                                                            0.6981317007977318 - SOFT_MARGIN_RAD), abs=1e-8)


def test_server_absent_at_start_then_started_connects(rendered, config, dds, tmp_path):
    domain, env = dds
    spool, rec = tmp_path / "spool", tmp_path / "rec.jsonl"
    vision = Vision(config, domain, spool, rec, env)
    server = None
    try:
        vision.wait_for("neck controller not found on DDS domain", count=2)  # retried, still running
        assert vision.proc.poll() is None, vision.log
        server = responder(domain, env)
        vision.wait_for("streaming gaze targets")
        feed(rendered, spool)
        assert vision.finish() == 0, vision.log
    finally:
        stream = stream_count(server.stop()) if server else 0
    assert "neck controller found" in vision.log and "control taken" in vision.log
    assert len(records(rec)) == FRAMES and stream == sum(x["sent"] for x in records(rec)) > 0


def test_busy_while_another_client_owns_control_then_takes_over(rendered, config, dds, tmp_path):
    from hil.client.client import Client
    from hil.protocol.dds import types as T
    domain, env = dds
    server = responder(domain, env)
    spool, rec = tmp_path / "spool", tmp_path / "rec.jsonl"
    try:
        with Client(domain) as other:
            assert other.wait_for_server(10)
            assert other.request(T.REQ_TAKE_CONTROL).code == T.ResultCode.OK
            vision = Vision(config, domain, spool, rec, env)
            vision.wait_for("neck busy: another client owns control", count=2)  # refused, retried, alive
            assert vision.proc.poll() is None and "control taken" not in vision.log, vision.log
            assert other.request(T.REQ_RELEASE_CONTROL).code == T.ResultCode.OK
            vision.wait_for("streaming gaze targets")
            feed(rendered, spool)
            assert vision.finish() == 0, vision.log
    finally:
        server.stop()
    assert len(records(rec)) == FRAMES and all(x["sent"] for x in records(rec))


def test_server_restart_is_detected_and_control_retaken(rendered, config, dds, tmp_path):
    domain, env = dds
    spool, rec = tmp_path / "spool", tmp_path / "rec.jsonl"
    server = responder(domain, env)
    vision = Vision(config, domain, spool, rec, env)
    try:
        vision.wait_for("streaming gaze targets")
        server.stop()
        vision.wait_for("neck controller gone")
        server = responder(domain, env)
        vision.wait_for("control taken", count=2)
        vision.wait_for("streaming gaze targets", count=2)
        feed(rendered, spool)
        assert vision.finish() == 0, vision.log
    finally:
        stream = stream_count(server.stop())
    assert stream == FRAMES and all(x["sent"] for x in records(rec))


@pytest.mark.parametrize("auto_reset", [False, True])
def test_fault_stops_streaming_logs_the_fault_and_optionally_resets(rendered, config, dds, tmp_path, auto_reset):
    from hil.client.client import Client
    from hil.protocol.dds import types as T
    domain, env = dds
    cfg = tmp_path / "vision_pc.yaml"
    cfg.write_text(config.read_text().replace("  auto_reset_fault: false ", f"  auto_reset_fault: {str(auto_reset).lower()} "))
    spool, rec = tmp_path / "spool", tmp_path / "rec.jsonl"
    server = responder(domain, env)
    try:
        with Client(domain) as other:  # owns control first: puts the neck in FAULT, then hands over
            assert other.wait_for_server(10)
            assert other.request(T.REQ_TAKE_CONTROL).code == T.ResultCode.OK
            assert other.request(T.REQ_SET_PARAMETERS, parameters=[("test_inject_fault", 1.0)]).code == T.ResultCode.OK
            vision = Vision(cfg, domain, spool, rec, env)
            vision.wait_for("neck busy")
            assert other.request(T.REQ_RELEASE_CONTROL).code == T.ResultCode.OK
        vision.wait_for("neck in FAULT: 1: test_inject_fault: injected by a client; stopped streaming")
        if auto_reset:
            vision.wait_for("RESET_FAULT: OK")
            vision.wait_for("streaming gaze targets")
        else:
            time.sleep(1.0)  # several status periods: it must stay out of streaming, nothing reset
            assert "RESET_FAULT" not in vision.log and "streaming gaze targets" not in vision.log, vision.log
        feed(rendered, spool)
        assert vision.finish() == 0, vision.log
    finally:
        stream = stream_count(server.stop())
    sent = [x["sent"] for x in records(rec)]
    assert len(sent) == FRAMES and (all(sent) if auto_reset else not any(sent)), vision.log
    assert stream == sum(sent)


NECK = BUILD / "neck_controller" / "neck_controller"


@pytest.mark.skipif(not NECK.exists(), reason=f"{NECK} not built (target neck_controller)")
def test_streams_to_the_real_neck_controller_which_tracks(rendered, config, dds, tmp_path):
    """Renderer frames in, gaze targets out, the real neck_controller (--backend sim: in-process plant)
    homing, then TRACKING and turning toward the target."""
    from hil.client.client import Client
    from hil.protocol.dds import types as T
    domain, env = dds
    neck = subprocess.Popen([str(NECK), "--config", str(REPO / "config" / "neck_controller.yaml"), "--backend", "sim",
                             "--dds-domain", str(domain), "--status-every", "0"],
                            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    spool, rec = tmp_path / "spool", tmp_path / "rec.jsonl"
    try:
        vision = Vision(config, domain, spool, rec, env)
        vision.wait_for("streaming gaze targets", timeout_s=120)  # after the neck's real homing sequence
        feeder = threading.Thread(target=feed, args=(rendered, spool, 0.2))
        with Client(domain) as probe:
            assert probe.wait_for_server(10)
            yaw_start = probe.wait_until(lambda c: c.joint_state, 5).joints[0].position_rad
            feeder.start()
            modes, yaws, yaw_targets = set(), [], []

            def pump(seconds: float) -> None:
                probe.wait_until(lambda c: None, seconds)  # pumps samples
                if probe.status is not None:
                    modes.add(probe.status.mode)
                if probe.joint_state is not None:
                    yaws.append(probe.joint_state.joints[0].position_rad)
                    yaw_targets.append(probe.joint_state.joints[0].target_rad)

            while (feeder.is_alive() or vision.proc.poll() is None) and len(yaws) <= 2000:
                pump(0.05)
            feeder.join()
            assert vision.finish() == 0, vision.log
            pump(0.5)  # the joint states that follow the last gaze sample
    finally:
        neck.terminate()
        out = neck.communicate(timeout=20)[0]
    sent = [x for x in records(rec) if x["sent"]]
    assert len(sent) == FRAMES, vision.log + out
    assert T.Mode.TRACKING in modes, (modes, out)
    targets = [x["gaze"]["azimuth_rad"] for x in sent if x["gaze"]]
    assert targets and yaws
    # The rendered head does not follow the neck (the renderer runs open loop here), so the chosen
    # target may change between frames and the jerk-limited neck may reverse on the way: how far it
    # got depends on timing. What does not: the neck answered the stream — its trajectory goal
    # (JointState target_rad) left zero, the yaw moved off its start, and it stayed inside the span
    # of the (soft-limit clamped) targets it was sent.
    neck_cfg = yaml.safe_load((REPO / "config" / "neck_controller.yaml").read_text())["limits"]
    yaw_soft_rad = math.radians(neck_cfg["yaw_range_deg"] - neck_cfg["soft_margin_deg"][0])
    assert max(abs(t) for t in yaw_targets) > 0.05, (yaw_targets[-1], targets)
    assert max(abs(y - yaw_start) for y in yaws) > 0.01, (yaw_start, yaws[-1], targets)
    span = [max(-yaw_soft_rad, min(yaw_soft_rad, t)) for t in targets] + [yaw_start]
    assert min(span) - 0.05 <= yaws[-1] <= max(span) + 0.05, (yaw_start, yaws[-1], targets)


def test_stale_joint_state_sends_nothing(rendered, config, dds, tmp_path):
    """stamps: source = the renderer's scenario time (0..1.2 s), far from the responder's
    CLOCK_MONOTONIC joint states: no pose within joint_state_max_age_ms -> no gaze sample at all."""
    domain, env = dds
    cfg = tmp_path / "vision_pc.yaml"
    cfg.write_text(config.read_text().replace("  stamps: arrival ", "  stamps: source "))
    spool, rec = tmp_path / "spool", tmp_path / "rec.jsonl"
    server = responder(domain, env)
    try:
        vision = Vision(cfg, domain, spool, rec, env)
        vision.wait_for("streaming gaze targets")
        feed(rendered, spool)
        assert vision.finish() == 0, vision.log
    finally:
        stream = stream_count(server.stop())
    lines = records(rec)
    assert len(lines) == FRAMES and not any(x["sent"] for x in lines) and all(x["pose"] is None for x in lines)
    assert stream == 0 and "no joint state within joint_state_max_age_ms" in vision.log


def test_corrupt_frame_and_malformed_times_line_are_reported_and_skipped(rendered, config, dds, tmp_path):
    domain, env = dds
    src = tmp_path / "src"
    shutil.copytree(rendered, src, ignore=shutil.ignore_patterns("masks", "gt"))
    (src / "cam3" / "000002.png").write_bytes(b"not a png")
    times = (src / "times.csv").read_text().splitlines()
    (src / "times.csv").write_text("\n".join(times[:4] + ["000009,not-a-number"] + times[4:]) + "\n")
    spool, rec = tmp_path / "spool", tmp_path / "rec.jsonl"
    server = responder(domain, env)
    try:
        vision = Vision(config, domain, spool, rec, env)  # --max-frames 8 counts the skipped one
        vision.wait_for("streaming gaze targets")
        feed(src, spool)
        assert vision.finish() == 0, vision.log
    finally:
        server.stop()
    log = vision.log
    assert "frame 000002: cannot decode" in log and "times.csv line 5: malformed '000009,not-a-number'" in log, log
    frames = [x["frame"] for x in records(rec)]
    assert "000002" not in frames and len(frames) == FRAMES - 1


def test_image_sequence_without_a_neck_processes_every_frame_and_sends_nothing(rendered, config, dds, tmp_path):
    """cam1/cam3 PNG directories (times.csv in their parent), paced at fps; no server on the domain:
    every frame is processed and recorded, nothing is sent, the run ends with the sequence."""
    domain, env = dds
    cfg = tmp_path / "vision_pc.yaml"
    cfg.write_text(config.read_text().replace("  cam1: /dev/video0 ", f"  cam1: {rendered / 'cam1'} ")
                   .replace("  cam3: /dev/video1 ", f"  cam3: {rendered / 'cam3'} "))
    rec = tmp_path / "rec.jsonl"
    r = subprocess.run([str(BIN), "run", "--config", str(cfg), "--dds-domain", str(domain), "--record", str(rec)],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"image sequence, {FRAMES} frame pairs" in r.stderr and "stopped (end of the image sequence)" in r.stderr, r.stderr
    assert "neck controller not found on DDS domain" in r.stderr
    lines = records(rec)
    assert len(lines) == FRAMES and not any(x["sent"] for x in lines) and all(x["link"] == "waiting_server" for x in lines)
