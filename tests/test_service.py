"""The service end to end: real launcher, twin process, uvicorn server and Zenoh sessions on loopback."""

from __future__ import annotations

import asyncio
import json
import math
import subprocess
import sys
import time

import httpx
import pytest
import websockets
import websockets.exceptions
import zenoh

from server.testing import REPO, Service, events_since, free_port, last_event_seq, running_service, wait_for
from twin.bus import Topics, zenoh_config
from twin.contract import STATE_SCHEMA_VERSION


@pytest.fixture(scope="module", params=["inprocess", "process"])
def service(request):
    """Every test on the module's service runs against both plants: in the twin's process, and in its
    own behind the robot-level messages (--plant process, docs/ROBOT_INTERFACE.md)."""
    with running_service([] if request.param == "inprocess" else ["--plant", request.param]) as s:
        yield s


_wait = wait_for  # server/testing.py


def test_health_reports_online_with_a_fresh_state(service):
    h = service.client.get("/api/health").json()
    assert h["twin"] == "online" and 0 <= h["state_age_s"] < 1.0
    s = service.state()
    assert s["schema"] == STATE_SCHEMA_VERSION and s["mode"] == "standstill"
    assert service.client.get("/docs").status_code == 200
    assert "/api/rider" in service.client.get("/openapi.json").json()["paths"]


def test_rest_drives_the_robot_then_stops_it(service):
    service.client.post("/api/sim/reset", json={})
    _wait(lambda: service.state()["t"] < 1.0, 3.0)
    service.stream("/api/rider", {"throttle": 0.6}, seconds=3.5)
    s = service.state()
    assert s["mode"] == "locomotion", s["mode"]
    assert s["v_ox_mps"] > 0.8
    v_running = s["v_ox_mps"]
    service.stream("/api/rider", {"throttle": -0.8}, seconds=2.0)
    assert service.state()["v_ox_mps"] < v_running - 0.5
    ok = _wait(lambda: service.state()["mode"] == "standstill", 8.0)
    assert ok, service.state()["mode"]


def test_push_at_standstill_makes_the_roll_react(service):
    service.client.post("/api/sim/reset", json={})
    _wait(lambda: service.state()["t"] < 1.0, 3.0)
    time.sleep(0.5)
    r = service.client.post("/api/sim/push", json={"force_n": [0, 600, 0], "duration_s": 0.2})
    assert r.status_code == 200, r.text
    peak = 0.0
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        peak = max(peak, abs(service.state()["roll_rad"]))
        time.sleep(0.01)
    assert peak > 1e-3
    assert service.state()["outrigger_events"] == 0


def test_websocket_streams_the_state_at_the_requested_rate(service):
    async def collect(rate_hz, seconds):
        url = f"ws://127.0.0.1:{service.port}/ws/state?rate_hz={rate_hz}"
        n, seqs = 0, []
        async with websockets.connect(url) as ws:
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                msg = json.loads(await asyncio.wait_for(ws.recv(), timeout=2))
                seqs.append(msg["seq"])
                n += 1
        return n, seqs

    n30, seqs = asyncio.run(collect(30, 2.0))
    assert 40 <= n30 <= 66, n30  # ~30 Hz
    assert seqs == sorted(seqs)
    n10, _ = asyncio.run(collect(10, 2.0))
    assert 14 <= n10 <= 24, n10

    async def bad_rate():
        async with websockets.connect(f"ws://127.0.0.1:{service.port}/ws/state?rate_hz=5000") as ws:
            await ws.recv()

    with pytest.raises(websockets.exceptions.ConnectionClosed) as info:
        asyncio.run(bad_rate())
    assert info.value.rcvd.code == 1008


def test_a_zenoh_client_commands_the_twin_and_reads_its_state(service):
    topics = Topics(service.prefix)
    session = zenoh.open(zenoh_config(connect=[service.endpoint]))
    states = []
    sub = session.declare_subscriber(topics.state, lambda s: states.append(json.loads(s.payload.to_bytes())))
    try:
        assert _wait(lambda: len(states) > 5, 5.0)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.0:
            session.put(topics.cmd_rider, json.dumps({"schema": 1, "lean_rad": 0.1, "throttle": 0.0, "steer": 0.0}))
            time.sleep(0.05)
        assert _wait(lambda: states[-1]["rider"]["lean_cmd_rad"] == pytest.approx(0.1), 1.0)
        assert states[-1]["rider"]["lean_rad"] > 0.05  # the rider's body followed
        n0 = len(states)
        time.sleep(1.0)
        assert 80 <= len(states) - n0 <= 120  # published at 100 Hz
        replies = list(session.get(topics.model, timeout=3.0))
        model = json.loads(replies[0].ok.payload.to_bytes())
        assert {g["name"] for g in model["geoms"]} >= {"front_tyre", "rear_tyre", "outrigger_left", "head"}
    finally:
        sub.undeclare()
        session.close()
        service.client.post("/api/rider", json={})


REST_BAD = [
    ("/api/rider", {"throttle": 2}), ("/api/rider", {"throttle": "full"}), ("/api/rider", {"lean_rad": 1.0}),
    ("/api/rider", {"steer": None}), ("/api/rider", {"throttle": True}), ("/api/rider", {"brake": 1}),
    ("/api/rider", [1, 2]), ("/api/rider", "null"), ("/api/remote", {"p1yd_m": 3.0}),
    ("/api/remote", {"enabled": "yes"}), ("/api/sim/push", {"force_n": [0, 1e7, 0]}),
    ("/api/sim/push", {"force_n": [0, 1]}), ("/api/sim/push", {"duration_s": 100}),
    ("/api/sim/push", {"force_n": [2500, 0, 0]}), ("/api/sim/push", {"force_n": "left"}),
    ("/api/sim/reset", {"rider": "maybe"}), ("/api/sim/support", {"enabled": 3}),
    ("/api/rider", {"schema": 7}),
]


def test_bad_rest_commands_get_422_with_a_message_and_change_nothing(service):
    before = service.state()
    for path, body in REST_BAD:
        r = service.client.post(path, content=body if isinstance(body, str) else json.dumps(body),
                                headers={"content-type": "application/json"})
        assert r.status_code == 422, (path, body, r.status_code, r.text)
        assert isinstance(r.json()["detail"], str) and r.json()["detail"]
    r = service.client.post("/api/rider", content=b"{not json", headers={"content-type": "application/json"})
    assert r.status_code == 422
    # Still advancing: the state moves on within a second (the 19 requests can all fit between two
    # publications when the machine is busy, and a single read then sees the same t).
    after = _wait(lambda: (s := service.state())["t"] > before["t"] and s, 1.0)
    assert after, "the simulation stopped after the bad commands"
    assert after["rider"]["throttle"] == 0.0


ZENOH_BAD = [
    ("cmd/rider", b"{not json"), ("cmd/rider", b"[]"), ("cmd/rider", b'"text"'), ("cmd/rider", b'{"throttle": 5}'),
    ("cmd/rider", b'{"throttle": NaN}'), ("cmd/rider", b'{"lean_rad": "left"}'), ("cmd/rider", b'{"x": 1}'),
    ("cmd/rider", b'{"schema": 9}'), ("cmd/remote", b'{"p1yd_m": 1}'), ("cmd/remote", b'{"enabled": 1}'),
    ("cmd/remote", b'{"enabled": true}'), ("cmd/sim", b'{"action": "explode"}'), ("cmd/sim", b"{}"),
    ("cmd/sim", b'{"action": "push", "force_n": [0, 99999, 0]}'), ("cmd/sim", b'{"action": "push", "duration_s": -1}'),
    ("cmd/sim", b'{"action": "reset", "rider": "no"}'), ("cmd/sim", b'{"action": "push", "force_n": [1, 2]}'),
    ("cmd/rider", b"\xff\xfe\x00"), ("cmd/rider", b'{"throttle": 1e999}'), ("cmd/rider", b"{" + b" " * 5000 + b"}"),
    ("cmd/unknown", b"{}"),
]


def test_bad_zenoh_commands_are_rejected_with_events_and_the_sim_keeps_running(service):
    topics = Topics(service.prefix)
    session = zenoh.open(zenoh_config(connect=[service.endpoint]))
    events = []
    sub = session.declare_subscriber(topics.events, lambda s: events.append(json.loads(s.payload.to_bytes())))
    try:
        time.sleep(0.5)
        t_before = service.state()["t"]
        for suffix, raw in ZENOH_BAD:
            session.put(f"{service.prefix}/{suffix}", raw)
            time.sleep(0.02)
        _wait(lambda: sum(e["type"] == "rejected" for e in events) >= len(ZENOH_BAD), 3.0)
        rejected = [e for e in events if e["type"] == "rejected"]
        assert len(rejected) == len(ZENOH_BAD), [e.get("reason") for e in rejected]
        assert all(e["reason"] for e in rejected)
        assert any("exceeds" in e["reason"] for e in rejected)
        assert any("malformed JSON" in e["reason"] for e in rejected)
        s = service.state()
        assert s["t"] > t_before and all(math.isfinite(s[k]) for k in ("roll_rad", "v_ox_mps"))
        assert s["rider"]["throttle"] == 0.0
    finally:
        sub.undeclare()
        session.close()


def test_watchdog_brakes_when_the_throttle_stream_stops(service):
    service.client.post("/api/sim/reset", json={})
    _wait(lambda: service.state()["t"] < 1.0, 3.0)
    seq = last_event_seq(service)
    service.stream("/api/rider", {"throttle": 0.6}, seconds=3.0)
    assert service.state()["v_ox_mps"] > 0.7
    time.sleep(1.0)  # the page "died"
    dog = [e for e in events_since(service, seq) if e["type"] == "watchdog"]
    assert dog and dog[0]["source"] == "rider"
    assert service.state()["rider"]["throttle"] <= 0.0  # braking, never driving
    assert _wait(lambda: service.state()["mode"] == "standstill", 15.0)
    assert service.state()["rider"]["throttle"] == 0.0
    assert service.state()["outrigger_events"] == 0


def _state_while_rebuilt(service) -> dict | None:
    """The state, or None while /api/state says 503: a reset that adds or takes off the rider builds
    a new plant (in the process backend a new plant process), and the twin is offline until it
    publishes again (a run beside a CPU-heavy job saw more than the 1 s that /api/health allows)."""
    r = service.client.get("/api/state")
    if r.status_code == 503:
        return None
    r.raise_for_status()
    return r.json()


def test_the_remote_watchdog_returns_the_riderless_robot_to_neutral_when_the_stream_stops(service):
    service.client.post("/api/sim/reset", json={"rider": False})
    assert _wait(lambda: (s := _state_while_rebuilt(service)) is not None and not s["rider"]["present"] and s["t"] < 1.0, 10.0)
    seq = last_event_seq(service)
    service.stream("/api/remote", {"p1yd_m": 0.0, "throttle": 0.6, "steer": 0.2, "enabled": True}, seconds=4.0)
    assert service.state()["v_ox_mps"] > 0.5 and service.state()["remote"]["throttle"] == 0.6
    time.sleep(1.0)  # the remote "went out of range"
    dog = [e for e in events_since(service, seq) if e["type"] == "watchdog"]
    assert dog and dog[0]["source"] == "remote"
    s = service.state()
    assert s["remote"]["throttle"] == 0.0 and s["remote"]["steer"] == 0.0 and s["remote"]["p1yd_m"] == 0.0
    assert _wait(lambda: service.state()["v_ox_mps"] < 0.2, 15.0)
    assert service.state()["outrigger_events"] == 0
    service.client.post("/api/sim/reset", json={"rider": True})
    assert _wait(lambda: (s := _state_while_rebuilt(service)) is not None and s["rider"]["present"], 10.0)


def test_killing_the_api_leaves_the_twin_running_and_the_launcher_restores_it(service):
    topics = Topics(service.prefix)
    session = zenoh.open(zenoh_config(connect=[service.endpoint]))
    states = []
    sub = session.declare_subscriber(topics.state, lambda s: states.append(1))
    try:
        api = service.child("server.api")
        api.kill()
        time.sleep(0.3)
        n0 = len(states)
        time.sleep(0.5)
        assert len(states) - n0 > 30  # the twin kept publishing
        assert _wait(lambda: _health(service) == "online", 20.0), service.logs()
        assert "child_restarted" in service.logs()
    finally:
        sub.undeclare()
        session.close()


def _health(service):
    try:
        return service.client.get("/api/health", timeout=1.0).json()["twin"]
    except httpx.HTTPError:
        return None


def test_killing_the_twin_shows_offline_within_1s_and_it_recovers(service):
    twin = service.child(" -m twin")
    twin.kill()
    t0 = time.monotonic()
    assert _wait(lambda: _health(service) == "offline", 1.5, 0.02)
    assert time.monotonic() - t0 <= 1.0 + 0.1
    r = service.client.post("/api/rider", json={"throttle": 0.1})
    assert r.status_code == 503 and "offline" in r.json()["detail"]
    assert _wait(lambda: _health(service) == "online", 30.0), service.logs()


def test_a_sigstopped_twin_is_offline_within_1s_and_replaced_within_5s(service):
    """A hung twin keeps its liveliness token; the launcher goes by the state stream's silence."""
    import signal

    hung = service.child(" -m twin")
    seq0 = last_event_seq(service)
    hung.send_signal(signal.SIGSTOP)
    t0 = time.monotonic()
    assert _wait(lambda: _health(service) == "offline", 1.5, 0.02)
    assert time.monotonic() - t0 <= 1.0 + 0.1
    assert _wait(lambda: not hung.is_running() or hung.status() == "zombie", 5.0, 0.05), "the hung twin is still there"
    assert time.monotonic() - t0 <= 5.0
    def new_twin():
        try:
            return service.child(" -m twin").pid != hung.pid
        except AssertionError:  # between the kill and the restart (0.5 s backoff)
            return False

    assert _wait(new_twin, 5.0), service.logs()
    assert _wait(lambda: _health(service) == "online", 30.0), service.logs()
    kinds = [e["type"] for e in events_since(service, seq0)]
    assert "child_hung" in kinds or "child_hung" in service.logs()


def test_the_launchers_children_die_with_it_even_when_it_is_sigkilled():
    import psutil

    s = Service()
    try:
        s.wait_online()
        kids = s.children()
        assert len(kids) >= 2
        s.proc.kill()  # SIGKILL: no handler runs
        s.proc.wait(timeout=5)
        gone, alive = psutil.wait_procs(kids, timeout=5)
        assert not alive, [p.cmdline() for p in alive]
    finally:
        s.stop()


def test_a_non_loopback_bind_needs_a_token():
    out = subprocess.run([sys.executable, "-m", "server.api", "--host", "0.0.0.0", "--port", str(free_port())],
                         cwd=REPO, capture_output=True, text=True, timeout=30, env={"PATH": "/usr/bin:/bin"})
    assert out.returncode != 0 and "token" in (out.stderr + out.stdout)
    out = subprocess.run([sys.executable, "-m", "server", "--host", "0.0.0.0", "--no-viewer"],
                         cwd=REPO, capture_output=True, text=True, timeout=30, env={"PATH": "/usr/bin:/bin"})
    assert out.returncode != 0 and "token" in (out.stderr + out.stdout)


def test_with_a_token_every_command_endpoint_and_the_websocket_check_it():
    s = Service(extra=["--token", "s3cret"])  # the flag (tests/test_token.py: the environment)
    s.client.headers["authorization"] = "Bearer s3cret"
    try:
        s.wait_online()
        with httpx.Client(base_url=s.base, timeout=5.0, headers={"content-type": "application/json"}) as bare:
            for path in ("/api/rider", "/api/remote", "/api/sim/reset", "/api/sim/pause", "/api/sim/resume", "/api/sim/push", "/api/sim/support"):
                body = {} if path != "/api/sim/support" else {"enabled": False}
                assert bare.post(path, json=body).status_code == 401, path
        ok = s.client.post("/api/rider", json={})
        assert ok.status_code == 200

        async def ws(url):
            async with websockets.connect(url) as w:
                return json.loads(await asyncio.wait_for(w.recv(), 3))

        with pytest.raises(websockets.exceptions.ConnectionClosed):
            asyncio.run(ws(f"ws://127.0.0.1:{s.port}/ws/state"))
        assert asyncio.run(ws(f"ws://127.0.0.1:{s.port}/ws/state?token=s3cret"))["schema"] == STATE_SCHEMA_VERSION
    finally:
        assert s.stop() < 5.0
