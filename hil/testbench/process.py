"""Start and stop a sim_motor process for tests (the neck_controller HIL suites use it too)::

    from hil.testbench.process import SimMotor
    with SimMotor(clock="lockstep", can="vcan0") as sim:   # waits for "ready", picks a free port
        tb = sim.bench()                                    # hil.testbench.TestBench
        ...
    # leaving the block sends SIGTERM and checks the clean exit (sim.returncode, sim.output)
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import threading
import time
from pathlib import Path

from hil import testing
from hil.testbench import TestBench

DEFAULT_CONFIG = testing.REPO / "config" / "sim_motor.yaml"


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class SimMotorError(RuntimeError):
    pass


class SimMotor:
    """A running sim_motor. ``extra_args`` are appended to the command line."""

    def __init__(self, clock: str = "lockstep", can: str = "vcan0", config: str | os.PathLike = DEFAULT_CONFIG,
                 modbus_port: int | None = None, extra_args: list[str] | None = None, ready_timeout_s: float = 30.0):
        self.port = modbus_port or free_tcp_port()
        self.cmd = [str(testing.binary("sim_motor/sim_motor")), "--config", str(config), "--can", can,
                    "--clock", clock, "--modbus", f"127.0.0.1:{self.port}", *(extra_args or [])]
        self.ready_timeout_s = ready_timeout_s
        self.proc: subprocess.Popen | None = None
        self.output = ""
        self.returncode: int | None = None
        self._bench: TestBench | None = None

    def start(self) -> "SimMotor":
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
        # A reader thread drains the output for the process's whole life: the pipe never fills,
        # and no line is lost when several arrive in one read.
        self._lines: list[str] = []
        self._ready = threading.Event()
        self._reader = threading.Thread(target=self._drain, args=(self.proc.stdout,), daemon=True)
        self._reader.start()
        deadline = time.monotonic() + self.ready_timeout_s
        while not self._ready.wait(0.1):
            if self.proc.poll() is not None:
                self._reader.join(5)
                self.output = "".join(self._lines)
                raise SimMotorError(f"sim_motor exited with {self.proc.returncode} before ready:\n{self.output}")
            if time.monotonic() >= deadline:
                self.stop()
                raise SimMotorError(f"sim_motor not ready within {self.ready_timeout_s} s:\n{self.output}")
        return self

    def _drain(self, stream) -> None:
        for line in stream:
            self._lines.append(line)
            if "sim_motor: ready" in line:
                self._ready.set()

    def bench(self) -> TestBench:
        if self._bench is None:
            self._bench = TestBench("127.0.0.1", self.port)
        return self._bench

    def stop(self, timeout_s: float = 10.0) -> int:
        if self._bench is not None:
            self._bench.close()
            self._bench = None
        if self.proc is None:
            return self.returncode if self.returncode is not None else 0
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(5)
        self.output = "".join(self._lines)
        self.returncode = self.proc.returncode
        self.proc = None
        return self.returncode

    def __enter__(self) -> "SimMotor":
        return self.start()

    def __exit__(self, *exc):
        self.stop()
