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


def test_foxglove_live_streams_the_robots_frames_and_its_scene_for_the_3d_panel():
    """/tf (foxglove.FrameTransforms, protobuf) at up to 30 Hz with a frame per body, and /scene
    (foxglove.SceneUpdate) with the robot's entities: what Foxglove's 3D panel draws."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    port = free_port()
    s = Service(extra=["--foxglove", str(port)])
    try:
        s.wait_online()

        async def client():
            async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"],
                                          open_timeout=10) as ws:
                channels = {}
                while not {"/tf", "/scene"} <= set(channels):
                    msg = await asyncio.wait_for(ws.recv(), 10)
                    if isinstance(msg, str) and json.loads(msg).get("op") == "advertise":
                        channels.update({ch["topic"]: ch for ch in json.loads(msg)["channels"]})
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": 1, "channelId": channels["/tf"]["id"]}, {"id": 2, "channelId": channels["/scene"]["id"]}]}))
                got = {1: [], 2: []}
                loop = asyncio.get_running_loop()
                t0 = loop.time()
                while loop.time() - t0 < 7.0:  # the scene comes again every 5 s
                    msg = await asyncio.wait_for(ws.recv(), 5)
                    if isinstance(msg, bytes) and msg[0] == 0x01:
                        sub_id, = struct.unpack_from("<I", msg, 1)
                        got[sub_id].append(msg[13:])
                return channels, got

        channels, got = asyncio.run(client())

        def decoder(ch):
            assert ch["encoding"] == "protobuf"
            pool = descriptor_pool.DescriptorPool()
            import base64

            for fd in descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(ch["schema"])).file:
                pool.Add(fd)
            return message_factory.GetMessageClass(pool.FindMessageTypeByName(ch["schemaName"]))

        assert channels["/tf"]["schemaName"] == "foxglove.FrameTransforms"
        tfs = [decoder(channels["/tf"]).FromString(m) for m in got[1]]
        stamps = [t.transforms[0].timestamp.seconds + 1e-9 * t.transforms[0].timestamp.nanos for t in tfs]
        back = [(i, a, b) for i, (a, b) in enumerate(zip(stamps, stamps[1:])) if not b > a]
        assert len(tfs) >= 20 and not back, (len(tfs), back[:5])  # the frames follow the live state
        assert {"torso", "rear_wheel", "front_wheel", "lf_upper", "neck"} <= {t.child_frame_id for t in tfs[-1].transforms}
        scenes = [decoder(channels["/scene"]).FromString(m) for m in got[2]]
        assert scenes and any(e.id == "robot/torso" and e.frame_locked for sc in scenes for e in sc.entities)
    finally:
        assert s.stop() < 5.0


def test_a_time_a_hair_below_a_whole_second_is_stamped_as_that_second_not_one_earlier():
    """Sums of 0.01 s steps land a hair below whole seconds: 1.9999999999 is 2 s 0 ns, not 1 s 0 ns,
    which would run Foxglove's timeline back by a second."""
    from server.foxglove_scene import _stamp

    t = 2.0 - 1e-10
    st = _stamp(t)
    assert (st.sec, st.nsec) == (2, 0)
    st = _stamp(1.25)
    assert (st.sec, st.nsec) == (1, 250_000_000)
    stamps = [_stamp(k * 0.01 + 1e-12 * (k % 3 - 1)) for k in range(1, 400)]
    ns = [s.sec * 1_000_000_000 + s.nsec for s in stamps]
    assert all(b > a for a, b in zip(ns, ns[1:]))
