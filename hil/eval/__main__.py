"""python -m hil.eval SPOOL_DIR [SPOOL_DIR ...] [--vision-pc BIN] [--calib FILE] [--config FILE] [--work DIR] [--json FILE]

Runs `vision_pc detect` on every rendered scenario (spool directories of `python -m hil.render`), once
with our ego-motion segmentation and once with the MOG2 baseline, scores both against the ground
truth (hil/eval/metrics.py) and prints the table of issue #8 item 6. --render SCENARIO.yaml renders
a scenario first (slow: minutes per scenario at 2560x1920). --config passes a vision_pc.yaml to
detect (ablations without rebuilding); --only runs one segmenter; --dump writes per-frame verdicts."""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from .metrics import REFERENCES, Score, percentile, score_sequence

REPO = Path(__file__).resolve().parents[2]
FP_SCENARIOS = ("head_moves_static_scene", "lighting_change", "head_and_person_move")


def run_detect(binary: str, calib: str, spool: Path, segmenter: str, out: Path, config: str | None = None) -> list[dict]:
    cmd = [binary, "detect", "--calib", calib, "--cam1", str(spool / "cam1"), "--cam3", str(spool / "cam3"),
           "--joint-states", str(spool / "joint_states.csv"), "--out", str(out), "--segmenter", segmenter]
    if config:
        cmd += ["--config", config]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    timing = [line for line in p.stderr.splitlines() if "median ms" in line]
    if timing:
        print(f"  {segmenter}: {timing[0].split(': ', 1)[1]}", file=sys.stderr)
    return [json.loads(line) for line in out.read_text().splitlines() if line.strip()]


def load_gt(spool: Path) -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in sorted((spool / "gt").glob("*.json"))}


def fmt(v, spec=".3f", none="-"):
    return none if v is None else format(v, spec)


def row(name: str, s: Score) -> dict:
    d = {"scenario": name, "frames": s.frames, "tp": s.tp, "fp": s.fp, "fn": s.fn,
         "precision": s.precision, "recall": s.recall, "f1": s.f1,
         "az_med_deg": percentile(s.az_err_deg, 50), "az_p95_deg": percentile(s.az_err_deg, 95),
         "el_med_deg": percentile(s.el_err_deg, 50), "el_p95_deg": percentile(s.el_err_deg, 95),
         "attention": s.attention, "fp_frames_per_100": s.fp_per_100,
         "positives": s.positives, "off_centre_seen": s.off_centre_seen, "f1_seen_centroid": s.f1_seen_centroid}
    for k, v in s.depth_rel.items():
        d[f"depth_rel_med {k}"] = percentile(v, 50)
        d[f"depth_rel_p95 {k}"] = percentile(v, 95)
    return d


def empty_row(name: str) -> dict:
    """A segmenter that was not run (--only): every figure absent."""
    return row(name, Score()) | {"f1": None, "fp_frames_per_100": None}


def dump_frames(out_dir: Path, name: str, scores: dict[str, Score]) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    for label, s in scores.items():
        with open(out_dir / f"{name}.{label}.frames.jsonl", "w") as f:
            for entry in s.log:
                f.write(json.dumps(entry) + "\n")
        verdicts = [e["attention"] for e in s.log if e["attention"] != "transient"]
        summary = ", ".join(f"{v} {verdicts.count(v)}" for v in ("ok", "logic", "seg-miss", "seg-fp") if v in verdicts)
        print(f"  {label} attention verdicts: {summary}", file=sys.stderr)


def print_table(rows: list[tuple[dict, dict]]) -> None:
    print("| scenario | F1 ours / MOG2 | P ours / MOG2 | R ours / MOG2 | az err med/p95 ° | el err med/p95 ° "
          "| depth rel err med/p95 (1-3 m) | (>3 m) | attention ours / MOG2 | FP frames/100 ours / MOG2 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for ours, mog in rows:
        print(f"| {ours['scenario']} | {fmt(ours['f1'])} / {fmt(mog['f1'])} | {fmt(ours['precision'])} / {fmt(mog['precision'])} "
              f"| {fmt(ours['recall'])} / {fmt(mog['recall'])} "
              f"| {fmt(ours['az_med_deg'], '.2f')} / {fmt(ours['az_p95_deg'], '.2f')} "
              f"| {fmt(ours['el_med_deg'], '.2f')} / {fmt(ours['el_p95_deg'], '.2f')} "
              f"| {fmt(ours['depth_rel_med 1-3 m'], '.3f')} / {fmt(ours['depth_rel_p95 1-3 m'], '.3f')} "
              f"| {fmt(ours['depth_rel_med >3 m'], '.3f')} / {fmt(ours['depth_rel_p95 >3 m'], '.3f')} "
              f"| {fmt(ours['attention'])} / {fmt(mog['attention'])} "
              f"| {fmt(ours['fp_frames_per_100'], '.1f')} / {fmt(mog['fp_frames_per_100'], '.1f')} |")
    for ours, mog in rows:
        s = ours if ours["positives"] else mog
        if s["off_centre_seen"]:
            print(f"{s['scenario']}: the centroid of what is seen lies beyond the match angle from the centre in "
                  f"{s['off_centre_seen']} of {s['positives']} positives (a detector reporting exactly that centroid: "
                  f"F1 {fmt(s['f1_seen_centroid'])}; --reference seen also matches there)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.eval", description=__doc__.splitlines()[0])
    ap.add_argument("spools", nargs="*", help="spool directories written by python -m hil.render")
    ap.add_argument("--render", nargs="*", default=[], help="scenario YAMLs to render first (into --work)")
    ap.add_argument("--vision-pc", default=str(Path(os.environ.get("PANOHEAD_BUILD_DIR", REPO / "build" / "release"))
                                              / "vision_pc" / "vision_pc"))
    ap.add_argument("--calib", default=str(REPO / "calib" / "default_rig.yaml"))
    ap.add_argument("--config", default=None, help="vision_pc.yaml passed to vision_pc detect (default: its built-in defaults)")
    ap.add_argument("--work", default="/tmp/panohead_eval", help="where renders and detections go")
    ap.add_argument("--json", default=None, help="also write the rows as JSON here")
    ap.add_argument("--only", choices=("ours", "mog2"), default=None,
                    help="run one segmenter only (the other's columns print as '-'; for iterating)")
    ap.add_argument("--reference", choices=REFERENCES, default="centre",
                    help="a detection matches an object within 3 deg of its centre, or (seen) of its centre or "
                         "the centroid of its visible part (spools rendered before the visible part: centre only)")
    ap.add_argument("--dump", default=None, metavar="DIR",
                    help="write per-frame scoring (matches, rule group, target, attention verdict) to DIR/<scenario>.<segmenter>.frames.jsonl")
    a = ap.parse_args(argv)
    work = Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    spools = [Path(p) for p in a.spools]
    for sc in a.render:
        out = work / Path(sc).stem
        r = subprocess.run([sys.executable, "-m", "hil.render", sc, "--out", str(out), "--clean"], cwd=REPO)
        if r.returncode != 0:
            print(f"hil.eval: rendering {sc} failed", file=sys.stderr)
            return 2
        spools.append(out)
    if not spools:
        ap.error("no spool directories (give SPOOL_DIRs or --render SCENARIO.yaml ...)")
    rows = []
    for spool in spools:
        if not (spool / "times.csv").exists():
            print(f"hil.eval: {spool} is not a renderer spool (no times.csv)", file=sys.stderr)
            return 2
        name = json.loads((spool / "sequence.json").read_text()).get("scenario", spool.name)
        print(f"hil.eval: {name}", file=sys.stderr)
        gts = load_gt(spool)
        scores = {}
        try:
            for label, segmenter in (("ours", "ego-motion"), ("mog2", "mog2")):
                if a.only in (None, label):
                    scores[label] = score_sequence(run_detect(a.vision_pc, a.calib, spool, segmenter,
                                                              work / f"{name}.{label}.jsonl", a.config), gts,
                                                     reference=a.reference)
        except (RuntimeError, OSError, json.JSONDecodeError) as e:
            print(f"hil.eval: {e}", file=sys.stderr)
            return 2
        if a.dump:
            dump_frames(Path(a.dump), name, scores)
        rows.append(tuple(row(name, scores[k]) if k in scores else empty_row(name) for k in ("ours", "mog2")))
    print_table(rows)
    if a.json:
        Path(a.json).write_text(json.dumps([{"ours": o, "mog2": m} for o, m in rows], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
