"""Scripted client: a YAML list of requests and expectations (issue #3).

Script format (every key checked; unknown keys are an error naming the step)::

    domain: 0                 # optional; --domain overrides
    timeout_s: 2.0            # default reply timeout of `request` steps
    connect_timeout_s: 10     # wait for the server before the first step
    steps:
      - request: take_control           # name from hil.client.REQUEST_KINDS, or a raw number
        client: a                       # optional; clients are created on first use (default "main")
        args: {...}                     # gaze_target: azimuth_rad, elevation_rad, disparity_rad,
                                        #   confidence, image_stamp_ns, target_id
                                        # joint_target: position_rad: [y, p, r], max_velocity_rad_s
                                        # get/set_parameters: parameters: {name: value} or [names]
        version: [2, 0]                 # optional protocol version override
        expect: OK                      # ResultCode name (default OK)
        expect_message: "substring"     # optional
        within_s: 2.0                   # optional reply timeout
        expect_parameters: {k_roll: 0.5}  # optional, values in the reply (tolerance 1e-9)
      - expect_status: {mode: READY, homed: true, has_owner: true, fault_text: "substr", within_s: 3}
      - expect_joint: {joint: yaw, value_rad: 0.5, tolerance_rad: 0.01, within_s: 2}
      - gaze_stream: {azimuth_rad: 0.2, elevation_rad: 0.0, disparity_rad: 0.0, rate_hz: 20, duration_s: 0.5, client: a}
      - sleep_s: 0.2
      - close_client: a                 # delete its participant (the server sees it vanish)

The first unmet expectation stops the run with a readable report (exit code 1); a malformed
script exits with 2 before anything is sent.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import yaml

from hil.client.client import JOINTS, KIND_NAMES, REQUEST_KINDS, Client, RequestTimeout, gaze_target, joint_target
from hil.protocol.dds import types as T


class ScriptError(ValueError):
    """The script itself is malformed."""


class ExpectationFailed(AssertionError):
    pass


@dataclass
class StepReport:
    index: int
    summary: str
    ok: bool
    detail: str = ""
    elapsed_s: float = 0.0


@dataclass
class RunReport:
    steps: list[StepReport] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.steps)

    def text(self) -> str:
        lines = []
        for s in self.steps:
            mark = "ok  " if s.ok else "FAIL"
            lines.append(f"[{mark}] step {s.index}: {s.summary} ({s.elapsed_s * 1000:.0f} ms)")
            if s.detail:
                lines.append(f"       {s.detail}")
        failed = [s for s in self.steps if not s.ok]
        lines.append(f"FAILED at step {failed[0].index}: {failed[0].detail}" if failed
                     else f"PASSED: {len(self.steps)} steps")
        return "\n".join(lines)


_STEP_KEYS = {
    "request": {"request", "client", "args", "version", "expect", "expect_message", "within_s", "expect_parameters"},
    "expect_status": {"expect_status"},
    "expect_joint": {"expect_joint"},
    "gaze_stream": {"gaze_stream"},
    "sleep_s": {"sleep_s"},
    "close_client": {"close_client"},
}
_RESULT_NAMES = {c.name for c in T.ResultCode}
_MODE_NAMES = {m.name for m in T.Mode}


def _number(where: str, v, lo=-math.inf, hi=math.inf) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ScriptError(f"{where}: expected a number, got {v!r}")
    if not lo <= v <= hi:
        raise ScriptError(f"{where}: {v} outside [{lo}, {hi}]")
    return float(v)


def _only(where: str, d, allowed: set[str]):
    if not isinstance(d, dict):
        raise ScriptError(f"{where}: expected a mapping, got {d!r}")
    unknown = set(d) - allowed
    if unknown:
        raise ScriptError(f"{where}: unknown key(s) {sorted(unknown)} (allowed: {sorted(allowed)})")


def parse(text: str, name: str = "<script>") -> dict:
    """Validates a script fully before it runs; returns the parsed mapping."""
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ScriptError(f"{name}: YAML error: {e}") from None
    _only(name, doc, {"domain", "timeout_s", "connect_timeout_s", "steps"})
    if "domain" in doc:
        _number(f"{name}: domain", doc["domain"], 0, 232)
    steps = doc.get("steps")
    if not isinstance(steps, list) or not steps:
        raise ScriptError(f"{name}: 'steps' must be a non-empty list")
    for i, step in enumerate(steps, 1):
        where = f"{name}: step {i}"
        if not isinstance(step, dict):
            raise ScriptError(f"{where}: expected a mapping, got {step!r}")
        kinds = [k for k in _STEP_KEYS if k in step]
        if len(kinds) != 1:
            raise ScriptError(f"{where}: needs exactly one of {sorted(_STEP_KEYS)}, got {sorted(step)}")
        _only(where, step, _STEP_KEYS[kinds[0]])
        kind = kinds[0]
        if kind == "request":
            r = step["request"]
            if not (isinstance(r, int) and not isinstance(r, bool)) and r not in REQUEST_KINDS:
                raise ScriptError(f"{where}: unknown request {r!r} (known: {sorted(REQUEST_KINDS)}, or a number)")
            if "expect" in step and step["expect"] not in _RESULT_NAMES:
                raise ScriptError(f"{where}: expect {step['expect']!r} is not a ResultCode ({sorted(_RESULT_NAMES)})")
            if "within_s" in step:
                _number(f"{where}: within_s", step["within_s"], 0, 600)
            if "version" in step and (not isinstance(step["version"], list) or len(step["version"]) != 2):
                raise ScriptError(f"{where}: version must be [major, minor]")
            _build_request_args(where, r, step.get("args", {}))
        elif kind == "expect_status":
            e = step["expect_status"]
            _only(where, e, {"mode", "homed", "has_owner", "fault_text", "within_s"})
            if "mode" in e and e["mode"] not in _MODE_NAMES:
                raise ScriptError(f"{where}: mode {e['mode']!r} not one of {sorted(_MODE_NAMES)}")
        elif kind == "expect_joint":
            e = step["expect_joint"]
            _only(where, e, {"joint", "value_rad", "tolerance_rad", "within_s"})
            if e.get("joint") not in JOINTS:
                raise ScriptError(f"{where}: joint must be one of {sorted(JOINTS)}")
            _number(f"{where}: value_rad", e.get("value_rad"))
            _number(f"{where}: tolerance_rad", e.get("tolerance_rad", 1e-3), 0, 10)
        elif kind == "gaze_stream":
            g = step["gaze_stream"]
            _only(where, g, {"azimuth_rad", "elevation_rad", "disparity_rad", "confidence", "rate_hz",
                             "duration_s", "client", "no_target"})
            _number(f"{where}: rate_hz", g.get("rate_hz", 10), 0.1, 1000)
            _number(f"{where}: duration_s", g.get("duration_s", 1), 0, 600)
        elif kind == "sleep_s":
            _number(f"{where}: sleep_s", step["sleep_s"], 0, 600)
    return doc


def _build_request_args(where: str, request, args) -> dict:
    _only(f"{where}: args", args, {"azimuth_rad", "elevation_rad", "disparity_rad", "confidence",
                                   "image_stamp_ns", "target_id", "position_rad", "max_velocity_rad_s",
                                   "parameters"})
    kw = {}
    gaze_keys = {"azimuth_rad", "elevation_rad", "disparity_rad", "confidence", "image_stamp_ns", "target_id"}
    if gaze_keys & set(args):
        # Numbers only, but NaN/inf are allowed on purpose (to test REJECTED_RANGE).
        kw["gaze"] = gaze_target(**{k: args[k] for k in gaze_keys & set(args)})
    if {"position_rad", "max_velocity_rad_s"} & set(args):
        kw["joint"] = joint_target(args.get("position_rad", (0, 0, 0)), args.get("max_velocity_rad_s", 0))
    if "parameters" in args:
        p = args["parameters"]
        if isinstance(p, dict):
            kw["parameters"] = [(k, float(v)) for k, v in p.items()]
        elif isinstance(p, list):
            kw["parameters"] = [str(n) for n in p]
        else:
            raise ScriptError(f"{where}: args.parameters must be a mapping or a list of names")
    return kw


class Runner:
    def __init__(self, doc: dict, domain: int | None = None, name: str = "<script>"):
        self.doc = doc
        self.name = name
        self.domain = int(domain if domain is not None else doc.get("domain", 0))
        self.timeout_s = float(doc.get("timeout_s", 2.0))
        self.connect_timeout_s = float(doc.get("connect_timeout_s", 10.0))
        self.clients: dict[str, Client] = {}

    def client(self, name: str) -> Client:
        if name not in self.clients:
            c = Client(self.domain)
            if not c.wait_for_server(self.connect_timeout_s):
                raise ExpectationFailed(f"client '{name}': no panohead server on domain {self.domain} "
                                        f"within {self.connect_timeout_s:g} s")
            self.clients[name] = c
        return self.clients[name]

    def close(self):
        for c in self.clients.values():
            c.close()
        self.clients.clear()

    def run(self) -> RunReport:
        report = RunReport()
        try:
            for i, step in enumerate(self.doc["steps"], 1):
                t0 = time.monotonic()
                summary = self._summary(step)
                try:
                    detail = self._step(step) or ""
                    report.steps.append(StepReport(i, summary, True, detail, time.monotonic() - t0))
                except ExpectationFailed as e:
                    report.steps.append(StepReport(i, summary, False, str(e), time.monotonic() - t0))
                    break
        finally:
            self.close()
        return report

    @staticmethod
    def _summary(step: dict) -> str:
        if "request" in step:
            s = f"request {step['request']}"
            if "client" in step:
                s += f" (client {step['client']})"
            return s + f" -> expect {step.get('expect', 'OK')}"
        key = next(iter(step))
        return f"{key} {step[key]}"

    def _step(self, step: dict) -> str | None:
        if "request" in step:
            return self._request(step)
        if "expect_status" in step:
            return self._expect_status(step["expect_status"])
        if "expect_joint" in step:
            return self._expect_joint(step["expect_joint"])
        if "gaze_stream" in step:
            return self._gaze_stream(step["gaze_stream"])
        if "sleep_s" in step:
            c = next(iter(self.clients.values()), None)
            end = time.monotonic() + float(step["sleep_s"])
            while time.monotonic() < end:
                if c:
                    c._pump(min(0.05, end - time.monotonic()))
                else:
                    time.sleep(min(0.05, end - time.monotonic()))
            return None
        if "close_client" in step:
            c = self.clients.pop(step["close_client"], None)
            if c is None:
                raise ExpectationFailed(f"close_client: no client named {step['close_client']!r}")
            c.close()
            return None
        raise ScriptError(f"unknown step {step}")

    def _request(self, step: dict) -> str:
        c = self.client(step.get("client", "main"))
        r = step["request"]
        kind = r if isinstance(r, int) else REQUEST_KINDS[r]
        kw = _build_request_args("request", r, step.get("args", {}))
        if "version" in step:
            kw["version"] = tuple(step["version"])
        within = float(step.get("within_s", self.timeout_s))
        try:
            rep = c.request(kind, timeout_s=within, **kw)
        except RequestTimeout as e:
            raise ExpectationFailed(f"{e} (request {KIND_NAMES.get(kind, kind)}, client {c.id_text})") from None
        want = step.get("expect", "OK")
        got = f"{rep.code.name}: '{rep.message}' (mode {rep.mode.name})"
        if rep.code.name != want:
            raise ExpectationFailed(f"expected {want} within {within:g} s, got {got}")
        if "expect_message" in step and step["expect_message"] not in rep.message:
            raise ExpectationFailed(f"reply message '{rep.message}' lacks '{step['expect_message']}'")
        for name, value in (step.get("expect_parameters") or {}).items():
            found = [p for p in rep.parameters if p.name == name]
            if not found:
                raise ExpectationFailed(f"reply has no parameter {name!r} (got {[p.name for p in rep.parameters]})")
            if abs(found[0].value - float(value)) > 1e-9:
                raise ExpectationFailed(f"parameter {name} = {found[0].value}, expected {value}")
        return got

    def _any_client(self) -> Client:
        return next(iter(self.clients.values()), None) or self.client("main")

    def _expect_status(self, e: dict) -> str:
        c = self._any_client()
        within = float(e.get("within_s", self.timeout_s))

        def ok(cl):
            s = cl.status
            if s is None:
                return False
            if "mode" in e and s.mode.name != e["mode"]:
                return False
            if "homed" in e and bool(s.homed) != bool(e["homed"]):
                return False
            if "has_owner" in e and bool(s.has_owner) != bool(e["has_owner"]):
                return False
            if "fault_text" in e and not any(e["fault_text"] in f.text for f in s.faults):
                return False
            return True

        if not c.wait_until(ok, within):
            s = c.status
            seen = "no status received" if s is None else (
                f"mode {s.mode.name}, homed {s.homed}, has_owner {s.has_owner}, "
                f"faults {[f.text for f in s.faults]}")
            raise ExpectationFailed(f"status {e} not seen within {within:g} s; last: {seen}")
        return f"mode {c.status.mode.name}"

    def _expect_joint(self, e: dict) -> str:
        c = self._any_client()
        idx = JOINTS[e["joint"]]
        value, tol = float(e["value_rad"]), float(e.get("tolerance_rad", 1e-3))
        within = float(e.get("within_s", self.timeout_s))

        def ok(cl):
            js = cl.joint_state
            return js is not None and abs(js.joints[idx].position_rad - value) <= tol

        if not c.wait_until(ok, within):
            js = c.joint_state
            seen = "no joint state received" if js is None else f"{js.joints[idx].position_rad:.6f} rad"
            raise ExpectationFailed(f"joint {e['joint']} did not reach {value} ± {tol} rad within {within:g} s; last {seen}")
        return f"{e['joint']} = {c.joint_state.joints[idx].position_rad:.6f} rad"

    def _gaze_stream(self, g: dict) -> str:
        c = self.client(g.get("client", "main"))
        period = 1.0 / float(g.get("rate_hz", 10))
        end = time.monotonic() + float(g.get("duration_s", 1))
        n = 0
        target = None if g.get("no_target") else gaze_target(
            g.get("azimuth_rad", 0), g.get("elevation_rad", 0), g.get("disparity_rad", 0), g.get("confidence", 1))
        while time.monotonic() < end:
            c.stream_gaze(target)
            n += 1
            c._pump(period)
        return f"{n} samples"


def run_file(path: str, domain: int | None = None) -> RunReport:
    with open(path, encoding="utf-8") as f:
        doc = parse(f.read(), path)
    return Runner(doc, domain, path).run()
