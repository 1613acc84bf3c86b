"""The Zenoh contract between the twin and everything that watches or drives it.

No MuJoCo here: the viewer and the API server import this module only.
Everything stays on loopback: multicast scouting off, the twin listens on
tcp/127.0.0.1:7447, the others connect to it and listen nowhere.
"""

from __future__ import annotations

import dataclasses
import json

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
    def cmd_any(self) -> str:
        return f"{self.prefix}/cmd/**"

    @property
    def events(self) -> str:
        return f"{self.prefix}/events"

    @property
    def model(self) -> str:
        return f"{self.prefix}/model"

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


def zenoh_config(listen: list[str] | None = None, connect: list[str] | None = None) -> zenoh.Config:
    """A peer that scouts nothing, listens only where told, and retries its connections quickly."""
    for e in (listen or []) + (connect or []):
        check_loopback_endpoint(e)
    c = zenoh.Config()
    c.insert_json5("mode", '"peer"')
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("scouting/gossip/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps(listen or []))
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
