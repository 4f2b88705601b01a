"""`vision_pc run` sources (issue #8 item 1) and its outputs, on the real binary: video files read with
OpenCV VideoCapture (written here with cv::VideoWriter from rendered frames by perception_video_tool,
since this Python has no OpenCV), pairing by timestamp with skipped frames counted, clear exit-2
errors for missing/invalid sources, the annotated video read back with VideoCapture, and the frame
loop running on while a request to the neck is unanswered (non-blocking client)."""
from __future__ import annotations

import json
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from test_run_client import BIN, BUILD, FRAMES, REPO, config, dds, records, rendered  # noqa: F401 (fixtures)

TOOL = BUILD / "vision_pc" / "perception" / "perception_video_tool"

pytestmark = pytest.mark.skipif(not (BIN.exists() and TOOL.exists()),
                                reason=f"{BIN} or {TOOL} not built (targets vision_pc perception_video_tool; "
                                       "set PANOHEAD_BUILD_DIR)")
PERIOD_NS = 1e9 / 6.0


def tool(*args: str) -> dict:
    r = subprocess.run([str(TOOL), *map(str, args)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def with_sources(config: Path, tmp: Path, cam1, cam3, *extra: tuple[str, str]) -> Path:
    text = config.read_text().replace("  cam1: /dev/video0 ", f"  cam1: \"{cam1}\" ").replace("  cam3: /dev/video1 ", f"  cam3: \"{cam3}\" ")
    for old, new in extra:
        assert old in text, old
        text = text.replace(old, new)
    p = tmp / "vision_pc.yaml"
    p.write_text(text)
    return p


def run(cfg: Path, domain: int, env: dict, *args: str, timeout_s: float = 180) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN), "run", "--config", str(cfg), "--dds-domain", str(domain), *args],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout_s)


@pytest.fixture(scope="module")
def videos(rendered, tmp_path_factory) -> Path:
    """cam1.avi, cam3.avi at the scenario's 6 fps; cam3_12fps.avi: every cam3 frame twice at 12 fps."""
    out = tmp_path_factory.mktemp("videos")
    assert tool("write", rendered / "cam1", out / "cam1.avi", 6)["written"] == FRAMES
    assert tool("write", rendered / "cam3", out / "cam3.avi", 6)["written"] == FRAMES
    assert tool("write", rendered / "cam3", out / "cam3_12fps.avi", 12, 2)["written"] == 2 * FRAMES
    return out


def test_video_files_are_read_with_videocapture_stamped_with_their_frame_times(videos, rendered, config, dds, tmp_path):
    domain, env = dds
    video = tmp_path / "annotated.avi"
    cfg = with_sources(config, tmp_path, videos / "cam1.avi", videos / "cam3.avi", ("  stamps: arrival ", "  stamps: source "),
                       ('  annotated_video: "" ', f'  annotated_video: "{video}" '))
    rec = tmp_path / "rec.jsonl"
    r = run(cfg, domain, env, "--record", str(rec))
    assert r.returncode == 0, r.stderr
    assert "stamps: the files' frame times (CAP_PROP_POS_MSEC)" in r.stderr and "stopped (end of the video files)" in r.stderr, r.stderr
    lines = records(rec)
    assert [x["frame"] for x in lines] == [f"{k:06d}" for k in range(FRAMES)]
    for k, x in enumerate(lines):
        # stamps: source = the files' own frame times, both cameras at the same instant
        assert x["source"]["stamp1_ns"] == x["source"]["stamp3_ns"] == x["stamp_ns"]
        assert abs(x["stamp_ns"] - k * PERIOD_NS) < 1e6, (k, x["stamp_ns"])
        assert {x["source"][c] for c in ("dropped", "late", "duplicate", "mismatched", "corrupt")} == {0}
    # The neck is absent: processed, recorded, nothing sent.
    assert not any(x["sent"] for x in lines)
    assert "skipped camera frames: 0 dropped, 0 late, 0 duplicate, 0 mismatched, 0 corrupt" in r.stderr

    # recording.annotated_video: an MJPG AVI that VideoCapture reads back, one frame per processed
    # pair, the size of the 1-omni panorama (compared with detect's --debug-dir panoramas of the same frames).
    info = tool("info", video, tmp_path)
    assert info["opened"] and info["frames"] == len(lines) == FRAMES, info
    dbg = tmp_path / "dbg"   # detect creates it
    d = subprocess.run([str(BIN), "detect", "--calib", str(_calib_of(cfg)), "--cam1", str(rendered / "cam1"),
                        "--cam3", str(rendered / "cam3"), "--out", str(tmp_path / "det.jsonl"),
                        "--config", str(cfg), "--debug-dir", str(dbg)], cwd=REPO, capture_output=True, text=True, timeout=180)
    assert d.returncode == 0, d.stderr
    pano = Image.open(dbg / "000000_cam1.png")
    assert (info["width"], info["height"]) == pano.size, (info, pano.size)
    # Frames are the panoramas themselves, not blank: each is close to detect's panorama of that frame
    # (MJPG loss, the overlay text and the moving-pixel colouring are the differences).
    for k in (0, FRAMES - 1):
        a = np.asarray(Image.open(tmp_path / f"{k}.png").convert("L"), dtype=float)
        b = np.asarray(Image.open(dbg / f"{k:06d}_cam1.png").convert("L"), dtype=float)
        mean_abs = float(np.mean(np.abs(a - b)))
        assert mean_abs < 12.0, (k, mean_abs)
        assert a.max() - a.min() > 50, "annotated frame has no content"


def _calib_of(cfg: Path) -> Path:
    for line in cfg.read_text().splitlines():
        if line.startswith("calib_file:"):
            return Path(line.split(":", 1)[1].split("#")[0].strip())
    raise AssertionError("calib_file not in config")


def test_faster_camera_frames_without_partner_are_counted_in_log_and_record(videos, config, dds, tmp_path):
    domain, env = dds
    cfg = with_sources(config, tmp_path, videos / "cam1.avi", videos / "cam3_12fps.avi")
    rec = tmp_path / "rec.jsonl"
    r = run(cfg, domain, env, "--record", str(rec))
    assert r.returncode == 0, r.stderr
    lines = records(rec)
    assert len(lines) == FRAMES, r.stderr  # every cam1 frame found its cam3 twin within 40 ms
    for x in lines:
        assert abs(x["source"]["stamp1_ns"] - x["source"]["stamp3_ns"]) < 1e6
    # cam3's odd frames are 83 ms from any cam1 frame: reported and skipped, never paired
    assert lines[-1]["source"]["mismatched"] >= FRAMES - 1
    assert "cam3 frame 000001 (0.083 s): no cam1 frame within 40 ms, skipped (mismatched)" in r.stderr, r.stderr
    assert f"skipped camera frames: 0 dropped, 0 late, 0 duplicate, {FRAMES} mismatched, 0 corrupt" in r.stderr, r.stderr


def test_zero_tolerance_still_pairs_frames_with_equal_stamps(videos, config, dds, tmp_path):
    """pair_tolerance_ms is inclusive: both files have the same frame times, so 0 ms pairs them all."""
    domain, env = dds
    cfg = with_sources(config, tmp_path, videos / "cam1.avi", videos / "cam3.avi",
                       ("  pair_tolerance_ms: 40 ", "  pair_tolerance_ms: 0 "))
    rec = tmp_path / "rec.jsonl"
    r = run(cfg, domain, env, "--record", str(rec))
    assert r.returncode == 0, r.stderr
    assert len(records(rec)) == FRAMES and records(rec)[-1]["source"]["mismatched"] == 0


@pytest.mark.parametrize("cam1, cam3, message", [
    ("/dev/video0", "/dev/video1", "cam1 '/dev/video0': no such V4L2 device (/dev/video0 does not exist)"),
    ("3", "4", "cam1 '3': no such V4L2 device (/dev/video3 does not exist)"),
    ("{tmp}/missing.avi", "{tmp}/missing3.avi", "cam1 '{tmp}/missing.avi': no such file, directory or device"),
    ("{videos}/cam1.avi", "{tmp}/notes.avi", "cam3 '{tmp}/notes.avi': OpenCV VideoCapture cannot open it"),
    ("{videos}/cam1.avi", "{tmp}", "one is a PNG directory, the other not"),
])
def test_missing_or_invalid_source_exits_2_naming_it(videos, config, dds, tmp_path, cam1, cam3, message):
    domain, env = dds
    (tmp_path / "notes.avi").write_text("not a video\n")
    fill = {"tmp": tmp_path, "videos": videos}
    cfg = with_sources(config, tmp_path, cam1.format(**fill), cam3.format(**fill))
    r = run(cfg, domain, env, timeout_s=60)
    assert r.returncode == 2, r.stderr
    assert message.format(**fill) in r.stderr, r.stderr


def test_unreadable_video_file_exits_2_naming_it(videos, config, dds, tmp_path):
    import os
    if os.geteuid() == 0:
        pytest.skip("running as root: file permissions do not stop reading, so 'unreadable' cannot be staged")
    domain, env = dds
    locked = tmp_path / "locked.avi"
    locked.write_bytes((videos / "cam1.avi").read_bytes())
    locked.chmod(0)
    r = run(with_sources(config, tmp_path, locked, locked), domain, env, timeout_s=60)
    assert r.returncode == 2 and f"cam1 '{locked}': video file is not readable" in r.stderr, r.stderr


class MuteNeck:
    """A 'neck controller' that is present on DDS (request reader matched, READY homed status every
    100 ms) but never replies: vision_pc's TAKE_CONTROL stays unanswered."""

    def __init__(self, domain: int):
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from hil.protocol.dds import qos_for, types as T
        self.T = T
        self.dp = DomainParticipant(domain)
        self.t_req = Topic(self.dp, T.TOPIC_REQUEST, T.Request, qos=qos_for(T.TOPIC_REQUEST))
        self.t_st = Topic(self.dp, T.TOPIC_STATUS, T.Status, qos=qos_for(T.TOPIC_STATUS))
        self.r_req = DataReader(self.dp, self.t_req, qos=qos_for(T.TOPIC_REQUEST))
        self.w_st = DataWriter(self.dp, self.t_st, qos=qos_for(T.TOPIC_STATUS))
        self.requests: list[int] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        T = self.T
        while not self._stop.is_set():
            self.w_st.write(T.Status(stamp_ns=time.monotonic_ns(), mode=T.Mode.READY, homed=True, faults=[], loop_cycles=0,
                                     loop_overruns=0, rejected_stream_samples=0,
                                     protocol_version_major=T.PROTOCOL_VERSION_MAJOR,
                                     protocol_version_minor=T.PROTOCOL_VERSION_MINOR, software_version="mute-test",
                                     has_owner=False, owner_id=[0] * 16))
            for rq in self.r_req.take(16):
                if isinstance(rq, T.Request):
                    self.requests.append(int(rq.kind))
            self._stop.wait(0.1)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)


def test_unanswered_request_does_not_block_the_frame_loop(rendered, config, dds, tmp_path):
    """reply_timeout_ms 30 s: a blocking client would hold the first frame for 30 s. The PNG sequence
    (8 frames at 3 fps) must be processed at its pace while TAKE_CONTROL is outstanding."""
    domain, env = dds
    cfg = with_sources(config, tmp_path, rendered / "cam1", rendered / "cam3",
                       ("  reply_timeout_ms: 1000 ", "  reply_timeout_ms: 30000 "), ("  fps: 6.0 ", "  fps: 3.0 "))
    rec = tmp_path / "rec.jsonl"
    neck = MuteNeck(domain)
    try:
        time.sleep(0.5)  # let the mute neck's first statuses go out
        t0 = time.monotonic()
        r = run(cfg, domain, env, "--record", str(rec), timeout_s=120)
        elapsed = time.monotonic() - t0
    finally:
        neck.close()
    assert r.returncode == 0, r.stderr
    assert elapsed < 20.0, (elapsed, r.stderr)  # far below the 30 s reply timeout
    links = [x["link"] for x in records(rec)]
    assert len(links) == FRAMES
    # From the first frame that saw the server on, every frame was processed with TAKE_CONTROL
    # outstanding (state taking_control), and it was sent once, never resent.
    first = links.index("taking_control")
    assert first <= 3 and set(links[first:]) == {"taking_control"}, (links, r.stderr)
    assert neck.requests == [neck.T.REQ_TAKE_CONTROL], neck.requests
    assert "no reply within" not in r.stderr, r.stderr


def test_spool_drop_late_processes_the_newest_and_counts_the_dropped(rendered, config, dds, tmp_path):
    """A spool whose 8 frames are all listed before vision_pc starts: with drop_late only the newest
    is processed; the 7 others are reported, counted `dropped` in the record, and count toward
    --max-frames (8), which ends the run."""
    import shutil
    domain, env = dds
    spool = tmp_path / "spool"
    shutil.copytree(rendered, spool, ignore=shutil.ignore_patterns("masks", "gt"))
    cfg = tmp_path / "vision_pc.yaml"
    text = config.read_text()
    assert "  drop_late: false " in text
    cfg.write_text(text.replace("  drop_late: false ", "  drop_late: true "))
    rec = tmp_path / "rec.jsonl"
    r = run(cfg, domain, env, "--spool", str(spool), "--record", str(rec), "--max-frames", str(FRAMES))
    assert r.returncode == 0, r.stderr
    lines = records(rec)
    assert [x["frame"] for x in lines] == [f"{FRAMES - 1:06d}"], r.stderr
    assert lines[0]["source"]["dropped"] == FRAMES - 1
    assert f"spool: {FRAMES - 1} late frame(s) skipped, up to {FRAMES - 2:06d}" in r.stderr, r.stderr
    assert "stopped (--max-frames)" in r.stderr and f"skipped camera frames: {FRAMES - 1} dropped" in r.stderr, r.stderr
