"""Scenario files: the world (room, furniture, movers, lights) and the head pose as functions of time.

Frames (docs/frames.md): the world frame IS the neck base frame B (the robot does not move):
origin at the neck pivot, z up, x forward. A rig-frame point is p_B = R_BH (R_HR p_rig + t_HR)
with R_BH = Rz(yaw) Ry(-pitch) Rx(roll). Scenario positions are in B, metres; angles in degrees
only in keys that say _deg. The format is documented in docs/render.md.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from . import native
from .rig import Rig, load_rig, rot_x, rot_y, rot_z, rpy_matrix

REPO = Path(__file__).resolve().parents[2]
LIMITS_DEG = {"yaw": 90.0, "pitch": 40.0, "roll": 30.0}   # docs/frames.md joint ranges


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names the file and the key."""


# ---- validation helpers --------------------------------------------------------------------
class _Node:
    def __init__(self, path: str, key: str, data):
        if not isinstance(data, dict):
            raise ScenarioError(f"{path}: '{key or '<top>'}' must be a mapping")
        self.path, self.key, self.data, self.seen = path, key, data, set()

    def name(self, k):
        return f"{self.key}.{k}" if self.key else k

    def has(self, k):
        return k in self.data

    def raw(self, k, default=None):
        self.seen.add(k)
        return self.data.get(k, default)

    def node(self, k, default=None):
        self.seen.add(k)
        if k not in self.data:
            if default is None:
                raise ScenarioError(f"{self.path}: missing key '{self.name(k)}'")
            return _Node(self.path, self.name(k), default)
        return _Node(self.path, self.name(k), self.data[k])

    def num(self, k, lo, hi, default=None):
        self.seen.add(k)
        v = self.data.get(k, default)
        if v is None:
            raise ScenarioError(f"{self.path}: missing key '{self.name(k)}'")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ScenarioError(f"{self.path}: '{self.name(k)}' must be a finite number, got {v!r}")
        if not lo <= v <= hi:
            raise ScenarioError(f"{self.path}: '{self.name(k)}' = {v} is outside [{lo}, {hi}]")
        return float(v)

    def int(self, k, lo, hi, default=None):
        v = self.num(k, lo, hi, default)
        if v != int(v):
            raise ScenarioError(f"{self.path}: '{self.name(k)}' must be an integer")
        return int(v)

    def vec(self, k, n, lo, hi, default=None):
        self.seen.add(k)
        v = self.data.get(k, default)
        if (not isinstance(v, list) or len(v) != n or
                not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
            raise ScenarioError(f"{self.path}: '{self.name(k)}' must be a list of {n} numbers, got {v!r}")
        if not all(math.isfinite(x) and lo <= x <= hi for x in v):
            raise ScenarioError(f"{self.path}: '{self.name(k)}' = {v} has an entry outside [{lo}, {hi}]")
        return np.array(v, float)

    def list_of_vec(self, k, n, lo, hi):
        self.seen.add(k)
        v = self.data.get(k)
        if not isinstance(v, list) or not v:
            raise ScenarioError(f"{self.path}: '{self.name(k)}' must be a non-empty list")
        tmp = _Node(self.path, self.name(k), {str(i): x for i, x in enumerate(v)})
        return np.array([tmp.vec(str(i), n, lo, hi) for i in range(len(v))])

    def str(self, k, choices=None, default=None):
        self.seen.add(k)
        v = self.data.get(k, default)
        if not isinstance(v, str):
            raise ScenarioError(f"{self.path}: '{self.name(k)}' must be a string, got {v!r}")
        if choices is not None and v not in choices:
            raise ScenarioError(f"{self.path}: '{self.name(k)}' = {v!r} is not one of {sorted(choices)}")
        return v

    def finish(self):
        unknown = sorted(set(self.data) - self.seen)
        if unknown:
            raise ScenarioError(f"{self.path}: unknown key(s) {', '.join(self.name(k) for k in unknown)}")


def _entries(node: _Node, k: str) -> list[_Node]:
    """The mappings of the optional list node[k], each as a _Node named like 'objects[3]'."""
    v = node.raw(k, [])
    if not isinstance(v, list):
        raise ScenarioError(f"{node.path}: '{node.name(k)}' must be a list")
    return [_Node(node.path, f"{node.name(k)}[{i}]", e) for i, e in enumerate(v)]


def _times(node: _Node, k="times_s"):
    v = node.raw(k)
    if not isinstance(v, list) or not v or not all(isinstance(x, (int, float)) for x in v):
        raise ScenarioError(f"{node.path}: '{node.name(k)}' must be a non-empty list of numbers")
    t = np.array(v, float)
    if np.any(np.diff(t) <= 0):
        raise ScenarioError(f"{node.path}: '{node.name(k)}' must be strictly increasing")
    return t


def _smooth_interp(t, times, values, ease):
    """Piecewise interpolation holding the end values; with ease, smoothstep inside each segment
    (zero velocity at every key: people start and stop smoothly)."""
    values = np.asarray(values, float)
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    i = int(np.searchsorted(times, t, side="right")) - 1
    s = (t - times[i]) / (times[i + 1] - times[i])
    if ease:
        s = s * s * (3 - 2 * s)
    return values[i] + s * (values[i + 1] - values[i])


@dataclasses.dataclass
class Schedule:
    """Piecewise-linear scale factor over time (1 if absent)."""
    times_s: np.ndarray | None = None
    scale: np.ndarray | None = None

    def __call__(self, t):
        if self.times_s is None:
            return 1.0
        return float(_smooth_interp(t, self.times_s, self.scale, ease=False))


def _schedule(node: _Node, k="schedule") -> Schedule:
    if not node.has(k):
        node.seen.add(k)
        return Schedule()
    s = node.node(k)
    times = _times(s)
    sc = s.raw("scale")
    if not isinstance(sc, list) or len(sc) != len(times) or not all(
            isinstance(x, (int, float)) and 0 <= x <= 100 for x in sc):
        raise ScenarioError(f"{s.path}: '{s.name('scale')}' must be {len(times)} numbers in [0, 100]")
    s.finish()
    return Schedule(times, np.array(sc, float))


# ---- poses and motions ---------------------------------------------------------------------
Pose = tuple[np.ndarray, np.ndarray]   # (R_WL local->world rotation, p_WL position) [m]


def _rpy_deg(v) -> np.ndarray:
    return rpy_matrix(*np.radians(v))


def _motion(node: _Node) -> Callable[[float], Pose]:
    kind = node.str("type", {"static", "waypoints", "circle", "oscillate", "swing"})
    if kind == "static":
        p = node.vec("position_m", 3, -50, 50)
        R = _rpy_deg(node.vec("rpy_deg", 3, -360, 360, default=[0, 0, 0]))
        node.finish()
        return lambda t: (R, p)
    if kind == "waypoints":
        times = _times(node)
        pos = node.list_of_vec("positions_m", 3, -50, 50)
        if len(pos) != len(times):
            raise ScenarioError(f"{node.path}: '{node.name('positions_m')}' needs {len(times)} entries")
        yaw = node.raw("yaw_deg", 0.0)
        yaw = np.full(len(times), float(yaw)) if isinstance(yaw, (int, float)) else np.array(yaw, float)
        if yaw.shape != times.shape:
            raise ScenarioError(f"{node.path}: '{node.name('yaw_deg')}' must be a number or {len(times)} numbers")
        ease = bool(node.raw("ease", True))
        node.finish()
        return lambda t: (rot_z(math.radians(_smooth_interp(t, times, yaw, ease))),
                          _smooth_interp(t, times, pos, ease))
    period = node.num("period_s", 1e-3, 1e6)
    phase = math.radians(node.num("phase_deg", -360, 360, default=0.0))
    active = node.raw("active_s", [[0.0, 1e9]])
    if (not isinstance(active, list) or not active or not all(
            isinstance(iv, list) and len(iv) == 2 and all(isinstance(x, (int, float)) for x in iv)
            and iv[0] < iv[1] for iv in active)):
        raise ScenarioError(f"{node.path}: '{node.name('active_s')}' must be a list of [start, stop] "
                            f"pairs with start < stop")
    active = [(float(a), float(b)) for a, b in active]

    def phase_at(t):   # the motion runs only inside the active intervals, frozen between them
        run = sum(min(max(t - a, 0.0), b - a) for a, b in active)
        return 2 * math.pi * run / period + phase
    if kind == "circle":
        c = node.vec("center_m", 3, -50, 50)
        r = node.num("radius_m", 0.0, 50)
        node.finish()

        def circle(t):
            a = phase_at(t)
            return rot_z(a + math.pi / 2), c + r * np.array([math.cos(a), math.sin(a), 0.0])
        return circle
    if kind == "oscillate":
        c = node.vec("center_m", 3, -50, 50)
        axis = node.vec("axis", 3, -1, 1)
        amp = node.num("amplitude_m", 0, 10)
        yaw = math.radians(node.num("yaw_deg", -360, 360, default=0.0))
        node.finish()
        axis = axis / max(np.linalg.norm(axis), 1e-12)
        return lambda t: (rot_z(yaw), c + amp * math.sin(phase_at(t)) * axis)
    # swing: rotate about a horizontal axis through the pivot (an arm swinging from the shoulder)
    pivot = node.vec("pivot_m", 3, -50, 50)
    offset = node.vec("offset_m", 3, -5, 5)
    axis = node.vec("axis", 3, -1, 1)
    amp = math.radians(node.num("amplitude_deg", 0, 180))
    rest = math.radians(node.num("rest_deg", -180, 180, default=0.0))
    node.finish()
    axis = axis / max(np.linalg.norm(axis), 1e-12)

    def swing(t):
        ang = rest + amp * math.sin(phase_at(t))
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        R = np.eye(3) + math.sin(ang) * K + (1 - math.cos(ang)) * K @ K   # Rodrigues
        return R, pivot + R @ offset
    return swing


# ---- shapes ---------------------------------------------------------------------------------
@dataclasses.dataclass
class Part:
    type: int
    size: tuple
    material: str
    offset_R: np.ndarray   # part frame in the object frame
    offset_p: np.ndarray


def _shape(node: _Node) -> list[Part]:
    kind = node.str("type", {"box", "sphere", "capsule", "person", "quad"})
    I, z = np.eye(3), np.zeros(3)
    if kind == "box":
        s = node.vec("size_m", 3, 1e-3, 50) / 2
        parts = [Part(native.BOX, tuple(s), node.str("material"), I, z)]
    elif kind == "sphere":
        parts = [Part(native.SPHERE, (node.num("radius_m", 1e-3, 50),), node.str("material"), I, z)]
    elif kind == "capsule":
        r, length = node.num("radius_m", 1e-3, 10), node.num("length_m", 1e-3, 20)
        parts = [Part(native.CAPSULE, (r, length / 2), node.str("material"), I, z)]
    elif kind == "quad":
        s = node.vec("size_m", 2, 1e-3, 50) / 2
        parts = [Part(native.QUAD, tuple(s), node.str("material"), I, z)]
    else:  # person: body capsule + head sphere; origin at half height (feet at -height/2)
        height, r = node.num("height_m", 0.5, 2.5), node.num("radius_m", 0.05, 0.5)
        rh = node.num("head_radius_m", 0.05, 0.3, default=0.11)
        top = height / 2 - 2 * rh - 0.02
        bottom = -height / 2
        half = (top - bottom) / 2 - r
        if half <= 0:
            raise ScenarioError(f"{node.path}: '{node.key}' person too short for its radius")
        parts = [Part(native.CAPSULE, (r, half), node.str("material"), I, np.array([0, 0, (top + bottom) / 2])),
                 Part(native.SPHERE, (rh,), node.str("head_material", default="skin"), I,
                      np.array([0, 0, height / 2 - rh]))]
    node.finish()
    return parts


@dataclasses.dataclass
class SceneObject:
    id: int
    name: str
    parts: list[Part]
    motion: Callable[[float], Pose]

    def pose(self, t) -> Pose:
        return self.motion(t)

    def speeds(self, t, dt=1e-3) -> tuple[float, float]:
        """Linear [m/s] and angular [rad/s] speed by central difference of the scripted pose."""
        (R0, p0), (R1, p1) = self.pose(t - dt), self.pose(t + dt)
        dR = R1 @ R0.T
        ang = math.acos(max(-1.0, min(1.0, (np.trace(dR) - 1) / 2)))
        return float(np.linalg.norm(p1 - p0) / (2 * dt)), ang / (2 * dt)

    def moved(self, t, interval_s) -> bool:
        """Whether the object moved during the frame interval ending at t: its mean linear speed
        over [t - interval_s, t] exceeds 1 mm/s or its mean angular speed 1 mrad/s.

        This, not the instantaneous speed, is what a camera sampling every interval_s can see: a
        ball that starts at t has not moved yet, one that stopped just before t has."""
        (R0, p0), (R1, p1) = self.pose(t - interval_s), self.pose(t)
        ang = math.acos(max(-1.0, min(1.0, (np.trace(R1 @ R0.T) - 1) / 2)))
        return bool(np.linalg.norm(p1 - p0) > 1e-3 * interval_s or ang > 1e-3 * interval_s)


@dataclasses.dataclass
class LightSpec:
    name: str
    motion: Callable[[float], Pose]
    intensity: np.ndarray
    schedule: Schedule


@dataclasses.dataclass
class HeadPose:
    yaw_rad: float
    pitch_rad: float
    roll_rad: float

    def R_BH(self) -> np.ndarray:
        """docs/frames.md: R_BH = Rz(yaw) Ry(-pitch) Rx(roll)."""
        return rot_z(self.yaw_rad) @ rot_y(-self.pitch_rad) @ rot_x(self.roll_rad)


def check_head_limits(pose: HeadPose, where: str) -> HeadPose:
    for k in ("yaw", "pitch", "roll"):
        v = math.degrees(getattr(pose, f"{k}_rad"))
        if not math.isfinite(v) or abs(v) > LIMITS_DEG[k] + 1e-9:
            raise ScenarioError(f"{where}: head {k} {v:.3f} deg is outside ±{LIMITS_DEG[k]} deg")
    return pose


def _head(node: _Node) -> Callable[[float], HeadPose]:
    kind = node.str("type", {"static", "keyframes", "sine", "csv"})
    where = f"{node.path}: '{node.key}'"
    if kind == "static":
        p = HeadPose(*(math.radians(node.num(f"{k}_deg", -360, 360, default=0.0)) for k in ("yaw", "pitch", "roll")))
        node.finish()
        check_head_limits(p, where)
        return lambda t: p
    if kind == "keyframes":
        times = _times(node)
        vals = []
        for k in ("yaw", "pitch", "roll"):
            v = node.raw(f"{k}_deg", [0.0] * len(times))
            if not isinstance(v, list) or len(v) != len(times):
                raise ScenarioError(f"{node.path}: '{node.name(k + '_deg')}' needs {len(times)} numbers")
            vals.append(np.radians(np.array(v, float)))
        ease = bool(node.raw("ease", True))
        node.finish()
        arr = np.stack(vals, axis=1)
        for row in arr:
            check_head_limits(HeadPose(*row), where)
        return lambda t: HeadPose(*_smooth_interp(t, times, arr, ease))
    if kind == "sine":
        amp = [math.radians(node.num(f"{k}_amplitude_deg", 0, 90, default=0.0)) for k in ("yaw", "pitch", "roll")]
        off = [math.radians(node.num(f"{k}_offset_deg", -90, 90, default=0.0)) for k in ("yaw", "pitch", "roll")]
        per = [node.num(f"{k}_period_s", 1e-2, 1e6, default=1.0) for k in ("yaw", "pitch", "roll")]
        start = node.num("start_s", -1e6, 1e6, default=0.0)
        node.finish()
        for k, a, o in zip(("yaw", "pitch", "roll"), amp, off):
            check_head_limits(HeadPose(**{f"{kk}_rad": (a + abs(o) if kk == k else 0.0)
                                          for kk in ("yaw", "pitch", "roll")}), where)
        return lambda t: HeadPose(*(o + a * math.sin(2 * math.pi * max(t - start, 0.0) / p)
                                    for a, o, p in zip(amp, off, per)))
    # csv: stamp_s,yaw_rad,pitch_rad,roll_rad (joint_states.csv or sim_motor's ground truth log)
    path = Path(node.str("path"))
    if not path.is_absolute():
        path = Path(node.path).parent / path
    node.finish()
    try:
        data = np.genfromtxt(path, delimiter=",", names=True)
        cols = [data[c] for c in ("stamp_s", "yaw_rad", "pitch_rad", "roll_rad")]
    except (OSError, ValueError) as e:
        raise ScenarioError(f"{where}: cannot read head CSV {path} (need header "
                            f"stamp_s,yaw_rad,pitch_rad,roll_rad): {e}") from None
    t_s = np.atleast_1d(cols[0])
    arr = np.stack([np.atleast_1d(c) for c in cols[1:]], axis=1)
    if np.any(~np.isfinite(arr)) or np.any(np.diff(t_s) <= 0):
        raise ScenarioError(f"{where}: {path} has non-finite values or non-increasing stamps")
    for row in arr:
        check_head_limits(HeadPose(*row), f"{where} ({path})")
    return lambda t: HeadPose(*_smooth_interp(t, t_s, arr, ease=False))


# ---- materials -----------------------------------------------------------------------------
def _material(node: _Node) -> dict:
    m = {"pattern": native.PATTERNS[node.str("pattern", set(native.PATTERNS), default="flat")],
         "color_a": node.vec("color_a", 3, 0, 1),
         "color_b": node.vec("color_b", 3, 0, 1, default=[0, 0, 0]),
         "scale_m": node.num("scale_m", 1e-3, 100, default=0.5),
         "detail": node.num("detail", 0, 1, default=0.25),
         "emissive": node.vec("emissive", 3, 0, 1000, default=[0, 0, 0])}
    m["emissive_schedule"] = _schedule(node)
    node.finish()
    return m


@dataclasses.dataclass
class CameraEffects:
    exposure: float
    noise_sigma_dn: float
    vignette: float
    motion_blur_samples: int
    shutter_s: float


@dataclasses.dataclass
class LmsSpec:
    enabled: bool
    position_m: np.ndarray     # base frame
    yaw_deg: float             # direction of the 0 deg beam (scan is -90..+90 about it)
    systematic_mm: float
    sigma_mm: float
    max_range_m: float


WALLS = {"x_neg": 0, "x_pos": 1, "y_neg": 2, "y_pos": 3, "floor": 4, "ceiling": 5}


@dataclasses.dataclass
class Scenario:
    path: str
    name: str
    description: str
    rig: Rig
    fps: float
    frames: int
    seed: int
    effects: CameraEffects
    lms: LmsSpec
    head: Callable[[float], HeadPose]
    room_center: np.ndarray
    room_half: np.ndarray
    room_materials: list[str]
    windows: list[dict]
    materials: dict[str, dict]
    lights: list[LightSpec]
    ambient: np.ndarray
    ambient_schedule: Schedule
    objects: list[SceneObject]

    def stamp_s(self, frame: int) -> float:
        return frame / self.fps

    def world_at(self, t: float) -> "World":
        return World.build(self, t)


def _merge(base: dict, over: dict) -> dict:
    """Scenario over its base: mappings merge key by key, 'objects' and 'lights' lists concatenate
    (an entry with the same name replaces the base's), anything else is replaced."""
    out = dict(base)
    for k, v in over.items():
        if k in ("objects", "lights") and isinstance(v, list) and isinstance(base.get(k), list):
            names = {e.get("name") for e in v if isinstance(e, dict)}
            out[k] = [e for e in base[k] if not (isinstance(e, dict) and e.get("name") in names)] + v
        elif isinstance(v, dict) and isinstance(base.get(k), dict):
            out[k] = _merge(base[k], v)
        else:
            out[k] = v
    return out


def _read_yaml(path: Path) -> dict:
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read scenario: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise ScenarioError(f"{path}: not valid YAML: {e}") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario must be a YAML mapping")
    base = data.pop("base", None)
    if base is not None:
        bp = Path(base) if Path(base).is_absolute() else path.parent / base
        data = _merge(_read_yaml(bp), data)
    return data


def load_scenario(path: str | Path, rig: Rig | None = None) -> Scenario:
    path = Path(path)
    top = _Node(str(path), "", _read_yaml(path))
    if top.int("format_version", 1, 1000) != 1:
        raise ScenarioError(f"{path}: format_version must be 1")
    name = top.str("name")
    desc = top.str("description", default="")
    rig_path = top.str("rig", default="calib/default_rig.yaml")
    rp = Path(rig_path) if Path(rig_path).is_absolute() else REPO / rig_path
    rig = rig or load_rig(rp)
    fps = top.num("fps", 0.1, 1000, default=6.0)
    frames = top.int("frames", 1, 100000)
    seed = top.int("seed", 0, 2**31 - 1, default=1)
    cn = top.node("camera", {})
    effects = CameraEffects(exposure=cn.num("exposure", 0, 1000, default=1.0),
                            noise_sigma_dn=cn.num("noise_sigma_dn", 0, 50, default=1.5),
                            vignette=cn.num("vignette", 0, 1, default=0.25),
                            motion_blur_samples=cn.int("motion_blur_samples", 1, 16, default=1),
                            shutter_s=cn.num("shutter_s", 0, 1, default=0.03))
    cn.finish()
    ln = top.node("lms", {})
    # Default: the scanner stands on the base at the height of F2 at zero head pose.
    f2_zero = rig.mount_rotation @ rig.f2_m + rig.mount_translation_m
    lms = LmsSpec(enabled=bool(ln.raw("enabled", True)),
                  position_m=ln.vec("position_m", 3, -50, 50, default=list(f2_zero)),
                  yaw_deg=ln.num("yaw_deg", -180, 180, default=0.0),
                  systematic_mm=ln.num("systematic_mm", 0, 1000, default=35.0),
                  sigma_mm=ln.num("sigma_mm", 0, 1000, default=10.0),
                  max_range_m=ln.num("max_range_m", 0.1, 80, default=8.0))
    ln.finish()
    head = _head(top.node("head", {"type": "static"}))

    mats_node = top.node("materials", {})
    materials = {}
    for k in list(mats_node.data):
        materials[k] = _material(mats_node.node(k))
    mats_node.finish()

    rn = top.node("room")
    xr, yr = rn.vec("x_m", 2, -50, 50), rn.vec("y_m", 2, -50, 50)
    floor, height = rn.num("floor_z_m", -20, 0), rn.num("height_m", 0.5, 20)
    if xr[0] >= 0 or xr[1] <= 0 or yr[0] >= 0 or yr[1] <= 0 or floor + height <= 0.3:
        raise ScenarioError(f"{path}: the room must contain the head (x_m, y_m around 0, ceiling above it)")
    rm = rn.node("materials")
    room_mats = [None] * 6
    for k, i in WALLS.items():
        room_mats[i] = rm.str(k)
    rm.finish()
    windows = []
    for wn in _entries(rn, "windows"):
        windows.append({"wall": wn.str("wall", {"x_neg", "x_pos", "y_neg", "y_pos"}),
                        "center_m": wn.vec("center_m", 2, -50, 50), "size_m": wn.vec("size_m", 2, 0.01, 50),
                        "material": wn.str("material")})
        wn.finish()
    rn.finish()

    lights = []
    for n in _entries(top, "lights"):
        inten = n.raw("intensity")
        if isinstance(inten, (int, float)):
            inten = [inten] * 3
        n.data["intensity"] = inten
        lights.append(LightSpec(name=n.str("name"), motion=_motion(n.node("motion")),
                                intensity=n.vec("intensity", 3, 0, 1e4), schedule=_schedule(n)))
        n.finish()
    an = top.node("ambient", {"rgb": [0.15, 0.15, 0.15]})
    ambient, amb_sched = an.vec("rgb", 3, 0, 100), _schedule(an)
    an.finish()

    objects, ids = [], set()
    for n in _entries(top, "objects"):
        oid = n.int("id", 1, 65535)
        if oid in ids:
            raise ScenarioError(f"{path}: '{n.name('id')}' {oid} is used twice")
        ids.add(oid)
        objects.append(SceneObject(id=oid, name=n.str("name"), parts=_shape(n.node("shape")),
                                   motion=_motion(n.node("motion"))))
        n.finish()
    top.finish()

    used = set(room_mats) | {w["material"] for w in windows} | {p.material for o in objects for p in o.parts}
    missing = sorted(used - set(materials))
    if missing:
        raise ScenarioError(f"{path}: material(s) {', '.join(missing)} used but not defined under 'materials'")
    sc = Scenario(path=str(path), name=name, description=desc, rig=rig, fps=fps, frames=frames,
                  seed=seed, effects=effects, lms=lms, head=head,
                  room_center=np.array([(xr[0] + xr[1]) / 2, (yr[0] + yr[1]) / 2, floor + height / 2]),
                  room_half=np.array([(xr[1] - xr[0]) / 2, (yr[1] - yr[0]) / 2, height / 2]),
                  room_materials=room_mats, windows=windows, materials=materials, lights=lights,
                  ambient=ambient, ambient_schedule=amb_sched, objects=objects)
    for f in range(frames):   # evaluate every scripted head pose once: fail now, not mid-render
        check_head_limits(head(sc.stamp_s(f)), f"{path}: 'head' at frame {f}")
    check_inside_room(sc)
    check_no_interpenetration(sc)
    return sc


def _part_points(part: Part, R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Points whose bounding box is the part's (base frame, m): corners, or axis ends ± radius."""
    Rp, c = R @ part.offset_R, p + R @ part.offset_p
    if part.type in (native.BOX, native.QUAD):
        sz = part.size[2] if part.type == native.BOX else 0.0
        corners = np.array([[x, y, z] for x in (-part.size[0], part.size[0]) for y in (-part.size[1], part.size[1])
                            for z in (-sz, sz)])
        return c + corners @ Rp.T
    radius = part.size[0]
    ends = [c] if part.type == native.SPHERE else [c - Rp[:, 2] * part.size[1], c + Rp[:, 2] * part.size[1]]
    return np.array([e + s * radius * ax for e in ends for ax in np.eye(3) for s in (-1, 1)])


def check_inside_room(sc: Scenario, tolerance_m: float = 0.01) -> None:
    """Every object that moves stays inside the room's walls, floor and ceiling at every frame.

    The renderer would draw a mover passing through a wall (the ground truth still scoring it where
    no camera can see it): refuse the scenario instead. A static object may be built into a wall
    (the room's sofa is); a mover may graze one within tolerance_m."""
    lo, hi = sc.room_center - sc.room_half - tolerance_m, sc.room_center + sc.room_half + tolerance_m
    for o in sc.objects:
        poses = [o.pose(sc.stamp_s(f)) for f in range(sc.frames)]
        if all(np.array_equal(R, poses[0][0]) and np.array_equal(p, poses[0][1]) for R, p in poses):
            continue
        for frame, (R, p) in enumerate(poses):
            for part in o.parts:
                pts = _part_points(part, R, p)
                for axis, name in enumerate(("x", "y", "z")):
                    v_lo, v_hi = pts[:, axis].min(), pts[:, axis].max()
                    if v_lo < lo[axis] or v_hi > hi[axis]:
                        bad = v_lo if v_lo < lo[axis] else v_hi
                        raise ScenarioError(
                            f"{sc.path}: object '{o.name}' (id {o.id}) leaves the room at frame {frame} "
                            f"(t = {sc.stamp_s(frame):.2f} s): {name} = {bad:.3f} m is outside the room's "
                            f"[{lo[axis] + tolerance_m:.3f}, {hi[axis] - tolerance_m:.3f}] m")


def _core_segment(part: Part, R: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
    """A round part as the segment its surface is `radius` around (a sphere: one point); None for
    boxes and quads, which the interpenetration check leaves out."""
    if part.type not in (native.SPHERE, native.CAPSULE):
        return None
    Rp, c = R @ part.offset_R, p + R @ part.offset_p
    half = 0.0 if part.type == native.SPHERE else part.size[1]
    return c - Rp[:, 2] * half, c + Rp[:, 2] * half, part.size[0]


def _segment_distance(a0, a1, b0, b1) -> float:
    """Shortest distance between segments a0a1 and b0b1 (either may be a point)."""
    u, v, w = a1 - a0, b1 - b0, a0 - b0
    uu, uv, vv, uw, vw = u @ u, u @ v, v @ v, u @ w, v @ w
    den = uu * vv - uv * uv
    s = np.clip((uv * vw - vv * uw) / den, 0.0, 1.0) if den > 1e-12 else 0.0
    t = np.clip((uv * s + vw) / vv, 0.0, 1.0) if vv > 1e-12 else 0.0
    s = np.clip((uv * t - uw) / uu, 0.0, 1.0) if uu > 1e-12 else 0.0   # s again for the clipped t
    return float(np.linalg.norm(a0 + s * u - b0 - t * v))


def check_no_interpenetration(sc: Scenario, tolerance_m: float = 0.005, substeps: int = 4) -> None:
    """No moving object passes through another one (round parts: spheres and capsules).

    The renderer would draw an arm swinging through its own torso, and the ground truth would score
    its centre where the body hides it: refuse the scenario instead. Checked at every frame and
    `substeps` times in between (a swing can pass through and out within one frame interval)."""
    times = [sc.stamp_s(0) + k / (sc.fps * substeps) for k in range((sc.frames - 1) * substeps + 1)]
    # Each object's round parts as core segments, once per instant (not once per pair).
    segments = []
    for o in sc.objects:
        per_time = []
        for t in times:
            R, p = o.pose(t)
            per_time.append([seg for part in o.parts if (seg := _core_segment(part, R, p)) is not None])
        segments.append(per_time)
    for i, a in enumerate(sc.objects):
        for j in range(i + 1, len(sc.objects)):
            b = sc.objects[j]
            for k, t in enumerate(times):
                for sa in segments[i][k]:
                    for sb in segments[j][k]:
                        gap = _segment_distance(sa[0], sa[1], sb[0], sb[1]) - sa[2] - sb[2]
                        if gap < -tolerance_m:
                            raise ScenarioError(
                                f"{sc.path}: objects '{a.name}' (id {a.id}) and '{b.name}' (id {b.id}) "
                                f"pass through each other at t = {t:.3f} s (frame {t * sc.fps:.2f}): "
                                f"{-gap:.3f} m deep")


# ---- the world at one instant ----------------------------------------------------------------
@dataclasses.dataclass
class World:
    """Everything in the base frame at time t, ready to be expressed in the rig frame."""
    t: float
    prims: list[dict]          # type, id, material idx list, size, R_WL, p_WL (world pose)
    materials: list[dict]
    lights: list[dict]         # pos_m (world), intensity
    ambient: np.ndarray
    object_poses: dict[int, Pose]

    @staticmethod
    def build(sc: Scenario, t: float) -> "World":
        names = list(sc.materials)
        index = {n: i for i, n in enumerate(names)}
        mats = []
        for n in names:
            m = dict(sc.materials[n])
            m["emissive"] = np.asarray(m["emissive"]) * m["emissive_schedule"](t)
            mats.append(m)
        I = np.eye(3)
        prims = [{"type": native.ROOM, "id": 0, "material": [index[m] for m in sc.room_materials],
                  "size": tuple(sc.room_half), "R": I, "p": sc.room_center}]
        c, h = sc.room_center, sc.room_half
        for w in sc.windows:
            along, z = w["center_m"]
            inset = 2e-3   # just inside the wall so the quad wins over the wall
            if w["wall"] in ("x_neg", "x_pos"):
                x = c[0] + (h[0] - inset) * (1 if w["wall"] == "x_pos" else -1)
                R, p = rot_y(math.pi / 2), np.array([x, along, z])    # quad normal along x
                size = (w["size_m"][1] / 2, w["size_m"][0] / 2)       # local x = world -z
            else:
                y = c[1] + (h[1] - inset) * (1 if w["wall"] == "y_pos" else -1)
                R, p = rot_x(math.pi / 2), np.array([along, y, z])    # quad normal along y
                size = (w["size_m"][0] / 2, w["size_m"][1] / 2)
            prims.append({"type": native.QUAD, "id": 0, "material": [index[w["material"]]],
                          "size": size, "R": R, "p": p})
        poses = {}
        for o in sc.objects:
            R, p = o.pose(t)
            poses[o.id] = (R, p)
            for part in o.parts:
                prims.append({"type": part.type, "id": o.id, "material": [index[part.material]],
                              "size": part.size, "R": R @ part.offset_R, "p": p + R @ part.offset_p})
        lights = [{"pos_m": light.motion(t)[1], "intensity": light.intensity * light.schedule(t)}
                  for light in sc.lights]
        return World(t=t, prims=prims, materials=mats, lights=lights,
                     ambient=sc.ambient * sc.ambient_schedule(t), object_poses=poses)


def rig_in_base(rig: Rig, head: HeadPose) -> tuple[np.ndarray, np.ndarray]:
    """(R_BR, t_BR): p_B = R_BR p_rig + t_BR (docs/frames.md mounting, then head pose)."""
    R_BH = head.R_BH()
    return R_BH @ rig.mount_rotation, R_BH @ rig.mount_translation_m


def pack_in_rig(world: World, rig: Rig, head: HeadPose) -> native.PackedScene:
    """Express the world in the rig frame (the precomputed rays never change)."""
    R_BR, t_BR = rig_in_base(rig, head)
    prims = []
    for p in world.prims:
        # p_local = R_WL^T (R_BR p_rig + t_BR - p_WL)
        prims.append({"type": p["type"], "id": p["id"], "material": p["material"], "size": p["size"],
                      "rot": p["R"].T @ R_BR, "trans": p["R"].T @ (t_BR - p["p"])})
    lights = [{"pos_m": R_BR.T @ (lt["pos_m"] - t_BR), "intensity": lt["intensity"]} for lt in world.lights]
    return native.PackedScene(prims, world.materials, lights, world.ambient)
