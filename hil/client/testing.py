"""Helpers for tests that run a panohead DDS server process and scripted clients."""
from __future__ import annotations

import os
import random
import subprocess
import sys
import threading
import time
from pathlib import Path

from hil.protocol import REPO_ROOT
from hil.protocol.dds import build_dir

LOCALHOST_CONFIG = REPO_ROOT / "protocol" / "dds" / "cyclonedds-localhost.xml"
TWO_HOSTS_CONFIG = REPO_ROOT / "protocol" / "dds" / "cyclonedds-two-hosts.xml"


def responder_path() -> Path:
    return build_dir() / "protocol" / "dds_test_responder"


def random_domain() -> int:
    """A domain id unlikely to collide with concurrent test runs on the same host."""
    return random.SystemRandom().randint(1, 230)


def dds_env(config: Path = LOCALHOST_CONFIG, **extra) -> dict:
    env = dict(os.environ)
    env["CYCLONEDDS_URI"] = f"file://{config}"
    env["PANOHEAD_BUILD_DIR"] = str(build_dir())
    env.update({k: str(v) for k, v in extra.items()})
    return env


class ServerProcess:
    """Starts a server command, waits for its 'ready' line, stops it (SIGTERM, then SIGKILL).

    Two reader threads drain stdout and stderr for the whole life of the process: a server that
    logs a lot can never block on a full pipe, and no line is lost when several arrive together."""

    def __init__(self, argv: list[str], env: dict, ready_line: str = "ready", timeout_s: float = 20.0):
        self.proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.stdout_lines: list[str] = []
        self.stderr_lines: list[str] = []
        self._ready = threading.Event()
        self._readers = [
            threading.Thread(target=self._drain, args=(self.proc.stdout, self.stdout_lines, ready_line), daemon=True),
            threading.Thread(target=self._drain, args=(self.proc.stderr, self.stderr_lines, None), daemon=True),
        ]
        for t in self._readers:
            t.start()
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self._ready.wait(0.1):
                return
            if self.proc.poll() is not None:
                break
        err = self.stop()
        raise RuntimeError(f"{argv[0]} did not print '{ready_line}' within {timeout_s:g} s "
                           f"(exit {self.proc.returncode}); stderr:\n{err}")

    def _drain(self, stream, sink: list[str], ready_line: str | None) -> None:
        for line in stream:
            sink.append(line)
            if ready_line is not None and line.strip() == ready_line:
                self._ready.set()

    def stop(self) -> str:
        """Stops the process and returns everything it wrote on stderr."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for t in self._readers:
            t.join(5)
        return "".join(self.stderr_lines)


def run_client(args: list[str], env: dict, prefix: list[str] | None = None, timeout_s: float = 120):
    """Runs `python -m hil.client ARGS` (optionally under a prefix such as `ip netns exec NS`)."""
    cmd = [*(prefix or []), sys.executable, "-m", "hil.client", *args]
    return subprocess.run(cmd, env=env, cwd=REPO_ROOT, capture_output=True, text=True, timeout=timeout_s)
