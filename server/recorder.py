"""Recording the service to MCAP (issue 11): the state at 100 Hz, every applied command with its
source and simulated time, the events, the model once, the run's configuration, and at the end
the input trace that re-simulates the run exactly.

We write MCAP with the `mcap` library (not foxglove-sdk): the recorder subscribes to Zenoh keys
that already carry JSON, so it only needs a container writer with JSON Schema channels, and
`mcap` is small, pure Python and has the reader the tests use. Foxglove opens the files as they
are: every channel is JSON with a JSON Schema, named after its Zenoh key (`koraidon/state`, ...).

Crash safety: messages go into ZSTD chunks of CHUNK_BYTES; a chunk, larger than the file's
buffer, goes to the operating system as soon as it is full, so a file cut off by a crash keeps
everything up to its last chunk (MCAP readers recover a file without its summary). Files rotate
at `max_bytes`.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import foxglove.messages as fm
from mcap.writer import CompressionType, Writer

from server.foxglove_scene import SCENE_TOPIC, TF_TOPIC, RobotFoxglove, course_scene, no_course
from server.history import state_time
from twin.bus import Topics
from twin.contract import state_schema
from twin.campaign.trace import project_version

CHUNK_BYTES = 256 * 1024  # about 2.5 s of state: what a crash can lose
MAX_BYTES = 512 * 1024 * 1024
OBJECT_SCHEMA = {"type": "object"}
ACCEPTED_SCHEMA = {
    "type": "object", "required": ["tick", "t", "channel", "payload", "source"],
    "properties": {"tick": {"type": "integer"}, "t": {"type": "number"}, "channel": {"type": "string"},
                   "payload": {"type": "object"}, "source": {"enum": ["rest", "ws", "zenoh", "scenario", "watchdog"]}},
}


def _utc_stamp() -> str:
    """20261214T051322.417Z: to the millisecond, so that a quick stop-and-start gets a new file."""
    t = time.time()
    return time.strftime("%Y%m%dT%H%M%S", time.gmtime(t)) + f".{int(t * 1000) % 1000:03d}Z"


class Recorder:
    """Writes what the twin publishes to DIR/koraidon-<UTC time>.mcap, from the API's Zenoh session."""

    def __init__(self, session_fn, topics: Topics, directory: str | Path, max_bytes: int = MAX_BYTES) -> None:
        self._session_fn = session_fn  # () -> the live zenoh.Session or None
        self.topics = topics
        self.directory = Path(directory)
        self.max_bytes = max_bytes
        self._lock = threading.Lock()  # the writer: taken by every sample's callback
        # start() and stop() one at a time, whole (not _lock: undeclaring waits for running callbacks).
        # Without it, a stop between start()'s writer and its subscribers (the --record start on its
        # thread, a stop from the API) left three subscribers behind, and the next start wrote
        # every message twice.
        self._control = threading.Lock()
        self._writer: Writer | None = None
        self._file = None
        self._subs: list = []
        self.files: list[str] = []
        self.messages = 0
        self.started_wall: float | None = None

    # -- control ---------------------------------------------------------------------------
    def start(self) -> dict:
        with self._control:
            session = self._session_fn()
            if session is None:
                raise ConnectionError("no Zenoh session to the twin yet")
            with self._lock:
                if self._writer is not None:
                    return self.status_locked()
                self.directory.mkdir(parents=True, exist_ok=True)
                self.messages, self.files, self.started_wall = 0, [], time.time()
                self._open_locked(session)
            t = self.topics
            self._subs = [session.declare_subscriber(key, self._on_sample) for key in (t.state, t.events, t.accepted, t.course)]
            return self.status()

    def stop(self) -> dict:
        with self._control:
            for s in self._subs:
                try:
                    s.undeclare()
                except Exception:
                    pass
            self._subs = []
            session = self._session_fn()
            with self._lock:
                if self._writer is None:
                    return self.status_locked()
                if session is not None:
                    self._write_query_locked(session, self.topics.trace, "trace")  # the run's input trace, to its end
                self._close_locked()
                return self.status_locked()

    def status(self) -> dict:
        with self._lock:
            return self.status_locked()

    def status_locked(self) -> dict:
        current = self.files[-1] if self.files else None
        size = Path(current).stat().st_size if current and Path(current).exists() else 0
        return {"recording": self._writer is not None, "file": current, "bytes": size, "files": list(self.files),
                "messages": self.messages, "directory": str(self.directory)}

    # -- writing ---------------------------------------------------------------------------
    def _open_locked(self, session) -> None:
        path = self.directory / f"koraidon-{_utc_stamp()}.mcap"
        self._file = open(path, "wb")  # buffered: only the small records between chunks wait in it
        w = Writer(self._file, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
        w.start(profile="", library=f"koraidon-twin {project_version()}")
        schema = lambda name, doc: w.register_schema(name, "jsonschema", json.dumps(doc).encode())  # noqa: E731
        s_state = schema("koraidon.State", state_schema())
        s_obj = schema("koraidon.Object", OBJECT_SCHEMA)
        s_acc = schema("koraidon.Accepted", ACCEPTED_SCHEMA)
        t = self.topics
        self._channels = {
            t.state: w.register_channel(t.state, "json", s_state),
            t.events: w.register_channel(t.events, "json", s_obj),
            t.accepted: w.register_channel(t.accepted, "json", s_acc),
            "model": w.register_channel(t.model, "json", s_obj),
            "config": w.register_channel(f"{t.prefix}/config", "json", s_obj),
            "trace": w.register_channel(t.trace, "json", s_obj),
            t.course: w.register_channel(t.course, "json", s_obj),
        }
        # The robot for Foxglove's 3D panel (server/foxglove_scene.py): protobuf, with the SDK's schemas.
        for topic, cls in ((TF_TOPIC, fm.FrameTransforms), (SCENE_TOPIC, fm.SceneUpdate)):
            sch = cls.get_schema()
            self._channels[topic] = w.register_channel(topic, "protobuf", w.register_schema(sch.name, sch.encoding, sch.data))
        self._robot: RobotFoxglove | None = None
        self._course_name: str | None = None
        self._writer = w
        self.files.append(str(path))
        model = self._write_query_locked(session, t.model, "model")
        if model is not None:
            self._robot = RobotFoxglove(json.loads(model))
            self._add_locked(SCENE_TOPIC, self._robot.scene().encode(), time.time_ns())
        self._write_query_locked(session, t.trace, "config", transform=_config_of)

    def _write_query_locked(self, session, key: str, channel: str, transform=None) -> None:
        try:
            for reply in session.get(key, timeout=3.0):
                if reply.ok is not None:
                    data = reply.ok.payload.to_bytes()
                    if transform is not None:
                        data = json.dumps(transform(json.loads(data))).encode()
                    now = time.time_ns()
                    self._writer.add_message(self._channels[channel], log_time=now, data=data, publish_time=now)
                    self.messages += 1
                    return data
        except Exception:
            pass
        return None

    def _add_locked(self, channel: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        self._writer.add_message(self._channels[channel], log_time=log_time, data=data,
                                 publish_time=log_time if publish_time is None else publish_time)
        self.messages += 1

    def _on_sample(self, sample) -> None:
        key = str(sample.key_expr)
        data = sample.payload.to_bytes()
        now = time.time_ns()
        with self._lock:
            if self._writer is None or key not in self._channels:
                return
            t = state_time(data) if key == self.topics.state else None
            sim_ns = now if t is None else int(t * 1e9)
            self._writer.add_message(self._channels[key], log_time=now, data=data, publish_time=sim_ns)
            self.messages += 1
            if key == self.topics.state and self._robot is not None:
                tf = self._robot.transforms(json.loads(data))
                if tf is not None:
                    self._add_locked(TF_TOPIC, tf.encode(), now, sim_ns)
            elif key == self.topics.course:
                self._course_locked(data, now)
            if self._file.tell() > self.max_bytes:  # rotate: the next file starts with the model and config again
                session = self._session_fn()
                self._close_locked()
                if session is not None:
                    self._open_locked(session)

    def _course_locked(self, data: bytes, now: int) -> None:
        """The course's cones and lines in the 3D scene when a lap starts; deleted when it ends."""
        from twin.courses import COURSES, load

        try:
            name = json.loads(data).get("course")
        except (ValueError, AttributeError):
            return
        name = name if name in COURSES else None
        if name != self._course_name:
            self._course_name = name
            self._add_locked(SCENE_TOPIC, (course_scene(load(name)) if name else no_course()).encode(), now)

    def _close_locked(self) -> None:
        try:
            self._writer.finish()
        finally:
            self._file.close()
            self._writer, self._file = None, None

    def close(self) -> None:
        if self._writer is not None:
            self.stop()


def _config_of(trace_doc: dict) -> dict:
    """The run's configuration: what the input trace says about the plant, and the software."""
    return {"plant": trace_doc.get("plant"), "tick_s": trace_doc.get("tick_s"),
            "project_version": trace_doc.get("project_version"), "meta": trace_doc.get("meta")}


def window_mcap(states_raw: list[bytes], topics: Topics) -> bytes:
    """States (as published) as a small MCAP file, with the state's JSON Schema."""
    import io

    buf = io.BytesIO()
    w = Writer(buf, compression=CompressionType.ZSTD)
    w.start(profile="", library=f"koraidon-twin {project_version()}")
    sid = w.register_schema("koraidon.State", "jsonschema", json.dumps(state_schema()).encode())
    cid = w.register_channel(topics.state, "json", sid)
    for raw in states_raw:
        try:
            doc = json.loads(raw)
        except ValueError:
            continue
        wall = int(doc.get("wall_time", 0.0) * 1e9)
        w.add_message(cid, log_time=wall, data=raw, publish_time=int(doc.get("t", 0.0) * 1e9))
    w.finish()
    return buf.getvalue()
