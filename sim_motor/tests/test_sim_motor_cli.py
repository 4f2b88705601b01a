"""sim_motor command line without CAN (runs on any host): clear errors and exit code 2 for bad
input, and the register map the Python client assumes is the one the binary serves."""
from __future__ import annotations

import json

import pytest

from hil import testing
from hil.testbench import check_register_map


@pytest.fixture(scope="module")
def sim_bin():
    try:
        return testing.binary("sim_motor/sim_motor")
    except FileNotFoundError as e:
        pytest.skip(str(e))


def test_register_map_matches_python_client(sim_bin):
    out = testing.run([sim_bin, "--print-registers"], check=True)
    assert check_register_map(json.loads(out.stdout)) == []


def test_missing_interface_exits_2_naming_it(sim_bin):
    out = testing.run([sim_bin, "--can", "nosuchcan7", "--modbus", "off"])
    assert out.returncode == 2
    assert "nosuchcan7" in out.stderr


@pytest.mark.parametrize("yaml_text, key", [
    ("plant:\n  period_us: 5\n", "plant.period_us"),
    ("pitch_roll_motor:\n  gear_ratio: 0\n", "pitch_roll_motor.gear_ratio"),
    ("joints:\n  roll:\n    initial_deg: 31\n", "joints.roll.initial_deg"),
    ("encoder:\n  lines: 500\n", "encoder.lines"),
    ("plant: [\n", "sim_motor_bad.yaml"),
])
def test_bad_config_exits_2_naming_the_key(sim_bin, tmp_path, yaml_text, key):
    cfg = tmp_path / "sim_motor_bad.yaml"
    cfg.write_text(yaml_text)
    out = testing.run([sim_bin, "--config", cfg, "--can", "vcan0", "--modbus", "off"])
    assert out.returncode == 2
    assert key in out.stderr, out.stderr


def test_missing_config_file_exits_2(sim_bin, tmp_path):
    out = testing.run([sim_bin, "--config", tmp_path / "absent.yaml"])
    assert out.returncode == 2
    assert "absent.yaml" in out.stderr


@pytest.mark.parametrize("args, text", [
    (["--clock", "fast"], "--clock"),
    (["--modbus", "localhost"], "HOST:PORT"),
    (["--modbus", "127.0.0.1:99999"], "99999"),
    (["--bogus"], "bogus"),
])
def test_bad_usage_exits_2(sim_bin, args, text):
    out = testing.run([sim_bin, *args])
    assert out.returncode == 2
    assert text in out.stderr
