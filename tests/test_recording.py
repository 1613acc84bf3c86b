"""Record, replay and re-simulate (issue 11): 30 s of a ride recorded to MCAP through the launcher,
read back with the `mcap` reader (schemas, count, first and last states as published), replayed
onto Zenoh by twin-replay without a twin, and its input trace re-simulated field for field."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest
import zenoh
from mcap.reader import make_reader

from server.testing import REPO, Service, free_port
from twin.bus import Topics, zenoh_config
from twin.campaign.trace import InputTrace, replay
from twin.contract import state_schema

RIDE_S = 30.0
SERVICE_ONLY = ("paused", "speed", "rtf", "wall_time")  # added by the service when it publishes


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A service started with --record; a 30 s ride recorded while a Zenoh client keeps every published state."""
    out = tmp_path_factory.mktemp("rec")
    s = Service(extra=["--record", str(out)])
    published: dict = {}
    try:
        s.wait_online()
        session = zenoh.open(zenoh_config(connect=[s.endpoint]))
        sub = session.declare_subscriber(Topics(s.prefix).state, lambda x: published.setdefault(
            json.loads(x.payload.to_bytes())["seq"], x.payload.to_bytes()))
        deadline = time.monotonic() + 10
        while not s.client.get("/api/record").json()["recording"] and time.monotonic() < deadline:
            time.sleep(0.1)
        s.client.post("/api/record/stop", json={})  # the --record file so far; the measured one starts now
        time.sleep(0.5)
        started = s.client.post("/api/record/start", json={}).json()
        t0 = time.monotonic()
        while time.monotonic() - t0 < RIDE_S:  # drive, steer, brake: a ride worth replaying
            k = time.monotonic() - t0
            throttle = 0.5 if k < 12 else (-0.4 if k < 18 else 0.3)
            s.client.post("/api/rider", json={"throttle": throttle, "steer": 0.3 if 6 < k < 10 else 0.0})
            time.sleep(0.05)
        status = s.client.post("/api/record/stop", json={}).json()
        time.sleep(0.3)
        sub.undeclare()
        session.close()
    finally:
        s.stop()
    assert not status["recording"] and status["file"] == started["file"]
    return Path(status["file"]), published, [Path(f) for f in sorted(out.glob("*.mcap"))]


def _read(path: Path) -> dict:
    out: dict = {"schemas": {}, "messages": {}}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            data = json.loads(schema.data) if schema.encoding == "jsonschema" else schema
            out["schemas"][channel.topic] = (schema.name, schema.encoding, data)
            out["messages"].setdefault(channel.topic, []).append(message.data)
    return out


def test_the_recording_has_its_schemas_100_hz_of_state_and_the_states_the_twin_published(recording):
    path, published, files = recording
    assert path.name.startswith("koraidon-") and path.suffix == ".mcap" and len(files) == 2  # --record's and ours
    rec = _read(path)
    name, encoding, schema = rec["schemas"]["koraidon/state"]
    assert (name, encoding) == ("koraidon.State", "jsonschema") and schema == state_schema()
    assert {"koraidon/state", "koraidon/events", "koraidon/accepted", "koraidon/model", "koraidon/config",
            "koraidon/trace"} <= set(rec["messages"])
    states = rec["messages"]["koraidon/state"]
    assert abs(len(states) - 100 * RIDE_S) <= 0.01 * 100 * RIDE_S, len(states)
    first, last = json.loads(states[0]), json.loads(states[-1])
    assert states[0] == published[first["seq"]] and states[-1] == published[last["seq"]]
    sources = {json.loads(m)["source"] for m in rec["messages"]["koraidon/accepted"]}
    assert "rest" in sources
    assert len(rec["messages"]["koraidon/model"]) == 1 and json.loads(rec["messages"]["koraidon/config"][0])["plant"]["seed"] == 0


def _protobuf(schema):
    """The message class of an MCAP protobuf schema (its FileDescriptorSet)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def test_the_recording_carries_the_robots_frames_and_geometry_for_foxgloves_3d_panel(recording):
    """/tf: every body's frame in world at 30 Hz, the torso where the state puts the base; /scene: an
    entity per body, frame-locked to it, with its geoms as primitives (server/foxglove_scene.py)."""
    path, _, _ = recording
    rec = _read(path)
    name, encoding, schema = rec["schemas"]["/tf"]
    assert (name, encoding) == ("foxglove.FrameTransforms", "protobuf")
    tf_class = _protobuf(schema)
    frames = [tf_class.FromString(m) for m in rec["messages"]["/tf"]]
    assert abs(len(frames) - 30 * RIDE_S) <= 0.05 * 30 * RIDE_S, len(frames)
    model = json.loads(rec["messages"]["koraidon/model"][0])
    bodies = {b["name"] for b in model["bodies"][1:]}
    assert {t.child_frame_id for t in frames[-1].transforms} == bodies and {t.parent_frame_id for t in frames[-1].transforms} == {"world"}
    states = {round(json.loads(m)["t"], 3): json.loads(m) for m in rec["messages"]["koraidon/state"]}
    last = frames[-1]
    t = round(last.transforms[0].timestamp.seconds + last.transforms[0].timestamp.nanos * 1e-9, 3)
    torso = next(x for x in last.transforms if x.child_frame_id == "torso")
    assert [torso.translation.x, torso.translation.y, torso.translation.z] == pytest.approx(states[t]["base"]["pos_m"], abs=1e-9)
    assert math.hypot(torso.translation.x, torso.translation.y) > 3.0  # it rode: the frames moved
    scene_name, _, scene_schema = rec["schemas"]["/scene"]
    assert scene_name == "foxglove.SceneUpdate"
    scene = _protobuf(scene_schema).FromString(rec["messages"]["/scene"][0])
    entities = {e.id: e for e in scene.entities}
    assert {"robot/torso", "robot/rear_wheel", "robot/front_wheel", "robot/lf_upper", "robot/head"} <= set(entities)
    assert all(e.frame_locked and e.frame_id == e.id.split("/", 1)[1] for e in entities.values())
    assert len(entities["robot/torso"].cubes) >= 1 and len(entities["robot/rear_wheel"].spheres) >= 1


def test_the_recordings_input_trace_re_simulates_every_field_at_10_sample_times(recording):
    path, _, _ = recording
    rec = _read(path)
    trace = InputTrace.from_json(json.loads(rec["messages"]["koraidon/trace"][-1]))
    recorded = {json.loads(m)["seq"]: json.loads(m) for m in rec["messages"]["koraidon/state"]}
    _, states = replay(trace, every_s=0.01)
    by_seq = {s["seq"]: s for s in states}
    seqs = sorted(recorded)
    samples = [seqs[int(i * (len(seqs) - 1) / 9)] for i in range(10)]
    for seq in samples:
        live = {k: v for k, v in recorded[seq].items() if k not in SERVICE_ONLY}
        again = json.loads(json.dumps(by_seq[seq]))
        assert again == live, f"seq {seq}: " + ", ".join(k for k in live if live[k] != again.get(k))
    assert any(recorded[s]["v_ox_mps"] > 0.5 for s in samples)  # it rode


def test_twin_replay_publishes_the_recording_on_zenoh_without_a_twin(recording):
    path, _, _ = recording
    rec = _read(path)
    recorded = [json.loads(m) for m in rec["messages"]["koraidon/state"]]
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    proc = subprocess.Popen([sys.executable, "-m", "twin.replay", str(path), "--endpoint", endpoint, "--speed", "4",
                             "--start", "5"], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    got: list = []
    try:
        time.sleep(1.0)
        session = zenoh.open(zenoh_config(connect=[endpoint]))
        sub = session.declare_subscriber("koraidon/state", lambda x: got.append(json.loads(x.payload.to_bytes())))
        time.sleep(2.0)
        sub.undeclare()
        session.close()
    finally:
        proc.terminate()
        out = proc.communicate(timeout=10)[0]
    assert len(got) > 50, out
    by_seq = {s["seq"]: s for s in recorded}
    for s in got:
        assert s["replay"] is True
        original = {k: v for k, v in s.items() if k not in ("replay", "wall_time")}
        assert original == {k: v for k, v in by_seq[s["seq"]].items() if k != "wall_time"}
    t_first = recorded[0]["t"]
    assert got[0]["t"] >= t_first + 5.0 - 0.05 and all(math.isfinite(s["roll_rad"]) for s in got)
    rate = len(got) / 2.0
    assert rate > 150, f"{rate:.0f} states/s at --speed 4 (100 Hz recorded)"


def test_twin_replay_plays_on_from_the_moment_the_dashboard_seeks(recording):
    """koraidon/cmd/replay {"seek_t"} (what POST /api/replay/seek sends): the next states are the
    recording's from that moment, as recorded, and the replay goes on from there."""
    path, _, _ = recording
    recorded = [json.loads(m) for m in _read(path)["messages"]["koraidon/state"]]
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    proc = subprocess.Popen([sys.executable, "-m", "twin.replay", str(path), "--endpoint", endpoint, "--start", "20"],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    got: list = []
    try:
        time.sleep(1.0)
        session = zenoh.open(zenoh_config(connect=[endpoint]))
        sub = session.declare_subscriber("koraidon/state", lambda x: got.append(json.loads(x.payload.to_bytes())))
        time.sleep(1.0)
        n_before = len(got)
        seek_t = recorded[0]["t"] + 5.0
        session.put("koraidon/cmd/replay", json.dumps({"seek_t": seek_t}))
        time.sleep(1.5)
        session.put("koraidon/cmd/replay", b"{not json")  # ignored: the replay goes on
        time.sleep(0.5)
        sub.undeclare()
        session.close()
    finally:
        proc.terminate()
        out = proc.communicate(timeout=10)[0]
    assert n_before > 20 and got[n_before - 1]["t"] > seek_t + 14.0, out
    after = got[n_before:]
    jump = next(i for i, s in enumerate(after) if s["t"] < seek_t + 1.0)
    assert abs(after[jump]["t"] - seek_t) < 0.02
    by_seq = {s["seq"]: s for s in recorded}
    for s in after[jump:]:
        assert {k: v for k, v in s.items() if k not in ("replay", "wall_time")} == {
            k: v for k, v in by_seq[s["seq"]].items() if k != "wall_time"}
    assert after[-1]["t"] > seek_t + 1.0  # playing on from there, at 1x


def test_twin_scenario_replay_re_simulates_a_recording_to_its_last_state(recording):
    path, _, _ = recording
    rec = _read(path)
    trace = InputTrace.from_json(json.loads(rec["messages"]["koraidon/trace"][-1]))
    r = subprocess.run([sys.executable, "-m", "twin.scenarios.cli", "replay", str(path), "--fields", "t,seq,roll_rad,v_ox_mps"],
                       cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    final = json.loads(r.stdout)
    assert final["t"] == pytest.approx(trace.duration_s, abs=1e-9) and math.isfinite(final["roll_rad"])


def test_a_recording_cut_off_by_a_crash_keeps_its_messages_up_to_the_last_chunk(recording, tmp_path):
    from mcap.stream_reader import StreamReader
    from mcap.records import Channel, Message

    path, _, _ = recording
    cut = tmp_path / "cut.mcap"
    data = path.read_bytes()
    cut.write_bytes(data[: int(len(data) * 0.6)])  # a crash: no summary, no footer, a torn chunk
    n, encodings = 0, {}
    with open(cut, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Channel):
                    encodings[record.id] = record.message_encoding
                if isinstance(record, Message) and encodings.get(record.channel_id) == "json":
                    json.loads(record.data)  # readable as written (the protobuf /tf and /scene beside)
                    n += 1
        except Exception:
            pass  # the torn end
    assert n > 0.5 * 100 * RIDE_S * 0.6, n  # most of the states before the cut are there


def test_the_dashboard_record_button_shows_the_growing_file_and_stops_it(tmp_path):
    from server.testing import launch_chromium

    s = Service(extra=["--record", str(tmp_path)])
    try:
        s.wait_online()
        with launch_chromium() as browser:
            pg = browser.new_page()
            pg.goto(s.base + "/?view=0")
            pg.wait_for_selector("#online.on", timeout=20000)
            pg.wait_for_function("document.getElementById('record-status').textContent.startsWith('recording koraidon-')", timeout=10000)
            size = lambda: float(pg.inner_text("#record-status").split("·")[1].split()[0])  # noqa: E731
            first = size()
            time.sleep(2.5)
            assert size() > first  # it grows while the twin publishes
            pg.click("#record")
            pg.wait_for_function("document.getElementById('record-status').textContent.startsWith('saved koraidon-')", timeout=10000)
            assert pg.inner_text("#record") == "Record"
            pg.close()
    finally:
        s.stop()
    files = sorted(tmp_path.glob("koraidon-*.mcap"))
    assert len(files) == 1 and len(_read(files[0])["messages"]["koraidon/state"]) > 200
