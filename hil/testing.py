"""Shared helpers for panohead's pytest suites: where the built binaries are, which CAN
transports exist here, and running a binary with a timeout and its output kept for reports."""
from __future__ import annotations

import os
import socket
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def build_dir() -> Path:
    """The CMake build tree the tests use: $PANOHEAD_BUILD_DIR, default build/release."""
    return Path(os.environ.get("PANOHEAD_BUILD_DIR", REPO / "build" / "release"))


def binary(relpath: str) -> Path:
    """Path of a built binary, e.g. binary('protocol/can_peer'); raises FileNotFoundError naming
    the build step to run when it is missing."""
    path = build_dir() / relpath
    if not path.is_file():
        raise FileNotFoundError(f"{path} is not built: run 'cmake --preset release && cmake --build --preset release'")
    return path


def interface_exists(name: str) -> bool:
    try:
        socket.if_nametoindex(name)
        return True
    except OSError:
        return False


def kernel_has_can() -> bool:
    """True when this kernel can open a SocketCAN raw socket (the vcan module is loaded or built in)."""
    try:
        s = socket.socket(socket.PF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    except OSError:
        return False
    s.close()
    return True


def run(cmd: list[str | os.PathLike], timeout_s: float = 30.0, check: bool = False, **kw) -> subprocess.CompletedProcess:
    """Runs a command capturing text output; on timeout the process is killed and TimeoutExpired raised."""
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout_s, check=check, **kw)
