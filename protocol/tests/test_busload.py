"""Bus-load tool: formula, the DBC's own cycle times at 1 Mbit/s within 50 %, over-budget exit."""
import json
import subprocess
import sys

from hil.protocol import REPO_ROOT
from hil.protocol.busload import frame_bits

DBC = REPO_ROOT / "protocol" / "can" / "panohead.dbc"


def run(*args):
    return subprocess.run([sys.executable, "-m", "hil.protocol.busload", *map(str, args)], cwd=REPO_ROOT,
                          capture_output=True, text=True)


def test_formula_matches_design_doc():
    # docs/can_bus_design.md: 8-byte frame 135 bits, 4-byte 95, SYNC (2) 75, DRIVE_CMD (7) 125.
    assert [frame_bits(n) for n in (8, 4, 2, 7, 0)] == [135, 95, 75, 125, 55]
    assert frame_bits(8, extended=True) == 64 + 67 + (54 + 64 - 1) // 4


def test_dbc_load_within_half_of_1mbit():
    r = run(DBC, "--bitrate", 1_000_000, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["ok"] and out["total_load_percent"] <= 50.0
    per = {f["name"]: f for f in out["frames"]}
    assert len(per) == 16
    # The 1 kHz frames alone: SYNC 75 + DRIVE_CMD 125 + 3 x DRIVE_FB 95 = 485 bit/ms.
    fast = sum(f["bits_per_s"] for f in out["frames"] if f["cycle_ms"] == 1)
    assert fast == 485_000
    assert 48.5 < out["total_load_percent"] < 50.0


def test_table_output_and_over_budget_exit():
    r = run(DBC)
    assert r.returncode == 0 and "DRIVE_CMD" in r.stdout and "OK" in r.stdout.splitlines()[-1]
    r = run(DBC, "--bitrate", 500_000)  # the same traffic at 500 kbit/s is ~99 %
    assert r.returncode == 1 and "OVER BUDGET" in r.stdout


def test_frame_without_cycle_time_is_an_error(tmp_path):
    bad = tmp_path / "bad.dbc"
    bad.write_text('VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: A\n\nBO_ 1 X: 1 A\n SG_ s : 0|8@1+ (1,0) [0|255] "" A\n')
    r = run(bad)
    assert r.returncode == 2 and "no GenMsgCycleTime" in r.stderr
