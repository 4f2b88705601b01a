"""Loader of protocol/dds/qos.xml for Python (the C++ twin is panohead::dds::QosProfiles).

Same subset and the same errors: unknown elements or values raise QosError naming file, line and
element. ``to_cyclone_qos(spec)`` builds a ``cyclonedds.qos.Qos``.
"""
from __future__ import annotations

import os
import xml.parsers.expat
from dataclasses import dataclass
from pathlib import Path

from hil.protocol import REPO_ROOT

QOS_FILE = REPO_ROOT / "protocol" / "dds" / "qos.xml"
INFINITE_NS = 2**63 - 1


class QosError(ValueError):
    pass


@dataclass(frozen=True)
class QosSpec:
    reliable: bool = False
    max_blocking_ns: int = 100_000_000
    transient_local: bool = False
    keep_all: bool = False
    depth: int = 1
    deadline_ns: int = INFINITE_NS
    liveliness_manual_by_participant: bool = False
    lease_ns: int = INFINITE_NS


class _Node:
    """Minimal element with its source line (ElementTree's C parser does not keep lines)."""

    def __init__(self, tag, attrib, line):
        self.tag, self.attrib, self.line, self.text, self.children = tag, attrib, line, "", []

    def __iter__(self):
        return iter(self.children)

    def get(self, key):
        return self.attrib.get(key)


def _parse_xml(text: str, name: str) -> _Node:
    p = xml.parsers.expat.ParserCreate(namespace_separator="}")
    stack: list[_Node] = []
    root: list[_Node] = []

    def start(tag, attrib):
        node = _Node(tag, attrib, p.CurrentLineNumber)
        (stack[-1].children if stack else root).append(node)
        stack.append(node)

    def end(_tag):
        stack.pop()

    def data(chars):
        if stack:
            stack[-1].text += chars

    p.StartElementHandler, p.EndElementHandler, p.CharacterDataHandler = start, end, data
    try:
        p.Parse(text, True)
    except xml.parsers.expat.ExpatError as e:
        raise QosError(f"{name}:{e.lineno}: XML error: {xml.parsers.expat.ErrorString(e.code)}") from None
    return root[0]


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


class _Ctx:
    def __init__(self, name: str):
        self.name = name

    def fail(self, e, why: str):
        raise QosError(f"{self.name}:{getattr(e, 'line', 0)}: <{_local(e.tag) if e is not None else '?'}>: {why}")

    def text(self, e) -> str:
        t = (e.text or "").strip()
        if not t:
            self.fail(e, "empty element")
        return t

    def integer(self, e, lo: int, hi: int) -> int:
        t = self.text(e)
        try:
            v = int(t, 10)
        except ValueError:
            self.fail(e, f"'{t}' is not an integer")
        if not lo <= v <= hi:
            self.fail(e, f"{v} outside [{lo}, {hi}]")
        return v

    def duration(self, e) -> int:
        children = list(e)
        if not children:
            t = self.text(e)
            if t in ("DURATION_INFINITY", "DURATION_INFINITE_SEC"):
                return INFINITE_NS
            self.fail(e, f"expected <sec>/<nanosec> or DURATION_INFINITY, got '{t}'")
        sec = nsec = 0
        for ch in children:
            n = _local(ch.tag)
            if n == "sec":
                sec = self.integer(ch, 0, 1_000_000_000)
            elif n == "nanosec":
                nsec = self.integer(ch, 0, 999_999_999)
            else:
                self.fail(ch, "unknown element (expected sec, nanosec)")
        return sec * 1_000_000_000 + nsec

    def only(self, e, names):
        for ch in e:
            if _local(ch.tag) not in names:
                self.fail(ch, "unknown element")

    def child(self, e, name):
        for ch in e:
            if _local(ch.tag) == name:
                return ch
        return None

    def kind(self, policy, allowed) -> str:
        k = self.child(policy, "kind")
        if k is None:
            self.fail(policy, "missing <kind>")
        v = self.text(k)
        if v not in allowed:
            self.fail(k, f"'{v}' not one of: {', '.join(allowed)}")
        return v


def _parse_topic_qos(c: _Ctx, tq) -> QosSpec:
    s = {}
    for p in tq:
        n = _local(p.tag)
        if n == "reliability":
            c.only(p, {"kind", "max_blocking_time"})
            s["reliable"] = c.kind(p, ["RELIABLE_RELIABILITY_QOS", "BEST_EFFORT_RELIABILITY_QOS"]) == "RELIABLE_RELIABILITY_QOS"
            mb = c.child(p, "max_blocking_time")
            if mb is not None:
                s["max_blocking_ns"] = c.duration(mb)
        elif n == "durability":
            c.only(p, {"kind"})
            s["transient_local"] = c.kind(p, ["VOLATILE_DURABILITY_QOS", "TRANSIENT_LOCAL_DURABILITY_QOS"]) == "TRANSIENT_LOCAL_DURABILITY_QOS"
        elif n == "history":
            c.only(p, {"kind", "depth"})
            s["keep_all"] = c.kind(p, ["KEEP_LAST_HISTORY_QOS", "KEEP_ALL_HISTORY_QOS"]) == "KEEP_ALL_HISTORY_QOS"
            d = c.child(p, "depth")
            if d is not None:
                s["depth"] = c.integer(d, 1, 1000)
        elif n == "deadline":
            c.only(p, {"period"})
            per = c.child(p, "period")
            if per is None:
                c.fail(p, "missing <period>")
            s["deadline_ns"] = c.duration(per)
            if s["deadline_ns"] <= 0:
                c.fail(per, "deadline period must be > 0")
        elif n == "liveliness":
            c.only(p, {"kind", "lease_duration"})
            s["liveliness_manual_by_participant"] = c.kind(
                p, ["AUTOMATIC_LIVELINESS_QOS", "MANUAL_BY_PARTICIPANT_LIVELINESS_QOS"]) == "MANUAL_BY_PARTICIPANT_LIVELINESS_QOS"
            ld = c.child(p, "lease_duration")
            if ld is not None:
                s["lease_ns"] = c.duration(ld)
                if s["lease_ns"] <= 0:
                    c.fail(p, "lease_duration must be > 0")
        else:
            c.fail(p, "unsupported policy (supported: reliability, durability, history, deadline, liveliness)")
    return QosSpec(**s)


def load_string(xml_text: str, name: str = "<string>") -> dict[str, QosSpec]:
    root = _parse_xml(xml_text, name)
    c = _Ctx(name)
    if _local(root.tag) != "dds":
        c.fail(root, "root element must be <dds>")
    c.only(root, {"qos_library"})
    profiles: dict[str, QosSpec] = {}
    for lib in root:
        c.only(lib, {"qos_profile"})
        for prof in lib:
            pname = prof.get("name")
            if not pname:
                c.fail(prof, "missing name attribute")
            c.only(prof, {"topic_qos"})
            tqs = [ch for ch in prof if _local(ch.tag) == "topic_qos"]
            if not tqs:
                c.fail(prof, "missing <topic_qos>")
            if len(tqs) > 1:
                c.fail(tqs[1], "duplicate <topic_qos>")
            if pname in profiles:
                c.fail(prof, f"duplicate profile '{pname}'")
            profiles[pname] = _parse_topic_qos(c, tqs[0])
    if not profiles:
        c.fail(root, "no qos_profile")
    return profiles


def default_qos_file() -> Path:
    env = os.environ.get("PANOHEAD_QOS_FILE")
    return Path(env) if env else QOS_FILE


def load_file(path: str | Path | None = None) -> dict[str, QosSpec]:
    path = Path(path) if path else default_qos_file()
    try:
        text = path.read_text()
    except OSError as e:
        raise QosError(f"{path}: cannot open QoS profile file: {e.strerror}") from None
    return load_string(text, str(path))


def to_cyclone_qos(spec: QosSpec):
    from cyclonedds.qos import Policy, Qos

    def dur(ns: int):
        from cyclonedds.util import duration
        return duration(infinite=True) if ns == INFINITE_NS else ns

    policies = [
        Policy.Reliability.Reliable(dur(spec.max_blocking_ns)) if spec.reliable else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal if spec.transient_local else Policy.Durability.Volatile,
        Policy.History.KeepAll if spec.keep_all else Policy.History.KeepLast(spec.depth),
        Policy.Deadline(dur(spec.deadline_ns)),
        (Policy.Liveliness.ManualByParticipant if spec.liveliness_manual_by_participant
         else Policy.Liveliness.Automatic)(dur(spec.lease_ns)),
    ]
    return Qos(*policies)
