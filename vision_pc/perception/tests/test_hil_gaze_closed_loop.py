"""HIL, closed loop (issue #8 must-show): renderer frames in, gaze targets out, the real neck answering.

neck_controller (--backend sim: its in-process plant, real time on CLOCK_MONOTONIC) is the DDS
server; `vision_pc run` follows a renderer spool that this test writes frame by frame. Each frame is
drawn with the head pose the neck reports at that moment (its JointState) and stamped with that
joint state's stamp_ns, so vision_pc's pose at the image time is the pose the image was drawn with:
the loop is closed through the renderer. Not lockstep: the neck runs in real time; frame i is drawn
when vision_pc has recorded frame i-1 (at most 6 fps), so the world advances 1/6 s per frame whatever
the host's speed.

Scenario: one person walking on an arc 2.5 m from the neck pivot, azimuth −10° → 62° in 4 s (18°/s), in the
standard room. The expected gaze is computed from the renderer's ground truth alone
(gt/<frame>.json position_base_m, base frame B: azimuth atan2(y, x), elevation atan2(z, √(x²+y²)) from
the pivot), independently of vision_pc's geometry."""
from __future__ import annotations

import dataclasses
import json
import math
import statistics
import subprocess
import threading
import time
from pathlib import Path

import pytest

from test_run_client import BIN, BUILD, REPO, Vision, config, dds, records  # noqa: F401 (fixtures)

NECK = BUILD / "neck_controller" / "neck_controller"
RENDER_LIB = BUILD / "hil" / "render" / "native" / "libpanohead_render.so"
pytestmark = pytest.mark.skipif(not (BIN.exists() and NECK.exists() and RENDER_LIB.exists()),
                                reason=f"{BIN}, {NECK} or {RENDER_LIB} not built (targets vision_pc neck_controller "
                                       "panohead_render; set PANOHEAD_BUILD_DIR)")
FRAMES = 24
# Wall time between drawn frames, at least (the world advances 1/6 s per frame). The neck runs in real
# time, so how far it gets per frame depends on the wall time per frame; paced only by rendering and
# vision_pc, that varied with the host and the build (session 5: the hold check below failed in 2 of 4
# runs of one build, none of another, on the same host). A fixed floor makes it the same per frame.
FRAME_PERIOD_S = 0.3
WALKER_ID = 30
SCENARIO = f"""base: {REPO / 'hil' / 'scenarios' / '_room.yaml'}
name: hil_gaze_walker
description: one person walking on an arc at 2.5 m, azimuth -10 -> 62 deg in 4 s (closed-loop gaze test)
frames: 36
objects:
  - id: {WALKER_ID}
    name: walker
    shape: {{type: person, height_m: 1.8, radius_m: 0.21, material: shirt_red}}
    motion: {{type: circle, center_m: [0, 0, -0.35], radius_m: 2.5, period_s: 20.0, phase_deg: -10}}
"""


class VisionRun(Vision):
    """Vision with its own frame count."""

    def __init__(self, config: Path, domain: int, spool: Path, record: Path, env: dict, frames: int):
        self.lines = []
        self.proc = subprocess.Popen([str(BIN), "run", "--config", str(config), "--dds-domain", str(domain), "--spool", str(spool),
                                      "--record", str(record), "--max-frames", str(frames)],
                                     cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()


def base_direction(p) -> tuple[float, float]:
    x, y, z = p
    return math.atan2(y, x), math.atan2(z, math.hypot(x, y))


def test_closed_loop_renderer_vision_pc_real_neck_turns_to_the_walker(config, dds, tmp_path):
    from hil.client.client import Client
    from hil.protocol.dds import types as T
    from hil.render.renderer import StereoRenderer
    from hil.render.scene import HeadPose, load_scenario, rig_in_base
    from hil.render.spool import SpoolWriter

    domain, env = dds
    # stamps: source — the spool's stamps are the neck's joint-state stamps (same clock).
    cfg = tmp_path / "vision_pc.yaml"
    cfg.write_text(config.read_text().replace("  stamps: arrival ", "  stamps: source "))
    scenario = tmp_path / "walker.yaml"
    scenario.write_text(SCENARIO)
    sc = load_scenario(scenario)
    renderer = StereoRenderer(sc.rig, size=(640, 480), threads=2, use_cache=False)
    spool, rec = tmp_path / "spool", tmp_path / "rec.jsonl"
    writer = SpoolWriter(spool, {"scenario": sc.name, "scenario_file": str(scenario), "rig_file": sc.rig.path,
                                 "width_px": 640, "height_px": 480, "fps": sc.fps, "frames": list(range(FRAMES)),
                                 "closed_loop": "head pose = the neck's JointState at the frame's stamp"})
    # The neck slowed to 30 deg/s (shipped: 172 deg/s yaw): on this 2-core host a frame takes 0.1-0.5 s,
    # and a head turning 15-30 deg between two frames loses the walker in segmentation for several
    # frames (perception's limit, docs/perception.md). 30 deg/s still outruns the walker (18 deg/s).
    neck_cfg = (REPO / "config" / "neck_controller.yaml").read_text()
    for joint in ("yaw", "pitch", "roll"):
        line = next(x for x in neck_cfg.splitlines() if x.startswith(f"  {joint}:") and "max_speed_deg_s" in x)
        speed = line.split("max_speed_deg_s:")[1].split(",")[0]
        neck_cfg = neck_cfg.replace(line, line.replace(f"max_speed_deg_s:{speed},", " max_speed_deg_s: 30,"))
    (tmp_path / "neck_controller.yaml").write_text(neck_cfg)
    assert neck_cfg.count("max_speed_deg_s: 30,") == 3, neck_cfg
    neck = subprocess.Popen([str(NECK), "--config", str(tmp_path / "neck_controller.yaml"), "--backend", "sim",
                             "--dds-domain", str(domain), "--status-every", "0"],
                            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    drawn = []  # per frame: the pose it was drawn with
    try:
        vision = VisionRun(cfg, domain, spool, rec, env, FRAMES)
        vision.wait_for("streaming gaze targets", timeout_s=120)  # after the neck's homing
        with Client(domain) as probe:
            assert probe.wait_for_server(10)
            yaw_start = probe.wait_until(lambda c: c.joint_state, 5).joints[0].position_rad
            modes = set()

            def pump(seconds: float) -> None:
                probe.wait_until(lambda c: None, seconds)
                if probe.status is not None:
                    modes.add(probe.status.mode)

            def recorded() -> int:
                return len(rec.read_text().splitlines()) if rec.exists() else 0

            t_prev = time.monotonic()
            for i in range(FRAMES):
                # Frame i is drawn once vision_pc has recorded frame i-1 (this host is too slow for
                # 6 fps: frames would queue up and go stale), and not before FRAME_PERIOD_S after
                # frame i-1, so the neck's progress per frame does not depend on vision_pc's speed.
                deadline = time.monotonic() + 60.0
                while (recorded() < i or time.monotonic() < t_prev + FRAME_PERIOD_S) and time.monotonic() < deadline:
                    pump(0.005)
                assert recorded() >= i, f"vision_pc did not record frame {i - 1} within 60 s:\n{vision.log}"
                t_prev = time.monotonic()
                pump(0.001)  # the newest joint state
                js = probe.joint_state
                head = HeadPose(js.joints[0].position_rad, js.joints[1].position_rad, js.joints[2].position_rad)
                frame = dataclasses.replace(renderer.render_frame(sc, i, head=head), stamp_s=js.stamp_ns * 1e-9)
                writer.write(frame, sc.name, rig_in_base(renderer.rig, head))
                drawn.append(head)
            assert vision.finish() == 0, vision.log
            pump(1.0)  # vision_pc released control on exit: the neck decelerates, then holds
            end = probe.joint_state
            pump(0.3)
            later = probe.joint_state
    finally:
        neck.terminate()
        out = neck.communicate(timeout=20)[0]
    log = vision.log
    lines = records(rec)
    assert [x["frame"] for x in lines] == [f"{i:06d}" for i in range(FRAMES)], log
    # Every frame had the pose it was drawn with (interpolated at its stamp) and was streamed.
    for x, head in zip(lines, drawn):
        assert x["pose"] is not None and x["sent"], (x["frame"], log)
        assert x["pose"]["yaw_rad"] == pytest.approx(head.yaw_rad, abs=1e-6)
        assert x["pose"]["pitch_rad"] == pytest.approx(head.pitch_rad, abs=1e-6)

    truth = []
    for x in lines:
        gt = json.loads((spool / "gt" / f"{x['frame']}.json").read_text())
        walker = next(o for o in gt["objects"] if o["id"] == WALKER_ID)
        truth.append(base_direction(walker["position_base_m"]))
    # Gazes from the end of the segmenter's warm-up (no background before min_history frames) on.
    # Not on every frame: under the turning head the segmenter misses the walker on a few frames
    # (measured over 8 runs: 0-3 of 21; session 5, across-outline ghost test and 0.3 s pacing: 2-5 of
    # 22 over 10 runs, hence 75 %; perception's limit, docs/perception.md "Not done").
    first = next(i for i, x in enumerate(lines) if x["gaze"] is not None)
    assert first <= 4, [x["gaze"] for x in lines]
    gazes = [(x["gaze"], t) for x, t in zip(lines[first:], truth[first:]) if x["gaze"] is not None]
    assert len(gazes) >= 0.75 * (FRAMES - first), (len(gazes), FRAMES - first, log)
    # The gaze sent is the walker's base-frame direction while the head turns under it (pose at the
    # image time): a wrong pose or stamp would put it off by the head's turn (tens of degrees).
    # Measured: azimuth median 0.3-0.5 deg, 76-81 % within 2 deg, max 3.9 deg; elevation median
    # 0.8-1.8 deg (max 8-10 deg: silhouette extent errors).
    az_err = [math.degrees(abs(g["azimuth_rad"] - t[0])) for g, t in gazes]
    el_err = [math.degrees(abs(g["elevation_rad"] - t[1])) for g, t in gazes]
    assert statistics.median(az_err) < 1.5 and sum(e < 2.0 for e in az_err) >= 0.6 * len(az_err), az_err
    assert statistics.median(el_err) < 3.0, el_err
    # The neck answered: it turned from straight ahead toward the walker and followed it. Over the
    # second half of the run its yaw is on average within half the error a still neck would have
    # (measured: 6.2-7.4 deg behind the walker, a still neck 42.5 deg; lag of the 30 deg/s neck).
    assert abs(yaw_start) < math.radians(2.0), yaw_start
    yaw_err = [math.degrees(abs(h.yaw_rad - t[0])) for h, t in zip(drawn, truth)]
    still_err = [math.degrees(abs(yaw_start - t[0])) for t in truth]
    assert statistics.mean(yaw_err[FRAMES // 2:]) < 0.5 * statistics.mean(still_err[FRAMES // 2:]), (yaw_err, still_err)
    assert max(h.yaw_rad for h in drawn) > 0.6 * truth[-1][0], (yaw_err, math.degrees(truth[-1][0]))
    # Pitch follows the noisier elevations (measured up to 3.3 deg off on average, 8 deg for a still neck).
    pitch_err = [math.degrees(abs(h.pitch_rad - t[1])) for h, t in zip(drawn, truth)]
    still_pitch_err = [math.degrees(abs(t[1])) for t in truth]
    assert statistics.mean(pitch_err[FRAMES // 2:]) < 0.6 * statistics.mean(still_pitch_err[FRAMES // 2:]), pitch_err
    # After the stream ends the neck holds, still, between where it was at the last frame and the
    # last target it was sent (none: where it was). vision_pc releases control as it exits, and an
    # owner's release is a decelerate-to-hold where the neck is (SPEC §7), so it stops short of that
    # target by however far it still had to go — timing, 3-6 deg in some runs — but never beyond it.
    last_target = lines[-1]["gaze"]["azimuth_rad"] if lines[-1]["gaze"] is not None else drawn[-1].yaw_rad
    lo, hi = sorted((drawn[-1].yaw_rad, last_target))
    yaw_end = end.joints[0].position_rad
    assert lo - math.radians(3.0) < yaw_end < hi + math.radians(3.0), (yaw_end, drawn[-1].yaw_rad, last_target)
    assert abs(later.joints[0].position_rad - yaw_end) < math.radians(0.1), (later.joints[0].position_rad, yaw_end)
    assert T.Mode.TRACKING in modes, (modes, out)
    # The head really moved while the frames were drawn (closed loop, not a still head).
    assert max(h.yaw_rad for h in drawn) - min(h.yaw_rad for h in drawn) > math.radians(20.0)
