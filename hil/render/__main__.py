"""python -m hil.render SCENARIO.yaml --out DIR [--size 2560x1920] [--frames N] ...

Renders a scenario into the spool directory of docs/render.md (images of both cameras, id masks,
ground truth JSON with the LMS-291 scan, joint_states.csv, times.csv)."""
from __future__ import annotations

import argparse
import sys
import time

from .native import NativeCoreMissing, RenderError
from .renderer import StereoRenderer
from .rig import RigError
from .scene import ScenarioError, load_scenario, rig_in_base, _head, _Node
from .spool import SpoolError, SpoolWriter


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 2560x1920, got {text!r}") from None
    if not (16 <= w <= 20000 and 16 <= h <= 20000):
        raise argparse.ArgumentTypeError(f"size {text} is outside 16..20000 px")
    return w, h


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.render", description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="scenario YAML (hil/scenarios/*.yaml)")
    ap.add_argument("--out", required=True, help="output (spool) directory")
    ap.add_argument("--size", type=_size, default=None,
                    help="image size WxH, same aspect ratio as the rig (default: the rig's)")
    ap.add_argument("--frames", type=int, default=None, help="render only the first N frames")
    ap.add_argument("--start", type=int, default=0, help="first frame index (default 0)")
    ap.add_argument("--threads", type=int, default=2, help="render threads (default 2)")
    ap.add_argument("--head-csv", default=None,
                    help="head pose from a CSV stamp_s,yaw_rad,pitch_rad,roll_rad (e.g. sim_motor's "
                         "ground truth), overriding the scenario's head script")
    ap.add_argument("--live", action="store_true",
                    help="pace output in real time at the scenario's frame times (a live source)")
    ap.add_argument("--clean", action="store_true", help="replace a sequence already in --out")
    ap.add_argument("--png-level", type=int, default=1,
                    help="zlib level of the PNGs, 0..9 (default 1; 0 = fastest, for live full-size output)")
    ap.add_argument("--no-cache", action="store_true", help="do not read/write the ray-table cache")
    a = ap.parse_args(argv)
    try:
        sc = load_scenario(a.scenario)
        if a.head_csv:
            sc.head = _head(_Node(a.head_csv, "--head-csv", {"type": "csv", "path": a.head_csv}))
        n = sc.frames if a.frames is None else a.frames
        if n < 1 or a.start < 0 or a.start + n > sc.frames:
            raise ScenarioError(f"{a.scenario}: frames {a.start}..{a.start + n - 1} are outside the "
                                f"scenario's 0..{sc.frames - 1}")
        if not 1 <= a.threads <= 64:
            raise ScenarioError("--threads must be in 1..64")
        t0 = time.monotonic()
        renderer = StereoRenderer(sc.rig, size=a.size, threads=a.threads, use_cache=not a.no_cache)
        k = renderer.rig.cameras["omni1"].intrinsics
        writer = SpoolWriter(a.out, {"scenario": sc.name, "scenario_file": str(a.scenario),
                                     "rig_file": sc.rig.path, "width_px": k.width_px,
                                     "height_px": k.height_px, "fps": sc.fps,
                                     "frames": list(range(a.start, a.start + n))}, clean=a.clean,
                             png_level=a.png_level)
        print(f"hil.render: {sc.name}: {n} frames at {k.width_px}x{k.height_px} -> {a.out} "
              f"(ray tables {time.monotonic() - t0:.1f} s)", file=sys.stderr)
        wall0 = time.monotonic()
        for i in range(a.start, a.start + n):
            if a.live:
                delay = wall0 + (sc.stamp_s(i) - sc.stamp_s(a.start)) - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            frame = renderer.render_frame(sc, i)
            writer.write(frame, sc.name, rig_in_base(renderer.rig, frame.head))
        dt = time.monotonic() - wall0
        print(f"hil.render: wrote {n} frames in {dt:.1f} s ({n / dt:.2f} frames/s incl. PNG and "
              f"ground truth)", file=sys.stderr)
        return 0
    except (RigError, ScenarioError, NativeCoreMissing, RenderError, SpoolError, OSError) as e:
        print(f"hil.render: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
