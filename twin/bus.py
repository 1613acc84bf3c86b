"""The Zenoh contract between the twin and everything that watches or drives it.

No MuJoCo here: the viewer and the API server import this module only.
Everything stays on loopback: multicast and gossip scouting off. The twin's
session is a Zenoh *router* listening on tcp/127.0.0.1:7447; the API server,
the viewer, the launcher and any tool are *clients* that connect to it and
listen nowhere. (Peers connected to one peer do not route to each other, so
the viewer's liveliness and queryable would not reach the server.)
"""

from __future__ import annotations

import dataclasses
import json
import threading

import zenoh

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
DEFAULT_PREFIX = "koraidon"
STATE_RATE_HZ = 100.0


@dataclasses.dataclass(frozen=True)
class Topics:
    """Key expressions under a prefix (default ``koraidon``)."""

    prefix: str = DEFAULT_PREFIX

    @property
    def state(self) -> str:
        return f"{self.prefix}/state"

    @property
    def cmd_rider(self) -> str:
        return f"{self.prefix}/cmd/rider"

    @property
    def cmd_remote(self) -> str:
        return f"{self.prefix}/cmd/remote"

    @property
    def cmd_sim(self) -> str:
        return f"{self.prefix}/cmd/sim"

    @property
    def cmd_gains(self) -> str:
        return f"{self.prefix}/cmd/gains"

    @property
    def view_seek(self) -> str:
        """The 3D view's moment: {"mode": "history", "t", "state", "trail"} from the dashboard's timeline, or {"mode": "live"}."""
        return f"{self.prefix}/view/seek"

    @property
    def cmd_replay(self) -> str:
        """twin-replay only: {"seek_t": t} plays the recording on from simulated time t."""
        return f"{self.prefix}/cmd/replay"

    @property
    def cmd_course(self) -> str:
        """Start a lap of a course (twin/courses/), or stop it."""
        return f"{self.prefix}/cmd/course"

    @property
    def course(self) -> str:
        """The lap in progress: its score at 10 Hz and at every gate, cone and finish (twin/courses/score.py)."""
        return f"{self.prefix}/course"

    @property
    def gains(self) -> str:
        """Queryable: a gains request answered with the gains or the reason they were refused."""
        return f"{self.prefix}/gains"

    @property
    def trace(self) -> str:
        """Queryable: the input trace of the running plant (twin/campaign/trace.py format)."""
        return f"{self.prefix}/trace"

    @property
    def accepted(self) -> str:
        """Every command the twin applied, with its tick, simulated time and source."""
        return f"{self.prefix}/accepted"

    @property
    def robot_commands(self) -> str:
        """Controller -> robot: actuator commands (twin/plant.py, docs/ROBOT_INTERFACE.md)."""
        return f"{self.prefix}/robot/commands"

    @property
    def robot_sensors(self) -> str:
        """Robot -> controller: sensors, one message per commands message in lock-step."""
        return f"{self.prefix}/robot/sensors"

    @property
    def sim_plant(self) -> str:
        """Queryable of a simulated plant only: reset, the virtual rider, pushes, truth."""
        return f"{self.prefix}/sim/plant"

    @property
    def sim_truth(self) -> str:
        """A simulated plant's truth at the end of a twin step, when its last commands ask for it."""
        return f"{self.prefix}/sim/truth"

    @property
    def cmd_any(self) -> str:
        return f"{self.prefix}/cmd/**"

    @property
    def events(self) -> str:
        return f"{self.prefix}/events"

    @property
    def model(self) -> str:
        return f"{self.prefix}/model"

    @property
    def schema(self) -> str:
        return f"{self.prefix}/schema"

    @property
    def alive_twin(self) -> str:
        return f"{self.prefix}/alive/twin"

    @property
    def alive_viewer(self) -> str:
        return f"{self.prefix}/alive/viewer"

    @property
    def viewer_info(self) -> str:
        return f"{self.prefix}/viewer/info"


def check_loopback_endpoint(endpoint: str) -> None:
    """Refuse anything but a TCP endpoint on 127.0.0.0/8 or [::1]."""
    if not endpoint.startswith("tcp/"):
        raise ValueError(f"only tcp endpoints are supported, got {endpoint!r}")
    host = endpoint[4:].rsplit(":", 1)[0]
    if not (host.startswith("127.") or host in ("[::1]", "localhost")):
        raise ValueError(f"Zenoh endpoint {endpoint!r} is not on loopback")


def zenoh_config(listen: list[str] | None = None, connect: list[str] | None = None, mode: str | None = None) -> zenoh.Config:
    """A session that scouts nothing, listens only where told, and retries its connections quickly.

    Default mode: router when listening (the twin), client when connecting.
    """
    for e in (listen or []) + (connect or []):
        check_loopback_endpoint(e)
    mode = mode or ("router" if listen else "client")
    if mode not in ("router", "client", "peer"):
        raise ValueError(f"unknown Zenoh mode {mode!r}")
    c = zenoh.Config()
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("scouting/gossip/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps(listen or []))
    # Send each message at once: Zenoh's batching holds a message up to 1 ms for company, which the
    # plant's lock-step round trip (twin/plant.py, one per control tick) pays twice per tick; our
    # rates (at most 1000 messages/s, under a flood) need no batching.
    c.insert_json5("transport/link/tx/queue/batching/enabled", "false")
    if connect:
        c.insert_json5("connect/endpoints", json.dumps(connect))
        c.insert_json5("connect/timeout_ms", "-1")
        c.insert_json5("connect/exit_on_failure", "false")
        c.insert_json5("connect/retry", '{"period_init_ms": 100, "period_max_ms": 250, "period_increase_factor": 1.5}')
    return c


def encode(payload: dict) -> bytes:
    return json.dumps(payload, separators=(",", ":"), allow_nan=False).encode()


def decode(sample) -> str:
    return sample.payload.to_string()


class BackgroundSession:
    """Open a Zenoh session on a thread and call `on_open(session)` once it is up.

    A client's `zenoh.open` blocks until it reaches the router (the twin); the
    API server and the viewer must serve "twin offline" meanwhile instead of
    hanging. Once open, Zenoh reconnects by itself when the twin restarts.
    """

    def __init__(self, config: zenoh.Config, on_open=None) -> None:
        self.session: zenoh.Session | None = None
        self._on_open = on_open
        self._closed = False
        self._ready = threading.Event()
        threading.Thread(target=self._open, args=(config,), daemon=True, name="zenoh-open").start()

    def _open(self, config: zenoh.Config) -> None:
        session = zenoh.open(config)
        if self._closed:
            session.close()
            return
        if self._on_open is not None:
            self._on_open(session)
        self.session = session
        self._ready.set()

    def wait(self, timeout_s: float | None = None) -> bool:
        return self._ready.wait(timeout_s)

    def close(self) -> None:
        self._closed = True
        if self.session is not None:
            self.session.close()
