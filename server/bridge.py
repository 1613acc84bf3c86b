"""The API server's side of the Zenoh contract: latest state, events, liveliness, commands."""

from __future__ import annotations

import collections
import json
import threading
import time

import zenoh

from server.history import History, state_time
from twin.bus import DEFAULT_ENDPOINT, DEFAULT_PREFIX, BackgroundSession, Topics, encode, zenoh_config

ONLINE_MAX_STATE_AGE_S = 1.0


class ZenohBridge:
    """A Zenoh peer connected to the twin. Callbacks only store; readers copy under a lock."""

    def __init__(self, endpoint: str = DEFAULT_ENDPOINT, prefix: str = DEFAULT_PREFIX) -> None:
        self.topics = Topics(prefix)
        self._lock = threading.Lock()
        self._state_raw: bytes | None = None
        self._state: dict | None = None
        self._state_received = 0.0
        self._alive = False
        self._viewer_alive = False
        self.events: collections.deque = collections.deque(maxlen=500)
        self._event_seq = 0
        self._viewer_url: str | None = None
        self._course: dict | None = None  # the latest on `koraidon/course` (twin/courses/score.py)
        self._subs: list = []
        self.history = History()  # the last 10 minutes at full rate (server/history.py)
        self.state_listeners: list = []  # (raw bytes) -> None, on Zenoh's thread: store or forward only
        self.event_listeners: list = []
        self._bg = BackgroundSession(zenoh_config(connect=[endpoint]), self._declare)

    def _declare(self, session: zenoh.Session) -> None:
        lv = session.liveliness()
        self._subs = [
            session.declare_subscriber(self.topics.state, self._on_state),
            session.declare_subscriber(self.topics.events, self._on_event),
            session.declare_subscriber(self.topics.course, self._on_course),
            lv.declare_subscriber(self.topics.alive_twin, self._on_alive, history=True),
            lv.declare_subscriber(self.topics.alive_viewer, self._on_viewer_alive, history=True),
        ]

    @property
    def session(self) -> zenoh.Session | None:
        return self._bg.session

    # -- callbacks ------------------------------------------------------------------------
    def _on_state(self, sample) -> None:
        raw = sample.payload.to_bytes()
        with self._lock:
            self._state_raw = raw
            self._state = None  # parsed lazily by readers
            self._state_received = time.monotonic()
        t = state_time(raw)
        if t is not None:
            self.history.add(raw, t)
        for listener in self.state_listeners:
            listener(raw)

    def _on_event(self, sample) -> None:
        raw = sample.payload.to_bytes()
        for listener in self.event_listeners:
            listener(raw)
        try:
            ev = json.loads(raw)
        except ValueError:
            return
        with self._lock:
            self._event_seq += 1
            ev["event_seq"] = self._event_seq
            self.events.append(ev)

    def _on_course(self, sample) -> None:
        try:
            doc = json.loads(sample.payload.to_bytes())
        except ValueError:
            return
        if isinstance(doc, dict):
            with self._lock:
                self._course = doc

    def course(self) -> dict | None:
        with self._lock:
            return None if self._course is None else dict(self._course)

    def _on_alive(self, sample) -> None:
        with self._lock:
            self._alive = sample.kind == zenoh.SampleKind.PUT

    def _on_viewer_alive(self, sample) -> None:
        with self._lock:
            self._viewer_alive = sample.kind == zenoh.SampleKind.PUT
            if not self._viewer_alive:
                self._viewer_url = None

    # -- readers --------------------------------------------------------------------------
    def state_age_s(self) -> float | None:
        with self._lock:
            return None if self._state_raw is None else time.monotonic() - self._state_received

    def online(self) -> bool:
        age = self.state_age_s()
        with self._lock:
            alive = self._alive
        return alive and age is not None and age <= ONLINE_MAX_STATE_AGE_S

    def state(self) -> dict | None:
        with self._lock:
            if self._state is None and self._state_raw is not None:
                self._state = json.loads(self._state_raw)
            return self._state

    def state_raw(self) -> bytes | None:
        with self._lock:
            return self._state_raw

    def recent_events(self, after_seq: int = 0, limit: int = 100) -> list:
        with self._lock:
            return [e for e in self.events if e["event_seq"] > after_seq][-limit:]

    def viewer_url(self) -> str | None:
        """The 3D view's real URL (viser may move ports), asked of the viewer over Zenoh."""
        with self._lock:
            if not self._viewer_alive:
                return None
            if self._viewer_url:
                return self._viewer_url
        if self.session is None:
            return None
        try:
            for reply in self.session.get(self.topics.viewer_info, timeout=0.5):
                if reply.ok is not None:
                    url = json.loads(reply.ok.payload.to_bytes()).get("url")
                    with self._lock:
                        self._viewer_url = url
                    return url
        except Exception:
            return None
        return None

    # -- commands -------------------------------------------------------------------------
    def put(self, key: str, payload: dict, source: str = "rest") -> None:
        """Publish a command; the attachment tells the twin (and recordings) where it came from."""
        if self.session is None:
            raise ConnectionError("no Zenoh session to the twin yet")
        self.session.put(key, encode(payload), attachment=source.encode())

    def ask(self, key: str, payload: dict, timeout_s: float = 2.0) -> dict | None:
        """A Zenoh query with a JSON payload; the first reply's JSON, or None if nobody answered."""
        if self.session is None:
            return None
        try:
            for reply in self.session.get(key, payload=encode(payload), timeout=timeout_s):
                if reply.ok is not None:
                    return json.loads(reply.ok.payload.to_bytes())
        except Exception:
            return None
        return None

    def close(self) -> None:
        for s in self._subs:
            try:
                s.undeclare()
            except Exception:
                pass
        self._bg.close()
