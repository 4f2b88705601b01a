"""hil.eval.metrics on hand-made records: matching radius, one-to-one matching, attention rule."""
import math

from hil.eval.metrics import angle_between, rule_group, score_sequence

D = math.radians


def gt(frame, stamp, objs):
    return {"frame": frame, "stamp_s": stamp, "objects": [
        {"id": i, "moving": m, "azimuth_rad": D(a), "elevation_rad": D(e), "depth_m": d,
         "pixels": {"cam1": {"count": 1000}, "cam3": {"count": 1000}}} for i, m, a, e, d in objs]}


def det(i, a, e, d, moving=True):
    return {"id": i, "azimuth_rad": D(a), "elevation_rad": D(e), "depth_m": d, "sigma_depth_m": 0.1,
            "moving": moving, "motion": 0.1}


def test_angle_between_is_great_circle():
    assert abs(angle_between(0, 0, D(90), 0) - D(90)) < 1e-12
    assert abs(angle_between(D(179), 0, D(-179), 0) - D(2)) < 1e-9


def test_detection_within_3_deg_is_a_true_positive_and_beyond_is_not():
    gts = {"a": gt("a", 0.0, [(20, True, 10, 0, 2.0)]), "b": gt("b", 1.0, [(20, True, 10, 0, 2.0)])}
    recs = [{"frame": "a", "objects": [det(1, 12.5, 0, 2.1)], "target": 1},
            {"frame": "b", "objects": [det(1, 14, 0, 2.1)], "target": 1}]
    s = score_sequence(recs, gts)
    assert (s.tp, s.fp, s.fn, s.fp_frames) == (1, 1, 1, 1)
    assert abs(s.depth_rel["1-3 m"][0] - 0.05) < 1e-9
    assert abs(s.az_err_deg[0] - 2.5) < 1e-9


def test_static_detections_and_objects_do_not_count():
    gts = {f: gt(f, t, [(1, False, 0, 0, 1.0)]) for f, t in (("a", 0.0), ("b", 1.0))}
    recs = [{"frame": f, "objects": [det(1, 0, 0, 1.0, moving=False)], "target": None} for f in ("a", "b")]
    s = score_sequence(recs, gts)
    assert (s.tp, s.fp, s.fn) == (0, 0, 0) and s.f1 == 1.0
    assert s.attention_n == 1 and s.attention == 1.0  # no mover -> no target is right (frame a: start transient)


def test_attention_rule_is_the_nearest_movers_group_and_skips_transients():
    g = gt("a", 0.0, [(20, True, 0, 0, 3.0), (21, True, 40, 0, 1.5), (22, True, -40, 0, 1.7), (23, False, 80, 0, 0.5)])
    assert rule_group(g, 0.3, 200) == {21, 22}
    gts = {f"{k}": gt(f"{k}", k * 0.25, [(20, True, 0, 0, 3.0), (21, True, 40, 0, 1.5)]) for k in range(4)}
    recs = [{"frame": f"{k}", "objects": [det(7, 0, 0, 3.0), det(8, 40, 0, 1.5)], "target": 8 if k >= 2 else 7}
            for k in range(4)]
    s = score_sequence(recs, gts, transient_s=0.5)
    assert s.attention_n == 2 and s.attention == 1.0  # frames at 0 and 0.25 s are the start transient


def test_attention_verdicts_separate_segmentation_misses_from_logic_errors():
    # Two movers at equal depth (group {20, 21}) and a far one (22).
    objs = [(20, True, 0, 0, 2.0), (21, True, 60, 0, 2.1), (22, True, -60, 0, 4.0)]
    gts = {f"{k}": gt(f"{k}", k * 1.0, objs) for k in range(5)}
    recs = [
        {"frame": "0", "objects": [det(1, 0, 0, 2.0)], "target": 1},                          # start transient
        {"frame": "1", "objects": [det(1, 0.5, 0, 2.0)], "target": 1},                        # ok
        {"frame": "2", "objects": [det(1, 0, 0, 2.0), det(3, -60, 0, 4.0)], "target": 3},    # group seen, far one chosen
        {"frame": "3", "objects": [det(3, -60, 0, 4.0)], "target": 3},                       # group not detected at all
        {"frame": "4", "objects": [det(1, 0, 0, 2.0)], "target": None},                       # group seen, no target
    ]
    s = score_sequence(recs, gts)
    assert [e["attention"] for e in s.log] == ["transient", "ok", "logic", "seg-miss", "logic"]
    assert s.attention_n == 4 and s.attention_ok == 1
    # No mover in the scene: a target is a false positive's doing.
    still = {"a": gt("a", 0.0, [(1, False, 0, 0, 1.0)]), "b": gt("b", 1.0, [(1, False, 0, 0, 1.0)])}
    s = score_sequence([{"frame": f, "objects": [det(5, 30, 0, 2.0)], "target": 5} for f in ("a", "b")], still)
    assert [e["attention"] for e in s.log] == ["transient", "seg-fp"]


def test_an_off_centre_visible_part_is_counted_and_the_seen_reference_matches_it():
    # An arm raised behind the torso: centre at el -9.4, what the cameras see at el -5.6 (3.8 deg up).
    g = gt("a", 0.0, [(21, True, 50, -9.4, 1.9)])
    g["objects"][0]["visible"] = {"azimuth_rad": D(50), "elevation_rad": D(-5.6), "depth_m": 1.7}
    whole = gt("b", 1.0, [(21, True, 50, -14.2, 1.65)])
    whole["objects"][0]["visible"] = {"azimuth_rad": D(50), "elevation_rad": D(-13.0), "depth_m": 1.6}
    gts = {"a": g, "b": whole}
    recs = [{"frame": "a", "objects": [det(1, 50, -5.8, 1.7)], "target": 1},
            {"frame": "b", "objects": [det(1, 50, -13.2, 1.6)], "target": 1}]
    centre = score_sequence(recs, gts)
    assert (centre.tp, centre.fp, centre.fn) == (1, 1, 1)
    assert (centre.positives, centre.off_centre_seen) == (2, 1)
    assert abs(centre.f1_seen_centroid - 2 * 0.5 / 1.5) < 1e-12
    seen = score_sequence(recs, gts, reference="seen")
    assert (seen.tp, seen.fp, seen.fn) == (2, 0, 0)
    # Errors stay measured against the centre.
    assert abs(sorted(seen.el_err_deg)[-1] - 3.6) < 1e-9
    # Ground truth without the visible part (older spools): centre only, nothing counted hidden.
    for o in (g, whole):
        del o["objects"][0]["visible"]
    old = score_sequence(recs, gts, reference="seen")
    assert (old.tp, old.off_centre_seen, old.f1_seen_centroid) == (1, 0, 1.0)
