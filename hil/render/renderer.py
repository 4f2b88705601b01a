"""Stereo renderer: per-rig precomputed mirror rays (optics.py) + per-frame scene hits (native core).

Per rig and image size, every pixel of both cameras is traced once through the mirror (numerical
intersection and reflection, in the rig frame). Per frame, the world is expressed in the rig frame
(head pose and mounting), so the rays never change; only the scene intersection runs.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from pathlib import Path

import numpy as np

from . import native, optics
from .rig import Rig
from .scene import HeadPose, Scenario, World, pack_in_rig, rig_in_base

CAMERAS = ("omni1", "omni3")
OUT_NAMES = {"omni1": "cam1", "omni3": "cam3"}


@dataclasses.dataclass
class RayTable:
    """One camera's pixels, row-major: kind (uint8), origin = mirror point, unit direction
    (float32, rig frame). Misses and camera-body pixels have zero rays (not traced)."""
    width_px: int
    height_px: int
    kind: np.ndarray
    origins: np.ndarray
    dirs: np.ndarray
    rim_radius_px: float


def _cache_dir() -> Path:
    return Path(os.environ.get("PANOHEAD_RENDER_CACHE", Path.home() / ".cache" / "panohead" / "render"))


def build_ray_table(cam, use_cache: bool = True) -> RayTable:
    k = cam.intrinsics
    # The key covers everything the rays depend on: camera parameters and the tracer's source.
    key = hashlib.sha256(repr((cam.name, cam.viewpoint_m.tolist(), dataclasses.astuple(cam.mirror),
                               dataclasses.astuple(k))).encode() +
                         Path(optics.__file__).read_bytes()).hexdigest()[:24]
    path = _cache_dir() / f"rays-{cam.name}-{k.width_px}x{k.height_px}-{key}.npz"
    if use_cache and path.exists():
        try:
            z = np.load(path)
            return RayTable(k.width_px, k.height_px, z["kind"], z["origins"], z["dirs"], float(z["rim"]))
        except (OSError, ValueError, KeyError):
            pass   # a damaged cache entry is simply rebuilt
    tr = optics.trace_image(cam)
    ok = tr.kind == optics.KIND_MIRROR
    origins = np.zeros((tr.kind.size, 3), np.float32)
    dirs = np.zeros((tr.kind.size, 3), np.float32)
    origins[ok] = tr.mirror_m[ok]
    dirs[ok] = tr.dir_out[ok]
    # Rim radius in pixels: the farthest mirror pixel from the principal point (vignetting scale).
    v, u = np.divmod(np.nonzero(tr.kind != optics.KIND_MISS)[0], k.width_px)
    rim = float(np.max(np.hypot(u - k.cx_px, v - k.cy_px))) if u.size else 1.0
    table = RayTable(k.width_px, k.height_px, tr.kind, origins, dirs, rim)
    if use_cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
            np.savez(tmp, kind=table.kind, origins=origins, dirs=dirs, rim=rim)
            os.replace(tmp, path)
        except OSError:
            pass   # caching is an optimisation only
    return table


def azimuth_elevation_depth(rig: Rig, p_rig: np.ndarray) -> tuple[float, float, float]:
    """docs/frames.md: alpha = atan2(y, x), eps = atan2(z - h, sqrt(x^2 + y^2)), depth = sqrt(x^2 + y^2),
    seen from F2 in the rig frame."""
    depth = math.hypot(p_rig[0], p_rig[1])
    return math.atan2(p_rig[1], p_rig[0]), math.atan2(p_rig[2] - rig.h_m, depth), depth


def visible_part(rig: Rig, surface: dict, obj_id: int) -> dict | None:
    """Centroid of the points of an object the two cameras see (their pixels' hit points, pooled):
    where a detector of what is seen finds it. It differs from the object's centre when part of the
    object is hidden (an arm raised behind the torso) or foreshortened. None when neither sees it."""
    total, n = np.zeros(3), 0
    for sums, counts in surface.values():
        if obj_id < len(counts):
            total += sums[obj_id]
            n += int(counts[obj_id])
    if n == 0:
        return None
    p = total / n
    az, el, depth = azimuth_elevation_depth(rig, p)
    return {"position_rig_m": p.tolist(), "azimuth_rad": az, "elevation_rad": el, "depth_m": depth}


@dataclasses.dataclass
class Frame:
    index: int
    stamp_s: float
    head: HeadPose
    images: dict[str, np.ndarray]   # camera -> (H, W, 3) uint8 RGB
    masks: dict[str, np.ndarray]    # camera -> (H, W) uint16 object id (0 = none)
    objects: list[dict]             # ground truth per object
    scan: dict | None               # simulated LMS-291 scan


class StereoRenderer:
    def __init__(self, rig: Rig, size: tuple[int, int] | None = None, threads: int = 2,
                 use_cache: bool = True):
        native.load()   # fail early, with the build hint, if the core is not built
        self.rig = rig.with_size(*size) if size else rig
        self.threads = threads
        self.tables = {c: build_ray_table(self.rig.cameras[c], use_cache) for c in CAMERAS}

    def _post(self, cam: str, sc_effects, seed: int, noise: bool = True) -> native.Post:
        k = self.rig.cameras[cam].intrinsics
        t = self.tables[cam]
        return native.Post(k.width_px, k.height_px, k.cx_px, k.cy_px, sc_effects.vignette,
                           t.rim_radius_px, sc_effects.exposure,
                           sc_effects.noise_sigma_dn if noise else 0.0, seed)

    def render_world(self, world: World, head: HeadPose, effects, seed: int,
                     noise: bool = True, surface: dict | None = None) -> tuple[dict, dict]:
        """Images and id masks of both cameras for one world state and head pose. With `surface`
        (a dict), also the sums of the hit points of each object's pixels: surface[camera] =
        (per-id (n, 3) sums of rig-frame points [m], per-id pixel counts)."""
        packed = pack_in_rig(world, self.rig, head)
        images, masks = {}, {}
        for i, cam in enumerate(CAMERAS):
            t = self.tables[cam]
            rgb, ids, dist = native.render(packed, t.origins, t.dirs, t.kind,
                                           self._post(cam, effects, seed * 2 + i, noise),
                                           want_dist=surface is not None, threads=self.threads)
            images[cam] = rgb.reshape(t.height_px, t.width_px, 3)
            masks[cam] = ids.reshape(t.height_px, t.width_px)
            if surface is not None:
                sel = np.flatnonzero(ids)
                p = t.origins[sel].astype(np.float64) + dist[sel, None].astype(np.float64) * t.dirs[sel]
                n = int(ids.max()) + 1 if sel.size else 1
                sums = np.stack([np.bincount(ids[sel], weights=p[:, k], minlength=n) for k in range(3)], axis=1)
                surface[cam] = (sums, np.bincount(ids[sel], minlength=n))
        return images, masks

    def render_frame(self, sc: Scenario, index: int, head: HeadPose | None = None) -> Frame:
        """Frame `index` of the scenario. head overrides the scripted pose (e.g. sim_motor's truth)."""
        t = sc.stamp_s(index)
        override = head
        head = override or sc.head(t)
        world = sc.world_at(t)
        seed = (sc.seed * 1000003 + index) & 0x7FFFFFFF
        fx = sc.effects
        surface: dict = {}
        if fx.motion_blur_samples > 1:
            # Average noise-free sub-exposures across the shutter, then add one frame of noise.
            acc = None
            for s in range(fx.motion_blur_samples):
                ts = t + fx.shutter_s * (s / (fx.motion_blur_samples - 1) - 0.5)
                imgs, _ = self.render_world(sc.world_at(ts), override or sc.head(ts),
                                            fx, seed, noise=False)
                acc = {c: imgs[c].astype(np.float32) for c in imgs} if acc is None else \
                    {c: acc[c] + imgs[c] for c in imgs}
            _, masks = self.render_world(world, head, fx, seed, noise=False, surface=surface)
            rng = np.random.default_rng(seed)
            images = {c: np.clip(acc[c] / fx.motion_blur_samples +
                                 rng.normal(0, fx.noise_sigma_dn, acc[c].shape) + 0.5, 0, 255).astype(np.uint8)
                      for c in acc}
        else:
            images, masks = self.render_world(world, head, fx, seed, surface=surface)
        return Frame(index=index, stamp_s=t, head=head, images=images, masks=masks,
                     objects=self.ground_truth(sc, world, head, masks, surface),
                     scan=self.lms_scan(sc, world, head, index) if sc.lms.enabled else None)

    def ground_truth(self, sc: Scenario, world: World, head: HeadPose, masks: dict,
                     surface: dict | None = None) -> list[dict]:
        R_BR, t_BR = rig_in_base(self.rig, head)
        stats = {}
        for cam, m in masks.items():
            flat = m.ravel()
            n_ids = max(int(flat.max()) + 1, max((o.id for o in sc.objects), default=0) + 1)
            count = np.bincount(flat, minlength=n_ids)
            # Centroids only over object pixels (id > 0): a small subset of the image.
            sel = np.flatnonzero(flat)
            v, u = np.divmod(sel, m.shape[1])
            su = np.bincount(flat[sel], weights=u, minlength=n_ids)
            sv = np.bincount(flat[sel], weights=v, minlength=n_ids)
            stats[cam] = (count, su, sv)
        out = []
        for o in sc.objects:
            R, p_b = world.object_poses[o.id]
            p_rig = R_BR.T @ (p_b - t_BR)
            az, el, depth = azimuth_elevation_depth(self.rig, p_rig)
            lin, ang = o.speeds(world.t)
            entry = {"id": o.id, "name": o.name, "moving": o.moved(world.t, 1.0 / sc.fps),
                     "speed_m_s": lin, "angular_speed_rad_s": ang,
                     "position_base_m": p_b.tolist(), "position_rig_m": p_rig.tolist(),
                     "azimuth_rad": az, "elevation_rad": el, "depth_m": depth, "pixels": {}}
            for cam, (count, su, sv) in stats.items():
                n = int(count[o.id])
                entry["pixels"][OUT_NAMES[cam]] = {
                    "count": n, "centroid_u_px": float(su[o.id] / n) if n else None,
                    "centroid_v_px": float(sv[o.id] / n) if n else None}
            if surface:
                entry["visible"] = visible_part(self.rig, surface, o.id)
            out.append(entry)
        return out

    def lms_scan(self, sc: Scenario, world: World, head: HeadPose, index: int) -> dict:
        """SICK LMS-291 in the horizontal plane of the head's F2 (at zero pose), fixed on the base:
        180 deg field, 0.5 deg steps (361 beams), range = truth + per-beam systematic offset
        (uniform within ±systematic_mm, fixed per scenario seed) + Gaussian noise sigma_mm, 1 mm
        resolution (mm mode); no return beyond max_range_m (NaN)."""
        L = sc.lms
        ang_deg = np.arange(-90.0, 90.0 + 1e-9, 0.5)
        a = np.radians(ang_deg + L.yaw_deg)
        d_b = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
        R_BR, t_BR = rig_in_base(self.rig, head)
        o_rig = np.repeat((R_BR.T @ (L.position_m - t_BR))[None], len(a), axis=0).astype(np.float32)
        d_rig = np.ascontiguousarray((d_b @ R_BR).astype(np.float32))   # R_BR^T d for each row
        packed = pack_in_rig(world, self.rig, head)
        _, ids, dist = native.render(packed, np.ascontiguousarray(o_rig), d_rig, None, None,
                                     want_rgb=False, want_ids=True, want_dist=True, threads=1)
        rng_sys = np.random.default_rng(sc.seed + 77)
        systematic = rng_sys.uniform(-L.systematic_mm, L.systematic_mm, len(a)) * 1e-3
        rng = np.random.default_rng((sc.seed * 7919 + index) & 0x7FFFFFFF)
        true_m = dist.astype(float)
        meas = true_m + systematic + rng.normal(0.0, L.sigma_mm * 1e-3, len(a))
        meas = np.round(meas * 1000.0) / 1000.0
        meas[~np.isfinite(true_m) | (true_m > L.max_range_m)] = np.nan
        return {"frame": "base", "origin_m": L.position_m.tolist(), "angle_min_rad": float(a[0]),
                "angle_increment_rad": math.radians(0.5), "ranges_m": [None if not np.isfinite(x) else x for x in meas],
                "true_ranges_m": [None if not np.isfinite(x) else float(x) for x in true_m],
                "ids": ids.astype(int).tolist()}
