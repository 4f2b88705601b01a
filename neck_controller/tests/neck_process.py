"""Start and stop a neck_controller process for the pytest suites (DDS conformance, HIL over vcan).

A reader thread keeps draining its stdout (status lines never fill the pipe) and signals the
"neck_controller: ready" line; ``stop()`` sends SIGTERM and returns the exit code with the output.
"""
from __future__ import annotations

import os
import signal
import subprocess
import threading
from pathlib import Path

from hil import testing

READY = "neck_controller: ready"


def binary() -> Path:
    return testing.binary("neck_controller/neck_controller")


class NeckProcess:
    def __init__(self, args: list[str], env: dict | None = None, ready_timeout_s: float = 60.0):
        self.cmd = [str(binary()), *[str(a) for a in args]]
        self.proc = subprocess.Popen(self.cmd, env=env or dict(os.environ), stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, bufsize=1)
        self.lines: list[str] = []
        self._ready = threading.Event()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        if not self._ready.wait(ready_timeout_s) or self.proc.poll() is not None:
            self.stop()
            raise RuntimeError(f"neck_controller not ready within {ready_timeout_s:g} s "
                               f"(exit {self.proc.returncode}):\n{self.output}")

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)
            if line.strip() == READY:
                self._ready.set()
        self._ready.set()  # EOF: let the waiter see the exit

    @property
    def output(self) -> str:
        return "".join(self.lines)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout_s: float = 20.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(5)
        return self.proc.returncode
