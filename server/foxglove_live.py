"""`--foxglove PORT`: the live state on a Foxglove WebSocket (foxglove-sdk), for Foxglove's app.

Channels carry the twin's JSON as published, with the state's JSON Schema, named after the
Zenoh keys (`koraidon/state`, `koraidon/events`), so Foxglove's Plot panel takes
`/koraidon/state.roll_rad` directly. Loopback only: the Foxglove WebSocket protocol has no
token, so it never leaves 127.0.0.1 (from elsewhere: an SSH tunnel), whatever --host the API has.
"""

from __future__ import annotations

import foxglove
from foxglove import Channel

from twin.bus import Topics
from twin.contract import state_schema

DEFAULT_PORT = 8765


class FoxgloveLive:
    def __init__(self, topics: Topics, port: int = DEFAULT_PORT) -> None:
        self.server = foxglove.start_server(name="koraidon twin", host="127.0.0.1", port=port)
        self.state = Channel(topics.state, schema=state_schema(), message_encoding="json")
        self.events = Channel(topics.events, schema={"type": "object"}, message_encoding="json")

    @property
    def port(self) -> int:
        return self.server.port

    def on_state(self, raw: bytes) -> None:
        self.state.log(raw)

    def on_event(self, raw: bytes) -> None:
        self.events.log(raw)

    def close(self) -> None:
        self.server.stop()
