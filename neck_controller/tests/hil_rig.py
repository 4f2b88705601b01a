"""The HIL rig over vcan shared by the vcan suites: the REAL sim_motor (lockstep, 50 mN·m
power-off brakes on motors A and B: the DISABLED head stays put however long DDS start-up takes)
and the REAL neck_controller (``--backend can``, lockstep) on a fresh DDS domain, with the
wall-clock DDS watchdogs stretched for an emulated VM; ``Rig.tb`` is the Modbus test bench
(ground truth, fault injection), ``Rig.client`` the scripted DDS client (hil.client)."""
from __future__ import annotations

import os

import yaml

from hil import testing
from hil.client import testing as ct
from hil.client.client import REQUEST_KINDS, Client, mode_name
from hil.protocol import can as pc
from hil.protocol import dds as hil_dds
from hil.testbench.process import SimMotor

from neck_process import NeckProcess

CONFIG = testing.REPO / "config" / "neck_controller.yaml"
SIM_CONFIG = testing.REPO / "config" / "sim_motor.yaml"
# Holding brake per pitch/roll motor: 50 mN·m at the shaft = 6.9 N·m at the 138:1 gear output,
# against at most ~0.8 N·m of gravity on pitch (1.5 kg, centre of mass 2 cm forward, 5 cm up).
BRAKE_MNM = 50.0
WALL_LIMIT_S = 300.0  # a step-budgeted loop fails instead of hanging if the lockstep stops


def _config(tmp_path) -> str:
    cfg = yaml.safe_load(CONFIG.read_text())
    cfg["control"]["clock"] = "lockstep"
    cfg["homing"]["speed_deg_s"] = 57.0
    cfg["homing"]["yaw_search_deg"] = 20.0  # the index (DRIVE_STATUS every 100 steps) needs more travel at 57 deg/s
    path = tmp_path / "neck_controller.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


def _sim_config(tmp_path, initial_yaw_deg: float) -> str:
    cfg = yaml.safe_load(SIM_CONFIG.read_text())
    cfg["pitch_roll_motor"]["brake_holding_mnm"] = BRAKE_MNM
    cfg["joints"]["yaw"]["initial_deg"] = initial_yaw_deg
    path = tmp_path / "sim_motor.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


def _lockstep_qos(tmp_path) -> str:
    """qos.xml with wall-clock watchdogs stretched (liveliness 1 s -> 120 s, gaze deadline 0.5 s ->
    60 s): in lockstep on an emulated VM 1 s of wall time is ~30 simulated steps, so the wall-clock
    DDS watchdogs would fire on a healthy client. They are tested in real time on the host
    (hil/scripts/conformance/ownership.yaml); the step-based gaze watchdog stays as configured."""
    text = (testing.REPO / "protocol" / "dds" / "qos.xml").read_text()
    text = text.replace("<lease_duration><sec>1</sec>", "<lease_duration><sec>120</sec>")
    text = text.replace("<period><sec>0</sec><nanosec>500000000</nanosec></period>", "<period><sec>60</sec><nanosec>0</nanosec></period>")
    path = tmp_path / "qos_lockstep.xml"
    path.write_text(text)
    return str(path)


class Rig:
    def __init__(self, tmp_path, initial_yaw_deg: float = 0.0):
        self.domain = ct.random_domain()
        qos = _lockstep_qos(tmp_path)
        self.env = ct.dds_env(PANOHEAD_QOS_FILE=qos)
        self._saved_env = {k: os.environ.get(k) for k in ("CYCLONEDDS_URI", "PANOHEAD_QOS_FILE")}
        os.environ["CYCLONEDDS_URI"] = self.env["CYCLONEDDS_URI"]
        os.environ["PANOHEAD_QOS_FILE"] = qos
        hil_dds._profiles = None  # hil.protocol.dds caches the default file's profiles
        self.sim = SimMotor(clock="lockstep", can="vcan0", config=_sim_config(tmp_path, initial_yaw_deg)).start()
        self.tb = self.sim.bench()
        self.neck = NeckProcess(["--config", _config(tmp_path), "--backend", "can", "--can", "vcan0",
                                 "--dds-domain", self.domain, "--status-every", "0"], self.env)
        self.client = Client(domain_id=self.domain)
        assert self.client.wait_for_server(30.0), "neck_controller's DDS server not seen"
        self.db = pc.load_db()

    def close(self):
        self.client.close()
        rc = self.neck.stop()
        self.sim.stop()
        for k, v in self._saved_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        hil_dds._profiles = None
        assert rc == 0, f"neck_controller exit {rc}:\n{self.neck.output}"

    def request(self, name, expect="OK", timeout_s=10.0, **kw):
        rep = self.client.request(REQUEST_KINDS[name], timeout_s=timeout_s, **kw)
        assert rep.code.name == expect, f"{name}: {rep.code.name} {rep.message!r}"
        return rep

    def status(self, timeout_s=60.0, **want):
        def ok(c):
            s = c.status
            if s is None:
                return None
            if "mode" in want and mode_name(s.mode) != want["mode"]:
                return None
            if "homed" in want and bool(s.homed) != want["homed"]:
                return None
            return s
        s = self.client.wait_until(ok, timeout_s)
        assert s is not None, f"status {want} not reached in {timeout_s} s; last {self.client.status}"
        return s

    def joint_state(self):
        self.client.wait_until(lambda c: False, 0.05)
        return self.client.joint_state

    def sim_step(self):
        return self.tb.truth().step
