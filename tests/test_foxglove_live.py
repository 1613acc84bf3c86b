"""`--foxglove PORT` (issue 11, item 2): Foxglove's WebSocket protocol on loopback advertises the
state channel with its JSON Schema, and a subscriber receives the live states."""

from __future__ import annotations

import asyncio
import json
import struct

import pytest
import websockets

from server.testing import Service, free_port
from twin.contract import state_schema

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)


def test_foxglove_live_advertises_the_state_with_its_schema_and_streams_it():
    port = free_port()
    s = Service(extra=["--foxglove", str(port)])
    try:
        s.wait_online()

        async def client():
            async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"],
                                          open_timeout=10) as ws:
                channel = None
                for _ in range(50):
                    msg = await asyncio.wait_for(ws.recv(), 5)
                    if isinstance(msg, str):
                        doc = json.loads(msg)
                        if doc.get("op") == "advertise":
                            for ch in doc["channels"]:
                                if ch["topic"] == "koraidon/state":
                                    channel = ch
                            if channel:
                                break
                assert channel, "no koraidon/state channel advertised"
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": channel["id"]}]}))
                states = []
                while len(states) < 20:
                    msg = await asyncio.wait_for(ws.recv(), 5)
                    if isinstance(msg, bytes) and msg[0] == 0x01:  # message data: opcode, subscription, timestamp, payload
                        sub_id, = struct.unpack_from("<I", msg, 1)
                        assert sub_id == 1
                        states.append(json.loads(msg[13:]))
                return channel, states

        channel, states = asyncio.run(client())
        assert channel["encoding"] == "json" and channel["schemaEncoding"] == "jsonschema"
        assert json.loads(channel["schema"]) == state_schema()
        assert all("roll_rad" in st for st in states) and states[-1]["t"] > states[0]["t"]
    finally:
        assert s.stop() < 5.0
