"""Tests of ci/vcan-run (and, through it, ci/lib/vcan-env.sh, ci/lib/vcan-guest.sh and the gpio-sim
module built by ci/setup).

They start ci/vcan-run themselves, so they are marked `slow`, not `vcan`. Run them on the host:

    .venv/bin/python -m pytest ci/tests -m slow

Every check of the VM path forces it with --vm, so they mean the same on a host with CAN. Booting
costs 20-100 s (software emulation, depending on the machine's load), so the checks share two full
boots (module-scoped fixtures) plus two aborted ones. The host-mode code path (kernel with CAN) is
exercised by running ci/vcan-run *inside* the VM, whose kernel has CAN.

Each ci/vcan-run gets its own TMPDIR, so "nothing left behind" is checked precisely (no temp dir,
no process mentioning it) even while other VMs run on the same machine.
"""
from __future__ import annotations

import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
VCAN_RUN = REPO / "ci" / "vcan-run"

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1500)]


def env_for(tmp: Path, extra: dict[str, str] | None = None) -> dict[str, str]:
    env = dict(os.environ, TMPDIR=str(tmp))
    env.update(extra or {})
    return env


def run(args: list[str], tmp: Path, extra_env: dict[str, str] | None = None,
        timeout: float = 1400) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(VCAN_RUN), *args], cwd="/", env=env_for(tmp, extra_env),
                          stdin=subprocess.DEVNULL, capture_output=True, text=True,
                          timeout=timeout)


def processes_mentioning(text: str) -> list[str]:
    found = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit() or int(p.name) == os.getpid():
            continue
        try:
            cmdline = (p / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if text in cmdline:
            found.append(f"{p.name}: {cmdline[:200]}")
    return found


def assert_nothing_left(tmp: Path) -> None:
    leftovers = sorted(x.name for x in tmp.iterdir() if x.name.startswith("vcan-run."))
    assert leftovers == [], f"temp dirs left behind: {leftovers}"
    procs = processes_mentioning(str(tmp))
    assert procs == [], f"processes left behind: {procs}"


def lines_with(prefix: str, text: str) -> list[str]:
    return [line[len(prefix):].strip() for line in text.splitlines() if line.startswith(prefix)]


# ------------------------------------------------------------------------------------------------
# Boot 1: exit status, output, environment, vcan0/vcan1, candump, python-can, --rwdir, read-only
# repo; then the host-mode path through a nested ci/vcan-run (create/delete of an interface,
# --gpio-sim through the cached module, --timeout, SIGTERM).
GUEST_SCRIPT_1 = r"""
echo "stdout-marker"
echo "stderr-marker" >&2
echo "cwd=$PWD"
echo "forwarded=[$PANOHEAD_T_VALUE] [$PYTEST_T_VALUE] [$CI_T_VALUE] [${OTHER_T_VALUE-unset}]"
echo "mode=$PANOHEAD_VCAN_RUN"
for i in vcan0 vcan1; do
  echo "link-$i: $(ip -details link show dev "$i" | tr '\n' ' ')"
done
echo "link-lo: $(ip -br link show dev lo)"
candump -n 1 vcan0 > /tmp/candump.out & dump=$!
sleep 1
cansend vcan0 123#DEADBEEF
wait $dump; echo "candump-rc=$?"
sed 's/^/candump: /' /tmp/candump.out
@PYTHON@ - <<'PY'
import can
with can.Bus(interface="socketcan", channel="vcan1") as rx, \
     can.Bus(interface="socketcan", channel="vcan1") as tx:
    tx.send(can.Message(arbitration_id=0x7FF, data=b"\x01\x02\x03", is_extended_id=False))
    m = rx.recv(timeout=10)
    print("python-can:", hex(m.arbitration_id), m.data.hex())
PY
echo hello > @RWDIR@/from-guest.txt; echo "rwdir-rc=$?"
if touch ci/.written-by-guest 2>/dev/null; then echo "repo: writable"; else echo "repo: read-only"; fi

# Host-mode path (this guest kernel has CAN). vcan1 is removed first, so that the nested run must
# create it and delete it again afterwards; vcan0 exists and must survive.
ip link delete dev vcan1
ci/vcan-run --gpio-sim 'echo "nested-mode: $PANOHEAD_VCAN_RUN"
  echo "nested-vcan1: $(ip -br link show dev vcan1)"
  echo "nested-gpio: $(gpioinfo "$PANOHEAD_GPIOSIM_CHIP" | head -n 1)"
  exit 5' 2>/tmp/nested.err
echo "nested-rc: $?"
sed 's/^/nested-stderr: /' /tmp/nested.err
ip link show dev vcan1 >/dev/null 2>&1 && echo "nested-after: vcan1 left" || echo "nested-after: vcan1 removed"
ip link show dev vcan0 >/dev/null 2>&1 && echo "nested-after: vcan0 kept" || echo "nested-after: vcan0 gone"
echo "nested-gpiosim-left: [$(ls /sys/kernel/config/gpio-sim)]"
ip link add dev vcan1 type vcan && ip link set dev vcan1 up
ci/vcan-run --timeout 2 'sleep 41; echo not-reached' 2>/tmp/nested-timeout.err
echo "nested-timeout-rc: $?"
echo "nested-timeout-msg: $(grep -c 'timeout' /tmp/nested-timeout.err)"
# No sleep process may remain: neither the command's nor ci/vcan-run's watchdog.
pgrep -x sleep >/dev/null && echo "nested-timeout-proc: left $(pgrep -a -x sleep)" || echo "nested-timeout-proc: gone"
ci/vcan-run 'sleep 42' 2>/dev/null & nested=$!
for i in $(seq 300); do pgrep -f '^sleep 42$' >/dev/null && break; sleep 0.1; done
kill -TERM $nested; wait $nested
echo "nested-term-rc: $?"
pgrep -x sleep >/dev/null && echo "nested-term-proc: left $(pgrep -a -x sleep)" || echo "nested-term-proc: gone"
exit 7
"""


@pytest.fixture(scope="module")
def boot1(tmp_path_factory: pytest.TempPathFactory):
    tmp = tmp_path_factory.mktemp("boot1")
    rwdir = tmp / "rw"  # created by ci/vcan-run
    script = (GUEST_SCRIPT_1.replace("@PYTHON@", shlex.quote(sys.executable))
              .replace("@RWDIR@", shlex.quote(str(rwdir))))
    r = run(["--vm", "--rwdir", str(rwdir), script], tmp, {
        "PANOHEAD_T_VALUE": "a b 'c' $HOME",
        "PYTEST_T_VALUE": "p",
        "CI_T_VALUE": "ci",
        "OTHER_T_VALUE": "must-not-be-forwarded",
    })
    return r, tmp, rwdir


def test_exit_status_propagates(boot1):
    r, _, _ = boot1
    assert r.returncode == 7, r.stderr


def test_output_propagates_without_boot_chatter(boot1):
    r, _, _ = boot1
    out = r.stdout.splitlines()
    assert out[0] == "stdout-marker", r.stdout  # nothing of the boot before the command's output
    assert "stderr-marker" not in r.stdout
    # stderr: the command's line, the nested run's, and ci/vcan-run's own lines; no kernel log.
    err = [line for line in r.stderr.splitlines() if not line.startswith("vcan-run: ")]
    assert err == ["stderr-marker"], r.stderr
    assert any("VM overhead" in line for line in r.stderr.splitlines()), r.stderr


def test_cwd_and_environment(boot1):
    r, _, _ = boot1
    assert f"cwd={REPO}" in r.stdout.splitlines()
    assert "forwarded=[a b 'c' $HOME] [p] [ci] [unset]" in r.stdout.splitlines()
    assert "mode=vm" in r.stdout.splitlines()


def test_vcan_interfaces_up(boot1):
    r, _, _ = boot1
    for name in ("vcan0", "vcan1"):
        (link,) = lines_with(f"link-{name}:", r.stdout)
        assert f"{name}: <NOARP,UP,LOWER_UP>" in link, link
        assert " vcan " in link, link  # ip -details: link type
    (lo,) = lines_with("link-lo:", r.stdout)
    assert "UP" in lo, lo


def test_candump_sees_cansend(boot1):
    r, _, _ = boot1
    assert "candump-rc=0" in r.stdout.splitlines()
    (frame,) = lines_with("candump:", r.stdout)
    assert frame.split() == ["vcan0", "123", "[4]", "DE", "AD", "BE", "EF"], frame


def test_python_can_on_vcan(boot1):
    r, _, _ = boot1
    assert "python-can: 0x7ff 010203" in r.stdout.splitlines(), r.stdout


def test_rwdir_and_readonly_repo(boot1):
    r, _, rwdir = boot1
    assert "rwdir-rc=0" in r.stdout.splitlines()
    assert (rwdir / "from-guest.txt").read_text() == "hello\n"
    marker = REPO / "ci" / ".written-by-guest"
    try:
        assert not marker.exists(), "a write of the guest into the repo reached the host"
    finally:
        marker.unlink(missing_ok=True)
    # The guest sees the host's files read-only, except /tmp, which virtme-ng gives the guest as its
    # own overlay: a clone under /tmp is writable inside (and the write stays in the guest).
    expected = "repo: writable" if REPO.is_relative_to("/tmp") else "repo: read-only"
    assert expected in r.stdout.splitlines(), r.stdout


def test_host_mode_nested(boot1):
    r, _, _ = boot1
    got = {k: lines_with(f"{k}:", r.stdout) for k in (
        "nested-mode", "nested-vcan1", "nested-gpio", "nested-rc", "nested-after",
        "nested-gpiosim-left", "nested-timeout-rc", "nested-timeout-msg", "nested-timeout-proc",
        "nested-term-rc", "nested-term-proc")}
    assert got["nested-mode"] == ["host"], r.stdout
    assert "UP" in got["nested-vcan1"][0], r.stdout
    assert got["nested-gpio"][0].startswith("gpiochip") and "8 lines" in got["nested-gpio"][0]
    assert got["nested-rc"] == ["5"]
    assert got["nested-after"] == ["vcan1 removed", "vcan0 kept"]
    assert got["nested-gpiosim-left"] == ["[]"]
    assert got["nested-timeout-rc"] == ["124"]
    assert got["nested-timeout-msg"] == ["1"]
    assert got["nested-timeout-proc"] == ["gone"]
    assert got["nested-term-rc"] == ["143"]
    assert got["nested-term-proc"] == ["gone"]


def test_boot1_left_nothing(boot1):
    _, tmp, _ = boot1
    assert_nothing_left(tmp)


# ------------------------------------------------------------------------------------------------
# Boot 2: --gpio-sim in the VM, command given as several arguments (argv form, not a shell line).
GUEST_SCRIPT_2 = r"""
echo "chip=$PANOHEAD_GPIOSIM_CHIP dir=$PANOHEAD_GPIOSIM_DIR lines=$PANOHEAD_GPIOSIM_LINES label=$PANOHEAD_GPIOSIM_LABEL"
gpiodetect
gpioinfo "$PANOHEAD_GPIOSIM_CHIP"
gpiomon --num-events=2 --format='edge %e line %o' "$PANOHEAD_GPIOSIM_LABEL" 3 & mon=$!
sleep 2
echo pull-up > "$PANOHEAD_GPIOSIM_DIR/sim_gpio3/pull"
sleep 1
echo pull-down > "$PANOHEAD_GPIOSIM_DIR/sim_gpio3/pull"
wait $mon; echo "gpiomon-rc=$?"
"""


@pytest.fixture(scope="module")
def boot2(tmp_path_factory: pytest.TempPathFactory):
    tmp = tmp_path_factory.mktemp("boot2")
    r = run(["--vm", "--gpio-sim", "--", "bash", "-c", GUEST_SCRIPT_2, "arg0"], tmp)
    return r, tmp


def test_gpiosim_chip(boot2):
    r, _ = boot2
    assert r.returncode == 0, r.stdout + r.stderr
    out = r.stdout.splitlines()
    (info,) = [line for line in out if line.startswith("chip=")]
    fields = dict(f.split("=", 1) for f in info.split())
    assert fields["chip"].startswith("/dev/gpiochip")
    chipname = fields["chip"].removeprefix("/dev/")
    assert fields["dir"].startswith("/sys/devices/platform/gpio-sim.")
    assert fields["dir"].endswith("/" + chipname)
    assert fields["lines"] == "8" and fields["label"] == "panohead-gpiosim"
    assert f"{chipname} [panohead-gpiosim] (8 lines)" in out, r.stdout  # gpiodetect
    assert f"{chipname} - 8 lines:" in out, r.stdout  # gpioinfo
    assert ["edge 1 line 3", "edge 0 line 3"] == [x for x in out if x.startswith("edge ")]
    assert "gpiomon-rc=0" in out


def test_boot2_left_nothing(boot2):
    _, tmp = boot2
    assert_nothing_left(tmp)


# ------------------------------------------------------------------------------------------------
# Aborted boots: --timeout and SIGINT while the VM runs; no QEMU, no temp dir afterwards.
def test_timeout_kills_vm(tmp_path: Path):
    t0 = time.monotonic()
    r = run(["--vm", "--timeout", "8", "sleep 600"], tmp_path)
    assert r.returncode == 124, r.stderr
    assert "timeout" in r.stderr
    assert time.monotonic() - t0 < 30
    assert_nothing_left(tmp_path)


def test_sigint_kills_vm(tmp_path: Path):
    p = subprocess.Popen([str(VCAN_RUN), "--vm", "sleep 600"], cwd="/", env=env_for(tmp_path),
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not any("qemu-system" in x for x in processes_mentioning(str(tmp_path))):
            assert p.poll() is None, p.communicate()
            assert time.monotonic() < deadline, "QEMU never started"
            time.sleep(0.2)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert "SIGINT" in err
    assert_nothing_left(tmp_path)


def test_no_environment_is_exit_2(tmp_path: Path):
    r = run(["--vm", "true"], tmp_path, {"PANOHEAD_VM_KERNEL": "/nonexistent/vmlinuz-6.1"})
    assert r.returncode == 2
    assert "no kernel image" in r.stderr and "--vm given" in r.stderr, r.stderr
    assert_nothing_left(tmp_path)


def test_usage_errors(tmp_path: Path):
    for args in ([], ["--timeout", "x", "true"], ["--bogus", "true"]):
        r = run(args, tmp_path)
        assert r.returncode == 2, (args, r.stderr)
        assert "ERROR" in r.stderr
