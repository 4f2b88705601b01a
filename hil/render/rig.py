"""Rig file loader for the renderer (format: docs/frames.md and calib/default_rig.yaml).

Deliberately independent of vision_pc's loader (issue #7): its own small validating reader that
names the file, the key and the problem, and rejects unknown keys.

Frames (docs/frames.md): rig frame, z up, x from the virtual 2-omni axis toward 1-omni, origin at
the virtual 2-omni pinhole. Viewpoints F1 = (D_H, 0, h), F3 = (0, 0, h + D_V); each camera's pinhole
is c below its viewpoint, looking up +z; its mirror is the upper sheet of z'^2/a^2 - r^2/b^2 = 1
with z' measured from the midpoint of the foci.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import yaml


class RigError(ValueError):
    """A rig file that cannot be used; the message names the file and the key."""


@dataclasses.dataclass(frozen=True)
class Mirror:
    a_m: float
    b_m: float
    r_min_m: float
    r_max_m: float

    @property
    def c_m(self) -> float:
        """Focal distance between the two foci, c = 2 sqrt(a^2 + b^2)."""
        return 2.0 * math.hypot(self.a_m, self.b_m)


@dataclasses.dataclass(frozen=True)
class Intrinsics:
    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    skew: float
    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0

    def scaled(self, width_px: int, height_px: int) -> "Intrinsics":
        """Intrinsics of the same sensor resampled to width x height (pixel centres at integers:
        u' = (u + 0.5) s - 0.5). The aspect ratio must be kept so pixels stay square-equivalent."""
        sx = width_px / self.width_px
        sy = height_px / self.height_px
        if abs(sx - sy) > 1e-9:
            raise RigError(f"size {width_px}x{height_px} changes the aspect ratio of "
                           f"{self.width_px}x{self.height_px}")
        return dataclasses.replace(
            self, width_px=width_px, height_px=height_px, fx_px=self.fx_px * sx,
            fy_px=self.fy_px * sy, cx_px=(self.cx_px + 0.5) * sx - 0.5,
            cy_px=(self.cy_px + 0.5) * sy - 0.5, skew=self.skew * sx)


@dataclasses.dataclass(frozen=True)
class Camera:
    name: str                 # "omni1" or "omni3"
    viewpoint_m: np.ndarray   # F (rig frame), the mirror's outer focus
    mirror: Mirror
    intrinsics: Intrinsics

    @property
    def pinhole_m(self) -> np.ndarray:
        """Camera pinhole: c below the viewpoint on the mirror axis."""
        return self.viewpoint_m - np.array([0.0, 0.0, self.mirror.c_m])

    @property
    def z_mid_m(self) -> float:
        """Height (rig frame) of the midpoint between the foci: origin of the mirror's z'."""
        return float(self.viewpoint_m[2]) - 0.5 * self.mirror.c_m

    def with_size(self, width_px: int, height_px: int) -> "Camera":
        return dataclasses.replace(self, intrinsics=self.intrinsics.scaled(width_px, height_px))


@dataclasses.dataclass(frozen=True)
class Rig:
    path: str
    h_m: float
    d_h_m: float
    d_v_m: float
    cameras: dict[str, Camera]
    mount_translation_m: np.ndarray   # t_HR
    mount_rotation: np.ndarray        # R_HR (3x3)

    @property
    def f2_m(self) -> np.ndarray:
        """Virtual 2-omni viewpoint F2 = (0, 0, h): origin of azimuth/elevation (docs/frames.md)."""
        return np.array([0.0, 0.0, self.h_m])

    def with_size(self, width_px: int, height_px: int) -> "Rig":
        return dataclasses.replace(
            self, cameras={k: c.with_size(width_px, height_px) for k, c in self.cameras.items()})


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=float)


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)


def rpy_matrix(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """Fixed-axis roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll) (the usual URDF convention),
    used for the rig file's `mounting.rotation_rpy_rad: [roll, pitch, yaw]`."""
    return rot_z(yaw_rad) @ rot_y(pitch_rad) @ rot_x(roll_rad)


class _Section:
    """A mapping from the YAML file that remembers its path and which keys were read."""

    def __init__(self, path: str, key: str, data):
        self.path, self.key = path, key
        if not isinstance(data, dict):
            raise RigError(f"{path}: '{key}' must be a mapping, got {type(data).__name__}")
        self.data, self.seen = data, set()

    def _name(self, k: str) -> str:
        return f"{self.key}.{k}" if self.key else k

    def section(self, k: str) -> "_Section":
        self.seen.add(k)
        if k not in self.data:
            raise RigError(f"{self.path}: missing key '{self._name(k)}'")
        return _Section(self.path, self._name(k), self.data[k])

    def number(self, k: str, lo: float, hi: float, default: float | None = None) -> float:
        self.seen.add(k)
        if k not in self.data:
            if default is None:
                raise RigError(f"{self.path}: missing key '{self._name(k)}'")
            return default
        v = self.data[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise RigError(f"{self.path}: '{self._name(k)}' must be a finite number, got {v!r}")
        if not lo <= v <= hi:
            raise RigError(f"{self.path}: '{self._name(k)}' = {v} is outside [{lo}, {hi}]")
        return float(v)

    def integer(self, k: str, lo: int, hi: int) -> int:
        v = self.number(k, lo, hi)
        if v != int(v):
            raise RigError(f"{self.path}: '{self._name(k)}' must be an integer, got {v}")
        return int(v)

    def vector3(self, k: str, bound: float) -> np.ndarray:
        self.seen.add(k)
        v = self.data.get(k)
        if (not isinstance(v, list) or len(v) != 3 or
                not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
            raise RigError(f"{self.path}: '{self._name(k)}' must be a list of 3 numbers, got {v!r}")
        if not all(math.isfinite(x) and abs(x) <= bound for x in v):
            raise RigError(f"{self.path}: '{self._name(k)}' = {v} has an entry outside ±{bound}")
        return np.array(v, dtype=float)

    def finish(self) -> None:
        unknown = sorted(set(self.data) - self.seen)
        if unknown:
            raise RigError(f"{self.path}: unknown key(s) {', '.join(self._name(k) for k in unknown)}")


def _mirror(s: _Section) -> Mirror:
    m = Mirror(a_m=s.number("a_m", 1e-4, 1.0), b_m=s.number("b_m", 1e-4, 1.0),
               r_min_m=s.number("r_min_m", 0.0, 1.0), r_max_m=s.number("r_max_m", 1e-4, 1.0))
    s.finish()
    if m.r_min_m >= m.r_max_m:
        raise RigError(f"{s.path}: '{s.key}.r_min_m' ({m.r_min_m}) must be below r_max_m ({m.r_max_m})")
    return m


def _intrinsics(s: _Section, d: _Section) -> Intrinsics:
    k = Intrinsics(width_px=s.integer("width_px", 16, 20000),
                   height_px=s.integer("height_px", 16, 20000),
                   fx_px=s.number("fx_px", 1.0, 1e6), fy_px=s.number("fy_px", 1.0, 1e6),
                   cx_px=s.number("cx_px", -1e5, 1e5), cy_px=s.number("cy_px", -1e5, 1e5),
                   skew=s.number("skew", -1e4, 1e4, default=0.0),
                   k1=d.number("k1", -10, 10), k2=d.number("k2", -10, 10),
                   p1=d.number("p1", -1, 1), p2=d.number("p2", -1, 1))
    s.finish()
    d.finish()
    return k


def load_rig(path: str | Path) -> Rig:
    """Read and validate a rig file. Raises RigError naming the file and key on any problem."""
    path = str(path)
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise RigError(f"{path}: cannot read rig file: {e.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise RigError(f"{path}: not valid YAML: {e}") from None
    top = _Section(path, "", data if data is not None else {})
    version = top.integer("format_version", 1, 1000)
    if version != 1:
        raise RigError(f"{path}: format_version {version} is not supported (this reader knows 1)")
    rs = top.section("rig")
    h, d_h, d_v = rs.number("h_m", 1e-4, 10), rs.number("d_h_m", -10, 10), rs.number("d_v_m", -10, 10)
    rs.finish()
    cs = top.section("cameras")
    viewpoints = {"omni1": np.array([d_h, 0.0, h]), "omni3": np.array([0.0, 0.0, h + d_v])}
    cameras = {}
    for name, f in viewpoints.items():
        c = cs.section(name)
        cameras[name] = Camera(name=name, viewpoint_m=f, mirror=_mirror(c.section("mirror")),
                               intrinsics=_intrinsics(c.section("intrinsics"), c.section("distortion")))
        c.finish()
    cs.finish()
    ms = top.section("mounting")
    t = ms.vector3("translation_m", 10.0)
    rpy = ms.vector3("rotation_rpy_rad", math.pi)
    ms.finish()
    top.finish()
    return Rig(path=path, h_m=h, d_h_m=d_h, d_v_m=d_v, cameras=cameras,
               mount_translation_m=t, mount_rotation=rpy_matrix(*rpy))
