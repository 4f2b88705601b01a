"""Output / live frame source: the spool directory of docs/render.md.

Layout (one frame = one file name stem, e.g. 000012):
    DIR/cam1/<frame>.png, DIR/cam3/<frame>.png      RGB 8-bit images (1-omni, 3-omni)
    DIR/masks/cam1/<frame>.png, DIR/masks/cam3/...  16-bit PNG, pixel = object id (0 = none)
    DIR/gt/<frame>.json                             ground truth of the frame
    DIR/joint_states.csv                            stamp_s,yaw_rad,pitch_rad,roll_rad
    DIR/times.csv                                   frame,stamp_s   (written LAST for each frame)
    DIR/sequence.json                               what produced the sequence
Every file is written under a temporary name and renamed into place, and the times.csv line is
appended only after all files of its frame exist, so a consumer that reads times.csv never sees
a partial frame.
"""
from __future__ import annotations

import json
import os
import shutil
import struct
import zlib
from pathlib import Path

import numpy as np

from .renderer import CAMERAS, OUT_NAMES, Frame

FORMAT_VERSION = 1
OWNED = ("cam1", "cam3", "masks", "gt", "times.csv", "joint_states.csv", "sequence.json")


class SpoolError(RuntimeError):
    pass


def frame_name(index: int) -> str:
    return f"{index:06d}"


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def png_bytes(array: np.ndarray, level: int = 1) -> bytes:
    """Minimal PNG encoder (RGB 8-bit or grey 16-bit, filter None, zlib `level`): several times
    faster than Pillow's at 2560x1920, whose per-row filtering dominates on noisy images."""
    if array.dtype == np.uint16 and array.ndim == 2:
        colour, depth, rows = 0, 16, array.astype(">u2")
    elif array.dtype == np.uint8 and array.ndim == 3 and array.shape[2] == 3:
        colour, depth, rows = 2, 8, array
    else:
        raise SpoolError(f"cannot write a PNG from {array.dtype} {array.shape}")
    h, w = array.shape[:2]
    raw = np.empty((h, rows[0].nbytes + 1), np.uint8)
    raw[:, 0] = 0                                          # filter type None on every row
    raw[:, 1:] = np.ascontiguousarray(rows).view(np.uint8).reshape(h, -1)

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw.data, level)) + chunk(b"IEND", b""))


def _save_png(path: Path, array: np.ndarray, level: int) -> None:
    data = png_bytes(array, level)
    _atomic_write(path, lambda tmp: tmp.write_bytes(data))


class SpoolWriter:
    def __init__(self, out_dir: str | Path, metadata: dict, clean: bool = False, png_level: int = 1):
        self.dir = Path(out_dir)
        if not 0 <= png_level <= 9:
            raise SpoolError(f"PNG compression level {png_level} is outside 0..9")
        self.png_level = png_level
        if (self.dir / "times.csv").exists():
            if not clean:
                raise SpoolError(f"{self.dir} already holds a sequence (times.csv exists); "
                                 f"pass --clean to replace it")
            for name in OWNED:
                p = self.dir / name
                if p.is_dir():
                    shutil.rmtree(p)
                elif p.exists():
                    p.unlink()
        for sub in ("cam1", "cam3", "masks/cam1", "masks/cam3", "gt"):
            (self.dir / sub).mkdir(parents=True, exist_ok=True)
        _atomic_write(self.dir / "sequence.json",
                      lambda tmp: tmp.write_text(json.dumps({"format_version": FORMAT_VERSION, **metadata},
                                                            indent=1)))
        _atomic_write(self.dir / "joint_states.csv",
                      lambda tmp: tmp.write_text("stamp_s,yaw_rad,pitch_rad,roll_rad\n"))
        # times.csv last: its existence marks the directory as a spool being written.
        _atomic_write(self.dir / "times.csv", lambda tmp: tmp.write_text("frame,stamp_s\n"))

    def write(self, frame: Frame, scenario_name: str, rig_in_base) -> str:
        name = frame_name(frame.index)
        for cam in CAMERAS:
            out = OUT_NAMES[cam]
            _save_png(self.dir / out / f"{name}.png", frame.images[cam], self.png_level)
            _save_png(self.dir / "masks" / out / f"{name}.png", frame.masks[cam], self.png_level)
        R, t = rig_in_base
        gt = {"format_version": FORMAT_VERSION, "frame": name, "index": frame.index,
              "stamp_s": frame.stamp_s, "stamp_ns": int(round(frame.stamp_s * 1e9)),
              "scenario": scenario_name,
              "head": {"yaw_rad": frame.head.yaw_rad, "pitch_rad": frame.head.pitch_rad,
                       "roll_rad": frame.head.roll_rad},
              "rig_in_base": {"rotation": np.asarray(R).tolist(), "translation_m": np.asarray(t).tolist()},
              "images": {OUT_NAMES[c]: f"{OUT_NAMES[c]}/{name}.png" for c in CAMERAS},
              "masks": {OUT_NAMES[c]: f"masks/{OUT_NAMES[c]}/{name}.png" for c in CAMERAS},
              "objects": frame.objects, "lms": frame.scan}
        _atomic_write(self.dir / "gt" / f"{name}.json",
                      lambda tmp: tmp.write_text(json.dumps(gt, indent=1)))
        with open(self.dir / "joint_states.csv", "a") as f:
            f.write(f"{frame.stamp_s:.9f},{frame.head.yaw_rad:.9f},{frame.head.pitch_rad:.9f},"
                    f"{frame.head.roll_rad:.9f}\n")
        with open(self.dir / "times.csv", "a") as f:   # the commit point of the frame
            f.write(f"{name},{frame.stamp_s:.9f}\n")
        return name


def read_times(out_dir: str | Path) -> list[tuple[str, float]]:
    """Complete frames of a spool, in order (what a consumer does)."""
    lines = (Path(out_dir) / "times.csv").read_text().splitlines()
    if not lines or lines[0] != "frame,stamp_s":
        raise SpoolError(f"{out_dir}/times.csv: missing header 'frame,stamp_s'")
    out = []
    for line in lines[1:]:
        if line.count(",") == 1 and line.endswith(tuple("0123456789")):
            name, stamp = line.split(",")
            out.append((name, float(stamp)))
    return out
