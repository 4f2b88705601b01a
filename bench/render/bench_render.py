#!/usr/bin/env python3
"""Renderer benchmark (issue #7): frames per second of the camera PAIR at 2560x1920 and 640x480.

Measures, per size, the per-frame scene render of both cameras (ray tables precomputed, as in
use) with --threads threads, and as the baseline in the same run the same work on 1 thread.
Also the full frame (render + ground truth + LMS scan) and the PNG encoding of one pair (images +
id masks, zlib levels 1 and 0). Prints JSON.
Usage: PANOHEAD_BUILD_DIR=build/release .venv/bin/python bench/render/bench_render.py [--reps N]
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from hil.render.renderer import StereoRenderer  # noqa: E402
from hil.render.scene import load_scenario  # noqa: E402
from hil.render.spool import png_bytes  # noqa: E402

SCENARIO = Path(__file__).resolve().parents[2] / "hil" / "scenarios" / "case2_near_mover_far_others.yaml"


def stats_ms(samples):
    a = np.array(samples) * 1e3
    return {"median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max()),
            "n": len(a)}


def timed(fn, reps):
    wall, cpu = [], []
    for _ in range(reps):
        w, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return wall, cpu


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    sc = load_scenario(SCENARIO)
    out = {"bench": "render", "scenario": sc.name, "unit": "camera pair (1-omni + 3-omni) per frame",
           "threads": a.threads, "cpus": os.cpu_count(), "load_avg_1min": os.getloadavg()[0], "sizes": {}}
    for size in ((2560, 1920), (640, 480)):
        t0 = time.perf_counter()
        r = StereoRenderer(sc.rig, size=size, threads=a.threads)
        setup_s = time.perf_counter() - t0
        world, head = sc.world_at(2.0), sc.head(2.0)
        reps = a.reps if size[0] <= 640 else max(5, a.reps // 2)
        r.render_world(world, head, sc.effects, 1)    # warm-up (page faults, caches)
        wall, cpu = timed(lambda: r.render_world(world, head, sc.effects, 1), reps)
        r.threads = 1
        base_wall, _ = timed(lambda: r.render_world(world, head, sc.effects, 1), reps)
        r.threads = a.threads
        full_wall, _ = timed(lambda: r.render_frame(sc, 12), max(3, reps // 3))
        frame = r.render_frame(sc, 12)

        def png(level):
            for cam in frame.images:
                png_bytes(frame.images[cam], level)
                png_bytes(frame.masks[cam], level)
        png_wall, _ = timed(lambda: png(1), 3)
        png0_wall, _ = timed(lambda: png(0), 3)
        s = stats_ms(wall)
        out["sizes"][f"{size[0]}x{size[1]}"] = {
            "render_pair": s, "fps_pair": 1e3 / s["median_ms"],
            "cpu_ms_per_pair_median": float(np.median(cpu) * 1e3),
            "baseline_1_thread": stats_ms(base_wall), "fps_pair_1_thread": 1e3 / float(np.median(base_wall) * 1e3),
            "frame_with_ground_truth_and_lms": stats_ms(full_wall),
            "png_encode_pair_with_masks_level1": stats_ms(png_wall),
            "png_encode_pair_with_masks_level0": stats_ms(png0_wall),
            "ray_table_setup_s": setup_s}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
