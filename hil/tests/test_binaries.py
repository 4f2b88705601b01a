"""Issue #2 item 6: every binary has --help and --version, and its YAML loader rejects unknown keys,
wrong types, out-of-range values, broken YAML and missing files with a message naming the file and
the key — and exits non-zero without doing anything."""
from __future__ import annotations

import re

import pytest

from hil import testing

BINARIES = ["vision_pc/vision_pc", "neck_controller/neck_controller", "sim_motor/sim_motor"]


def _exe(rel: str):
    try:
        return testing.binary(rel)
    except FileNotFoundError as e:
        pytest.skip(str(e))


@pytest.mark.parametrize("rel", BINARIES)
def test_help_and_version(rel):
    exe = _exe(rel)
    name = rel.split("/")[-1]
    h = testing.run([exe, "--help"])
    assert h.returncode == 0 and "usage:" in h.stdout and "--version" in h.stdout
    v = testing.run([exe, "--version"])
    assert v.returncode == 0 and re.fullmatch(rf"{name} \d+\.\d+\.\d+ \(panohead\)\n", v.stdout), v.stdout


@pytest.mark.parametrize("rel", BINARIES)
def test_unknown_key_is_named(rel, tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("definitely_not_a_key: 1\n")
    r = testing.run([_exe(rel), "--config", cfg])
    assert r.returncode != 0
    assert str(cfg) in r.stderr and "unknown key 'definitely_not_a_key'" in r.stderr and "line 1" in r.stderr, r.stderr


@pytest.mark.parametrize("rel", BINARIES)
def test_broken_yaml_and_missing_file(rel, tmp_path):
    exe = _exe(rel)
    cfg = tmp_path / "broken.yaml"
    cfg.write_text("a: [1, 2\n")
    r = testing.run([exe, "--config", cfg])
    assert r.returncode != 0 and str(cfg) in r.stderr and "invalid YAML" in r.stderr, r.stderr
    r = testing.run([exe, "--config", tmp_path / "absent.yaml"])
    assert r.returncode != 0 and "absent.yaml" in r.stderr and "cannot open" in r.stderr, r.stderr


@pytest.mark.parametrize("rel", BINARIES)
def test_unknown_option_is_a_usage_error(rel):
    r = testing.run([_exe(rel), "--no-such-option"])
    assert r.returncode == 2 and "--no-such-option" in r.stderr


@pytest.mark.parametrize("rel", BINARIES)
def test_default_config_is_valid(rel):
    """The shipped default (config/<name>.yaml) passes the loader's own validation."""
    exe = _exe(rel)
    name = rel.split("/")[-1]
    r = testing.run([exe, "--config", testing.REPO / "config" / f"{name}.yaml", "--check-config"])
    assert r.returncode == 0, r.stderr
    assert "config ok" in r.stdout, r.stdout
