"""The libgpiod E-stop backend for real, on a gpio-sim chip inside the test VM:

    ci/vcan-run --gpio-sim '.venv/bin/python -m pytest -m vcan neck_controller -q'

ci/vcan-run exports PANOHEAD_GPIOSIM_CHIP (/dev/gpiochipN) and PANOHEAD_GPIOSIM_DIR (its sysfs
directory; writing pull-up / pull-down to sim_gpioN/pull drives input line N). Line 0 is the
E-stop switch (active low, as config/neck_controller.yaml's default), lines 1-2 an A/B encoder.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from hil import testing
from hil.client import testing as ct
from hil.client.client import REQUEST_KINDS, Client, mode_name

from neck_process import NeckProcess

pytestmark = pytest.mark.vcan

CHIP = os.environ.get("PANOHEAD_GPIOSIM_CHIP", "")
SIMDIR = os.environ.get("PANOHEAD_GPIOSIM_DIR", "")
needs_gpiosim = pytest.mark.skipif(not (CHIP and SIMDIR), reason="no gpio-sim chip: run through ci/vcan-run --gpio-sim")


def pull(line: int, high: bool) -> None:
    Path(SIMDIR, f"sim_gpio{line}", "pull").write_text("pull-up" if high else "pull-down")


@needs_gpiosim
def test_gpio_backends_gtest():
    """GpioEstop levels (active low/high), missing line error, GpioEncoder A/B decoding with a
    missed-edge (illegal transition) on the simulated lines."""
    r = subprocess.run([str(testing.binary("neck_controller/neck_gpio_test"))], capture_output=True, text=True, timeout=120)
    print(r.stdout[-3000:])
    assert r.returncode == 0, r.stdout + r.stderr
    assert "SKIPPED" not in r.stdout.split("[==========]")[-1], "gpio-sim present but tests skipped"


@needs_gpiosim
def test_gpio_estop_line_puts_controller_in_estop(monkeypatch):
    pull(0, True)  # released (active low)
    domain = ct.random_domain()
    env = ct.dds_env()
    monkeypatch.setenv("CYCLONEDDS_URI", env["CYCLONEDDS_URI"])
    neck = NeckProcess(["--config", testing.REPO / "config" / "neck_controller.yaml", "--backend", "sim",
                        "--estop-chip", CHIP, "--estop-line", "0", "--dds-domain", domain, "--status-every", "0"], env)
    try:
        with Client(domain_id=domain) as c:
            assert c.wait_for_server(30.0)

            def wait_mode(m, t=30.0):
                s = c.wait_until(lambda cl: cl.status if cl.status and mode_name(cl.status.mode) == m else None, t)
                assert s is not None, f"mode {m} not reached; last {c.status}"
                return s

            wait_mode("DISABLED")
            assert c.request(REQUEST_KINDS["take_control"], timeout_s=10).code.name == "OK"
            assert c.request(REQUEST_KINDS["enable"], timeout_s=10).code.name == "OK"
            wait_mode("READY")
            pull(0, False)  # pressed
            st = wait_mode("ESTOP")
            assert any("E-stop input active" in f.text for f in st.faults), [f.text for f in st.faults]
            rep = c.request(REQUEST_KINDS["reset_fault"], timeout_s=10)
            assert rep.code.name == "REJECTED_STATE" and "E-stop" in rep.message
            pull(0, True)  # released: still latched until reset
            c.wait_until(lambda cl: False, 0.5)
            assert mode_name(c.status.mode) == "ESTOP"
            rep = c.request(REQUEST_KINDS["reset_fault"], timeout_s=10)
            assert rep.code.name == "OK", rep.message
            wait_mode("DISABLED")
    finally:
        rc = neck.stop()
    assert rc == 0, neck.output
