"""The Python DDS client of the panohead protocol."""
from __future__ import annotations

import collections
import math
import time
import uuid

from cyclonedds.core import InstanceState, Listener, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from hil.protocol.dds import qos_for
from hil.protocol.dds import types as T

# Request names used by scripts and the CLI -> REQ_* numbers from the IDL.
REQUEST_KINDS = {
    "enable": T.REQ_ENABLE,
    "disable": T.REQ_DISABLE,
    "home": T.REQ_HOME,
    "reset_fault": T.REQ_RESET_FAULT,
    "stop": T.REQ_STOP,
    "gaze_target": T.REQ_GAZE_TARGET,
    "joint_target": T.REQ_JOINT_TARGET,
    "get_parameters": T.REQ_GET_PARAMETERS,
    "set_parameters": T.REQ_SET_PARAMETERS,
    "take_control": T.REQ_TAKE_CONTROL,
    "release_control": T.REQ_RELEASE_CONTROL,
}
KIND_NAMES = {v: k for k, v in REQUEST_KINDS.items()}
JOINTS = {"yaw": 0, "pitch": 1, "roll": 2}


class RequestTimeout(TimeoutError):
    pass


def gaze_target(azimuth_rad=0.0, elevation_rad=0.0, disparity_rad=0.0, confidence=1.0,
                image_stamp_ns=0, target_id=0) -> T.GazeTarget:
    return T.GazeTarget(azimuth_rad=float(azimuth_rad), elevation_rad=float(elevation_rad),
                        disparity_rad=float(disparity_rad), confidence=float(confidence),
                        image_stamp_ns=int(image_stamp_ns), target_id=int(target_id))


def joint_target(position_rad=(0.0, 0.0, 0.0), max_velocity_rad_s=0.0) -> T.JointTarget:
    pos = [float(v) for v in position_rad]
    if len(pos) != 3:
        raise ValueError(f"position_rad needs 3 values (yaw, pitch, roll), got {len(pos)}")
    return T.JointTarget(position_rad=pos, max_velocity_rad_s=float(max_velocity_rad_s))


class Client:
    """One protocol client (one participant, one UUID). Not thread-safe."""

    def __init__(self, domain_id: int = 0, client_id: bytes | None = None,
                 version: tuple[int, int] = (T.PROTOCOL_VERSION_MAJOR, T.PROTOCOL_VERSION_MINOR)):
        self.client_id = list(client_id or uuid.uuid4().bytes)
        self.version = version
        self._seq = 0
        self.dp = DomainParticipant(domain_id)

        def topic(name, typ):
            return Topic(self.dp, name, typ, qos=qos_for(name))

        t_req, t_rep = topic(T.TOPIC_REQUEST, T.Request), topic(T.TOPIC_REPLY, T.Reply)
        t_gaze, t_js = topic(T.TOPIC_GAZE_TARGET, T.GazeStream), topic(T.TOPIC_JOINT_STATE, T.JointState)
        t_st = topic(T.TOPIC_STATUS, T.Status)
        # Matched-reader count of the request writer (the Python API has no matched-subscriptions
        # query): a request written before the server matched would be lost.
        self._req_matched = 0

        def on_matched(_writer, status):
            self._req_matched = status.current_count

        self._w_req = DataWriter(self.dp, t_req, qos=qos_for(T.TOPIC_REQUEST),
                                 listener=Listener(on_publication_matched=on_matched))
        self._r_rep = DataReader(self.dp, t_rep, qos=qos_for(T.TOPIC_REPLY))
        self._w_gaze = DataWriter(self.dp, t_gaze, qos=qos_for(T.TOPIC_GAZE_TARGET))
        self._r_js = DataReader(self.dp, t_js, qos=qos_for(T.TOPIC_JOINT_STATE))
        self._r_st = DataReader(self.dp, t_st, qos=qos_for(T.TOPIC_STATUS))
        any_state = SampleState.Any | ViewState.Any | InstanceState.Any
        self._ws = WaitSet(self.dp)
        # Conditions are kept referenced: a collected condition is deleted from the waitset.
        self._conds = [ReadCondition(r, any_state) for r in (self._r_rep, self._r_js, self._r_st)]
        for cond in self._conds:
            self._ws.attach(cond)
        self._entities = [t_req, t_rep, t_gaze, t_js, t_st, self._w_req, self._r_rep, self._w_gaze,
                          self._r_js, self._r_st, *self._conds, self._ws]
        self.joint_state: T.JointState | None = None
        self.status: T.Status | None = None
        # Every status taken, newest last (the server publishes one per mode/homed/fault change,
        # stamped with the controller time it saw it at, plus one per period and per request).
        self.statuses: collections.deque[T.Status] = collections.deque(maxlen=256)
        self._replies: dict[int, T.Reply] = {}

    @property
    def id_text(self) -> str:
        return str(uuid.UUID(bytes=bytes(self.client_id)))

    def close(self) -> None:
        """Deletes the participant: the server sees this client's writers vanish."""
        if self.dp is None:
            return
        # Children first, then the participant (Entity.__del__ deletes once and forgets the handle).
        for e in reversed(self._entities):
            e.__del__()
        self._entities.clear()
        self.dp.__del__()
        self.dp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _header(self, version=None, client_id=None):
        self._seq = (self._seq + 1) & 0xFFFFFFFF
        major, minor = version or self.version
        return T.RequestHeader(client_id=list(client_id or self.client_id), sequence_number=self._seq,
                               version_major=int(major), version_minor=int(minor))

    def _pump(self, timeout_s: float) -> None:
        """Waits up to timeout_s for any sample, then drains replies, joint states and statuses."""
        self._ws.wait(duration(seconds=max(0.0, timeout_s)))
        for rep in self._r_rep.take(64):
            if isinstance(rep, T.Reply) and list(rep.client_id) == self.client_id:
                self._replies[rep.sequence_number] = rep
        for js in self._r_js.take(64):
            if isinstance(js, T.JointState):
                self.joint_state = js
        for st in self._r_st.take(16):
            if isinstance(st, T.Status):
                self.status = st
                self.statuses.append(st)

    def send(self, kind: int, *, gaze: T.GazeTarget | None = None, joint: T.JointTarget | None = None,
             parameters: list | None = None, version=None, client_id=None) -> int:
        """Writes a request; returns its sequence number. `parameters`: [(name, value)] or names."""
        params = []
        for p in parameters or []:
            name, value = (p, 0.0) if isinstance(p, str) else p
            params.append(T.Parameter(name=str(name), value=float(value), min=0.0, max=0.0))
        header = self._header(version, client_id)
        req = T.Request(client_id=list(header.client_id), header=header, kind=int(kind),
                        gaze=gaze or gaze_target(confidence=0.0), joint=joint or joint_target(),
                        parameters=params)
        self._w_req.write(req)
        return header.sequence_number

    def wait_reply(self, seq: int, timeout_s: float) -> T.Reply:
        deadline = time.monotonic() + timeout_s
        while seq not in self._replies:
            left = deadline - time.monotonic()
            if left <= 0:
                raise RequestTimeout(f"no reply to request #{seq} within {timeout_s:g} s")
            self._pump(left)
        return self._replies.pop(seq)

    def request(self, kind: int, timeout_s: float = 2.0, **kw) -> T.Reply:
        return self.wait_reply(self.send(kind, **kw), timeout_s)

    def wait_for_server(self, timeout_s: float = 10.0) -> bool:
        """True once the request writer is matched by a server reader and a Status arrived."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self._req_matched > 0 and self.status is not None:
                return True
            self._pump(0.05)
        return False

    def stream_gaze(self, target: T.GazeTarget | None) -> None:
        header = self._header()
        self._w_gaze.write(T.GazeStream(client_id=list(header.client_id), header=header,
                                        has_target=target is not None,
                                        target=target or gaze_target(confidence=0.0)))

    def wait_until(self, predicate, timeout_s: float):
        """Pumps until predicate(self) is truthy; returns its value or None at the timeout."""
        deadline = time.monotonic() + timeout_s
        while True:
            v = predicate(self)
            if v:
                return v
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self._pump(min(left, 0.05))


def mode_name(mode) -> str:
    return mode.name if hasattr(mode, "name") else str(mode)


def is_finite_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
