"""One launcher for the whole service: the twin, the API server and the 3D view as child processes.

Prints the URLs, restarts a child that dies (with a backoff, and an event on
`<prefix>/events`), replaces a twin that hangs (no state for 2 s while not paused), and on
Ctrl-C or SIGTERM stops every child within 5 s.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import signal
import subprocess
import sys
import threading
import time

from server.api import TOKEN_ENV
from twin.bus import BackgroundSession, Topics, encode, zenoh_config

STOP_GRACE_S = 3.5  # SIGTERM, then SIGKILL: all children gone well within 5 s
BACKOFF_S = (0.5, 1.0, 2.0, 4.0, 8.0)
HEALTHY_AFTER_S = 10.0  # a child that ran this long starts its backoff over
# A hung twin (SIGSTOP, a deadlock) keeps its Zenoh liveliness token alive; only the state
# stream's silence tells. No state for this long (and not paused): kill it and start another.
HUNG_AFTER_S = 2.0
FIRST_STATE_GRACE_S = 30.0  # a fresh twin compiles its model before its first state
PAUSED_MARK = encode({"paused": True})[1:-1]  # b'"paused":true' as the twin's encoder writes it


def _die_with_parent() -> None:
    """In the child, before exec: SIGKILL me when the launcher dies, even by SIGKILL (Linux prctl)."""
    try:
        import ctypes

        pr_set_pdeathsig = 1
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(pr_set_pdeathsig, signal.SIGKILL)
    except (OSError, AttributeError):
        pass  # not Linux: Ctrl-C and SIGTERM still stop every child


@dataclasses.dataclass
class Child:
    name: str
    argv: list
    proc: subprocess.Popen | None = None
    started: float = 0.0
    restarts: int = 0
    backoff_index: int = 0
    next_start: float = 0.0


class Launcher:
    def __init__(self, children: list[Child], endpoint: str, prefix: str, token: str | None = None) -> None:
        self.children = children
        self.token = token  # handed to the children in their environment, never on a command line
        self.stop_event = threading.Event()
        self.topics = Topics(prefix)
        self.urls: dict[str, str] = {}
        self._lock = threading.Lock()
        self._last_state = None  # monotonic time of the last state seen on Zenoh
        self._paused = False
        self._state_sub = None
        self._bg = BackgroundSession(zenoh_config(connect=[endpoint]), on_open=self._subscribe)

    def _subscribe(self, session) -> None:
        self._state_sub = session.declare_subscriber(self.topics.state, self._on_state)

    def _on_state(self, sample) -> None:
        # Zenoh's thread, 100 Hz: note the time and the paused flag, without parsing the state.
        self._last_state = time.monotonic()
        self._paused = PAUSED_MARK in sample.payload.to_bytes()

    def _hung(self, child: Child, now: float) -> float | None:
        """Seconds the running twin has been silent, if that counts as hung; else None."""
        if child.name != "twin" or child.proc is None or child.proc.poll() is not None or self._paused:
            return None
        last = self._last_state
        if last is None or last < child.started:  # nothing from this twin yet
            return now - child.started if now - child.started > FIRST_STATE_GRACE_S else None
        return now - last if now - last > HUNG_AFTER_S else None

    def event(self, kind: str, **fields) -> None:
        payload = {"schema": 1, "type": kind, "source": "launcher", "wall_time": time.time(), **fields}
        print(f"launcher: {kind} {json.dumps(fields)}", flush=True)
        if self._bg.session is not None:
            try:
                self._bg.session.put(self.topics.events, encode(payload))
            except Exception:
                pass

    def _pump(self, child: Child, proc: subprocess.Popen) -> None:
        for line in proc.stdout:
            text = line.rstrip()
            with self._lock:
                print(f"[{child.name}] {text}", flush=True)
            if text.startswith("viewer: http://"):
                self.urls["viewer"] = text.split()[1]

    def _start(self, child: Child) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        if self.token:
            env[TOKEN_ENV] = self.token
        child.proc = subprocess.Popen(
            child.argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, start_new_session=True,
            preexec_fn=_die_with_parent,
        )
        child.started = time.monotonic()
        threading.Thread(target=self._pump, args=(child, child.proc), daemon=True).start()

    def run(self) -> int:
        for c in self.children:
            self._start(c)
        while not self.stop_event.wait(0.1):
            now = time.monotonic()
            for c in self.children:
                silent = self._hung(c, now)
                if silent is not None:
                    self.event("child_hung", child=c.name, silent_s=round(silent, 2))
                    try:
                        os.killpg(c.proc.pid, signal.SIGKILL)  # a stopped process dies to SIGKILL too
                    except ProcessLookupError:
                        pass
                    c.proc.wait()
                if c.proc is not None and c.proc.poll() is not None:
                    code = c.proc.returncode
                    ran = now - c.started
                    if ran >= HEALTHY_AFTER_S:
                        c.backoff_index = 0
                    delay = BACKOFF_S[min(c.backoff_index, len(BACKOFF_S) - 1)]
                    c.backoff_index += 1
                    c.proc = None
                    c.next_start = now + delay
                    self.event("child_exited", child=c.name, exit_code=code, restart_in_s=delay)
                elif c.proc is None and now >= c.next_start:
                    c.restarts += 1
                    self._start(c)
                    self.event("child_restarted", child=c.name, restarts=c.restarts)
        return self.shutdown()

    def shutdown(self) -> int:
        live = [c.proc for c in self.children if c.proc is not None and c.proc.poll() is None]
        for p in live:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + STOP_GRACE_S
        for p in live:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        for p in live:
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait()
        try:
            if self._state_sub is not None:
                self._state_sub.undeclare()
            self._bg.close()
        except Exception:
            pass
        print("launcher: all children stopped", flush=True)
        return 0


def build_children(args) -> list[Child]:
    py = sys.executable
    twin = [py, "-m", "twin", "--endpoint", args.endpoint, "--prefix", args.prefix, "--speed", str(args.speed),
            "--watchdog-s", str(getattr(args, "watchdog_s", 0.5))]
    if args.riderless:
        twin.append("--riderless")
    if getattr(args, "plant", "inprocess") != "inprocess":
        twin += ["--plant", args.plant]
    if getattr(args, "law", "paper") != "paper":
        twin += ["--law", args.law]
    if getattr(args, "controller", "protected") != "protected":
        twin += ["--controller", args.controller]
    api = [py, "-m", "server.api", "--host", args.host, "--port", str(args.port), "--endpoint", args.endpoint, "--prefix", args.prefix]
    if getattr(args, "foxglove", None) is not None:
        api += ["--foxglove", str(args.foxglove)]
    if getattr(args, "shared_controls", False):
        api += ["--shared-controls"]
    if getattr(args, "record", None):
        api += ["--record", os.path.abspath(args.record)]
    elif getattr(args, "record_dir", None):
        api += ["--record-dir", os.path.abspath(args.record_dir)]
    children = [Child("twin", twin), Child("api", api)]
    if not args.no_viewer and importlib.util.find_spec("web_panels.viewer") is not None:
        viewer = [py, "-m", "web_panels.viewer", "--host", args.viewer_host, "--port", str(args.viewer_port),
                  "--endpoint", args.endpoint, "--prefix", args.prefix]
        children.append(Child("viewer", viewer))
    return children
