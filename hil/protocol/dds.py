"""The DDS types generated from protocol/dds/panohead.idl, for Python.

The generated package ``panohead`` lives in the build tree
(``$PANOHEAD_BUILD_DIR/generated/python``, default ``build/release``); importing this module puts
it on sys.path and re-exports it as ``hil.protocol.dds.types``::

    from hil.protocol.dds import types as T, qos_for
    req = T.Request(...)
"""
from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

from hil.protocol import REPO_ROOT
from hil.protocol import qos as _qos


def build_dir() -> Path:
    env = os.environ.get("PANOHEAD_BUILD_DIR")
    p = Path(env) if env else REPO_ROOT / "build" / "release"
    return p if p.is_absolute() else REPO_ROOT / p


def generated_python_dir() -> Path:
    return build_dir() / "generated" / "python"


def _import_types():
    gen = generated_python_dir()
    if not (gen / "panohead" / "__init__.py").is_file():
        raise ImportError(
            f"generated DDS types not found in {gen}: build the 'panohead_dds_python' target "
            f"(cmake --build {build_dir()} --target panohead_dds_python) or set PANOHEAD_BUILD_DIR")
    if str(gen) not in sys.path:
        sys.path.insert(0, str(gen))
    return importlib.import_module("panohead")


types = _import_types()

_profiles = None


def qos_for(topic_name: str, path=None):
    """The Cyclone QoS of a topic from qos.xml (cached for the default file)."""
    global _profiles
    if path is not None:
        return _qos.to_cyclone_qos(_qos.load_file(path)[topic_name])
    if _profiles is None:
        _profiles = _qos.load_file()
    if topic_name not in _profiles:
        raise _qos.QosError(f"{_qos.default_qos_file()}: no qos_profile named '{topic_name}'")
    return _qos.to_cyclone_qos(_profiles[topic_name])
