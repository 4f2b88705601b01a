"""Python side of panohead's protocols (issue #3).

- ``hil.protocol.can``: the CAN protocol from ``protocol/can/panohead.dbc`` through cantools, with
  the E2E (CRC-8/SAE-J1850 + rolling counter) helpers.
- ``hil.protocol.busload``: worst-case bus load of the DBC at its own cycle times.
- ``hil.protocol.dds``: the DDS types generated from ``protocol/dds/panohead.idl`` (build tree) and
  the QoS profile loader.
"""
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
