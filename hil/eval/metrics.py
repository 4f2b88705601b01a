"""Pure scoring of `vision_pc detect` output against a renderer spool's ground truth (docs/render.md).

A detection is one output object with "moving": true. It matches a ground-truth object when the angle
between their directions seen from F2 is <= match_deg (3 deg); matching is one-to-one, nearest first.
Positives are the ground-truth objects that are moving (moved during the frame interval ending at the
frame, docs/render.md) and visible in both cameras (at least min_pixels mask pixels in each).
Unmatched detections are false positives.

The object's direction is its centre (the ground truth's azimuth/elevation). The centroid of what
the cameras see of it (the ground truth's `visible`, docs/render.md) can lie more than match_deg
away: part of it hidden or foreshortened (an arm raised behind the torso shows its shoulder end), or
a tall object whose lower part is far or out of view (a person's, 4-7 deg above the centre, which
is why the pipeline estimates the centre from the vertical extent). Score.off_centre_seen counts
such positives: a detector that reported exactly the centroid of what is seen would miss them.
reference="seen" matches a detection within match_deg of either the centre or the visible centroid
(a diagnostic; errors are still measured against the centre).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


def angle_between(az1: float, el1: float, az2: float, el2: float) -> float:
    """Great-circle angle between two (azimuth, elevation) directions, radians (haversine)."""
    da, de = az2 - az1, el2 - el1
    h = math.sin(de / 2) ** 2 + math.cos(el1) * math.cos(el2) * math.sin(da / 2) ** 2
    return 2 * math.asin(min(1.0, math.sqrt(h)))


def wrap(a: float) -> float:
    return math.remainder(a, 2 * math.pi)


def positives(gt: dict, min_pixels: int) -> list[dict]:
    out = []
    for o in gt["objects"]:
        px = o.get("pixels", {})
        if o["moving"] and all((px.get(c) or {}).get("count", 0) >= min_pixels for c in ("cam1", "cam3")):
            out.append(o)
    return out


REFERENCES = ("centre", "seen")


def reference_angle(d: dict, g: dict, reference: str = "centre") -> float:
    """Angle from a detection to a ground-truth object: to its centre, or (reference "seen") to the
    nearer of its centre and the centroid of its visible part."""
    a = angle_between(d["azimuth_rad"], d["elevation_rad"], g["azimuth_rad"], g["elevation_rad"])
    v = g.get("visible")
    if reference == "seen" and v:
        a = min(a, angle_between(d["azimuth_rad"], d["elevation_rad"], v["azimuth_rad"], v["elevation_rad"]))
    return a


def seen_off_centre(g: dict, match_rad: float) -> bool:
    """The centroid of what the cameras see of g lies beyond match_rad from its centre."""
    v = g.get("visible")
    return bool(v) and angle_between(v["azimuth_rad"], v["elevation_rad"], g["azimuth_rad"], g["elevation_rad"]) > match_rad


def match(dets: list[dict], gts: list[dict], match_rad: float, reference: str = "centre") -> list[tuple[int, int, float]]:
    pairs = sorted((reference_angle(d, g, reference), i, j) for i, d in enumerate(dets) for j, g in enumerate(gts))
    used_d, used_g, out = set(), set(), []
    for ang, i, j in pairs:
        if ang > match_rad or i in used_d or j in used_g:
            continue
        used_d.add(i)
        used_g.add(j)
        out.append((i, j, ang))
    return out


def rule_group(gt: dict, margin_m: float, min_pixels: int) -> set[int]:
    """SPEC 3.6 from ground truth: ids of the visible movers within margin_m of the nearest one."""
    movers = positives(gt, min_pixels)
    if not movers:
        return set()
    nearest = min(o["depth_m"] for o in movers)
    return {o["id"] for o in movers if o["depth_m"] <= nearest + margin_m}


def percentile(values: list[float], q: float) -> float | None:
    if not values:
        return None
    v = sorted(values)
    k = (len(v) - 1) * q / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


@dataclass
class Score:
    frames: int = 0
    tp: int = 0
    fp: int = 0
    fn: int = 0
    fp_frames: int = 0
    az_err_deg: list = field(default_factory=list)
    el_err_deg: list = field(default_factory=list)
    depth_rel: dict = field(default_factory=lambda: {"<1 m": [], "1-3 m": [], ">3 m": []})
    attention_ok: int = 0
    attention_n: int = 0
    positives: int = 0
    off_centre_seen: int = 0   # positives whose visible part's centroid is beyond match_deg of their centre
    log: list = field(default_factory=list)  # one dict per scored frame (see frame_log)

    @property
    def precision(self) -> float | None:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else None

    @property
    def recall(self) -> float | None:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else None

    @property
    def f1(self) -> float | None:
        p, r = self.precision, self.recall
        if p is None or r is None:
            # No positives and no detections: perfect; detections without positives: F1 0.
            return 1.0 if self.tp + self.fp + self.fn == 0 else 0.0
        return 2 * p * r / (p + r) if p + r else 0.0

    @property
    def f1_seen_centroid(self) -> float | None:
        """F1 of a detector that found every positive and reported the centroid of exactly what is
        seen of it, under the centre reference (no false positive counted)."""
        if not self.positives:
            return None
        r = (self.positives - self.off_centre_seen) / self.positives
        return 2 * r / (1 + r) if r else 0.0

    @property
    def fp_per_100(self) -> float:
        return 100.0 * self.fp_frames / self.frames if self.frames else 0.0

    @property
    def attention(self) -> float | None:
        return self.attention_ok / self.attention_n if self.attention_n else None


def depth_bucket(d: float) -> str:
    return "<1 m" if d < 1.0 else ("1-3 m" if d <= 3.0 else ">3 m")


def attention_failure(target_obj: dict | None, group_objs: list[dict], dets: list[dict], match_rad: float,
                      reference: str = "centre") -> str:
    """Why a scored frame's attention is wrong, split by owner:
    'seg-miss'   a group member was not detected (moving) at all: attention could not choose it;
    'seg-fp'     the target is a detection that matches no rule-group member and there is no group
                 (a false positive, or a mover remembered after the scene has none);
    'logic'      a group member was detected, but the target is null or another object;
    'ok'         the target is within match_rad of a group member (or null with no group)."""
    def near(o, g):
        return reference_angle(o, g, reference) <= match_rad
    if not group_objs:
        return "ok" if target_obj is None else "seg-fp"
    if target_obj is not None and any(near(target_obj, g) for g in group_objs):
        return "ok"
    detected = any(near(d, g) for d in dets for g in group_objs)
    return "logic" if detected else "seg-miss"


def score_sequence(records: list[dict], gts: dict[str, dict], match_deg: float = 3.0, min_pixels: int = 200,
                   margin_m: float = 0.3, transient_s: float = 0.5, reference: str = "centre") -> Score:
    """records: detect's JSON lines in order; gts: frame name -> ground-truth JSON."""
    if reference not in REFERENCES:
        raise ValueError(f"reference must be one of {REFERENCES}, not {reference!r}")
    s = Score()
    match_rad = math.radians(match_deg)
    last_group: set[int] | None = None
    group_since = -math.inf
    for rec in records:
        gt = gts.get(rec["frame"])
        if gt is None:
            continue
        s.frames += 1
        dets = [o for o in rec["objects"] if o["moving"]]
        gts_pos = positives(gt, min_pixels)
        m = match(dets, gts_pos, match_rad, reference)
        s.positives += len(gts_pos)
        s.off_centre_seen += sum(seen_off_centre(g, match_rad) for g in gts_pos)
        s.tp += len(m)
        fp = len(dets) - len(m)
        s.fp += fp
        s.fn += len(gts_pos) - len(m)
        s.fp_frames += fp > 0
        for i, j, _ in m:
            d, g = dets[i], gts_pos[j]
            s.az_err_deg.append(abs(math.degrees(wrap(d["azimuth_rad"] - g["azimuth_rad"]))))
            s.el_err_deg.append(abs(math.degrees(d["elevation_rad"] - g["elevation_rad"])))
            s.depth_rel[depth_bucket(g["depth_m"])].append(abs(d["depth_m"] - g["depth_m"]) / g["depth_m"])
        # Attention: the chosen target (a track id among the objects) must be one of the rule's group.
        t = gt["stamp_s"]
        group = rule_group(gt, margin_m, min_pixels)
        if group != last_group:
            last_group, group_since = group, t
        entry = {"frame": rec["frame"], "stamp_s": t, "tp": len(m), "fp": fp, "fn": len(gts_pos) - len(m),
                 "positives": [[g["id"], round(math.degrees(g["azimuth_rad"]), 2), round(math.degrees(g["elevation_rad"]), 2),
                                round(g["depth_m"], 3)] for g in gts_pos],
                 "detections": [[d["id"], round(math.degrees(d["azimuth_rad"]), 2), round(math.degrees(d["elevation_rad"]), 2),
                                 round(d["depth_m"], 3)] for d in dets],
                 "group": sorted(group), "target": rec.get("target"), "attention": "transient"}
        s.log.append(entry)
        if t - group_since < transient_s:
            continue  # switching transient
        s.attention_n += 1
        target = rec.get("target")
        obj = None if target is None else next((o for o in rec["objects"] if o["id"] == target), None)
        cands = [g for g in gt["objects"] if g["id"] in group]
        entry["attention"] = attention_failure(obj, cands, dets, match_rad, reference)
        s.attention_ok += entry["attention"] == "ok"
    return s
