"""ctypes binding of the renderer's C++ core (hil/render/native/render_core.h).

The library is looked up in ${PANOHEAD_BUILD_DIR}/hil/render/native/libpanohead_render.so
(default: <repo>/build/release). If it is missing, NativeCoreMissing says how to build it.
"""
from __future__ import annotations

import ctypes
import os
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
ABI_VERSION = 1

ROOM, BOX, SPHERE, CAPSULE, QUAD = range(5)
PATTERNS = {"flat": 0, "checker": 1, "stripes": 2, "brick": 3, "noise": 4}


class NativeCoreMissing(RuntimeError):
    """The shared library is not built (or not where PANOHEAD_BUILD_DIR says)."""


class RenderError(RuntimeError):
    """The core rejected its input (the message says what)."""


class Prim(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int32), ("id", ctypes.c_int32), ("material", ctypes.c_int32 * 6),
                ("rot", ctypes.c_double * 9), ("trans", ctypes.c_double * 3),
                ("size", ctypes.c_double * 3)]


class Material(ctypes.Structure):
    _fields_ = [("pattern", ctypes.c_int32), ("color_a", ctypes.c_float * 3),
                ("color_b", ctypes.c_float * 3), ("scale_m", ctypes.c_float),
                ("detail", ctypes.c_float), ("emissive", ctypes.c_float * 3)]


class Light(ctypes.Structure):
    _fields_ = [("pos_m", ctypes.c_float * 3), ("intensity", ctypes.c_float * 3)]


class Scene(ctypes.Structure):
    _fields_ = [("prims", ctypes.POINTER(Prim)), ("n_prims", ctypes.c_int32),
                ("materials", ctypes.POINTER(Material)), ("n_materials", ctypes.c_int32),
                ("lights", ctypes.POINTER(Light)), ("n_lights", ctypes.c_int32),
                ("ambient", ctypes.c_float * 3)]


class Post(ctypes.Structure):
    _fields_ = [("width_px", ctypes.c_int32), ("height_px", ctypes.c_int32),
                ("cx_px", ctypes.c_float), ("cy_px", ctypes.c_float),
                ("vignette", ctypes.c_float), ("vignette_radius_px", ctypes.c_float),
                ("exposure", ctypes.c_float), ("noise_sigma_dn", ctypes.c_float),
                ("seed", ctypes.c_uint64)]


def library_path() -> Path:
    build = Path(os.environ.get("PANOHEAD_BUILD_DIR", REPO / "build" / "release"))
    return build / "hil" / "render" / "native" / "libpanohead_render.so"


_lib = None


def load() -> ctypes.CDLL:
    global _lib
    if _lib is not None:
        return _lib
    path = library_path()
    if not path.exists():
        raise NativeCoreMissing(
            f"renderer native core not found at {path}: build it with "
            f"'cmake --build {path.parents[3]} --target panohead_render' "
            f"or point PANOHEAD_BUILD_DIR at a build directory that has it")
    lib = ctypes.CDLL(str(path))
    lib.ph_abi_version.restype = ctypes.c_int32
    if lib.ph_abi_version() != ABI_VERSION:
        raise NativeCoreMissing(f"{path}: ABI version {lib.ph_abi_version()}, this binding needs "
                                f"{ABI_VERSION}; rebuild the target panohead_render")
    f32p = np.ctypeslib.ndpointer(np.float32, flags="C_CONTIGUOUS")
    lib.ph_render.restype = ctypes.c_int32
    lib.ph_render.argtypes = [ctypes.POINTER(Scene), f32p, f32p, ctypes.c_void_p, ctypes.c_int64,
                              ctypes.POINTER(Post), ctypes.c_void_p, ctypes.c_void_p,
                              ctypes.c_void_p, ctypes.c_int32, ctypes.c_char_p, ctypes.c_int32]
    _lib = lib
    return lib


def _ptr(a: np.ndarray | None):
    return None if a is None else a.ctypes.data_as(ctypes.c_void_p)


class PackedScene:
    """Scene arrays in the layout of render_core.h (keeps the ctypes buffers alive)."""

    def __init__(self, prims: list[dict], materials: list[dict], lights: list[dict], ambient):
        self._prims = (Prim * max(len(prims), 1))()
        for i, p in enumerate(prims):
            q = self._prims[i]
            q.type, q.id = p["type"], p["id"]
            mats = list(p["material"]) + [p["material"][0]] * (6 - len(p["material"]))
            q.material[:] = mats
            q.rot[:] = np.asarray(p["rot"], float).ravel().tolist()
            q.trans[:] = np.asarray(p["trans"], float).tolist()
            size = list(p["size"]) + [0.0] * (3 - len(p["size"]))
            q.size[:] = size
        self._mats = (Material * max(len(materials), 1))()
        for i, m in enumerate(materials):
            q = self._mats[i]
            q.pattern = m["pattern"]
            q.color_a[:], q.color_b[:] = list(m["color_a"]), list(m["color_b"])
            q.scale_m, q.detail = m["scale_m"], m["detail"]
            q.emissive[:] = list(m["emissive"])
        self._lights = (Light * max(len(lights), 1))()
        for i, light in enumerate(lights):
            self._lights[i].pos_m[:] = [float(x) for x in light["pos_m"]]
            self._lights[i].intensity[:] = [float(x) for x in light["intensity"]]
        self.scene = Scene(self._prims, len(prims), self._mats, len(materials), self._lights,
                           len(lights), (ctypes.c_float * 3)(*[float(x) for x in ambient]))


def render(scene: PackedScene, origins: np.ndarray, dirs: np.ndarray, kind: np.ndarray | None,
           post: Post | None, want_rgb: bool = True, want_ids: bool = True,
           want_dist: bool = False, threads: int = 2):
    """Trace rays (float32 (n, 3), C-contiguous) against the scene. Returns (rgb (n, 3) uint8 or
    None, ids (n,) uint16 or None, dist (n,) float32 or None)."""
    lib = load()
    n = origins.shape[0]
    if origins.shape != (n, 3) or dirs.shape != (n, 3):
        raise RenderError(f"rays must be (n, 3), got {origins.shape} and {dirs.shape}")
    if kind is not None and (kind.dtype != np.uint8 or kind.shape != (n,) or not kind.flags.c_contiguous):
        raise RenderError("kind must be a contiguous uint8 array of n entries")
    rgb = np.empty((n, 3), np.uint8) if want_rgb else None
    ids = np.empty(n, np.uint16) if want_ids else None
    dist = np.empty(n, np.float32) if want_dist else None
    err = ctypes.create_string_buffer(256)
    rc = lib.ph_render(ctypes.byref(scene.scene), origins, dirs, _ptr(kind), n,
                       ctypes.byref(post) if post is not None else None, _ptr(rgb), _ptr(ids),
                       _ptr(dist), threads, err, len(err))
    if rc != 0:
        raise RenderError(err.value.decode())
    return rgb, ids, dist
