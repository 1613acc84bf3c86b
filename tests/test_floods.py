"""Floods (issue 14, item 4): the twin keeps only the latest command per channel and tick, REST and
WebSocket answer 429 past a per-client rate, rejections are published and logged at a bounded
rate, and the simulation keeps real time through it (the figures: bench/flood.py)."""

from __future__ import annotations

import asyncio
import json
import socket
import time

import httpx
import websockets
from websockets.exceptions import InvalidStatus

from server.guard import RATE_PER_S, WS_HANDSHAKES_PER_S, ClientBuckets
from twin.bus import Topics
from twin.service import REJECTION_EVENTS_PER_S, RateBudget


def test_a_rate_budget_allows_its_rate_and_counts_what_it_refused():
    b = RateBudget(10.0)
    allowed = [b.take(0.0) for _ in range(15)]
    assert allowed[:10] == [0] * 10 and allowed[10:] == [None] * 5
    assert b.take(0.1) == 5  # one token back after 0.1 s, and the five refused before it


def test_client_buckets_are_per_connection_and_refill():
    c = ClientBuckets(5.0)
    assert all(c.take(("127.0.0.1", 1), 0.0) for _ in range(5)) and not c.take(("127.0.0.1", 1), 0.0)
    assert c.take(("127.0.0.1", 2), 0.0)  # another connection has its own budget
    assert c.take(("127.0.0.1", 1), 0.2)


def _pipelined(sock, host: str, n: int) -> list[tuple[int, dict, bytes]]:
    """Send n GETs of /api/limits at once on one connection (HTTP/1.1 pipelining) and read the n
    answers. At once, so the client's rate is past the limit however slowly the host answers: one
    request after another from Python, each waiting for its answer, may stay under 200 per second."""
    sock.sendall(f"GET /api/limits HTTP/1.1\r\nHost: {host}\r\n\r\n".encode() * n)
    buf, answers = b"", []
    while len(answers) < n:
        while b"\r\n\r\n" not in buf:
            chunk = sock.recv(65536)
            assert chunk, f"connection closed after {len(answers)} of {n} answers"
            buf += chunk
        head, buf = buf.split(b"\r\n\r\n", 1)
        status_line, *lines = head.decode("latin-1").split("\r\n")
        headers = {k.strip().lower(): v.strip() for k, v in (ln.split(":", 1) for ln in lines)}
        length = int(headers.get("content-length", "0"))
        while len(buf) < length:
            chunk = sock.recv(65536)
            assert chunk, "connection closed inside a body"
            buf += chunk
        answers.append((int(status_line.split()[1]), headers, buf[:length]))
        buf = buf[length:]
    return answers


def test_rest_answers_429_with_retry_after_past_the_per_client_rate_and_recovers(service):
    host = service.base.removeprefix("http://")
    addr, port = host.rsplit(":", 1)
    with socket.create_connection((addr, int(port)), timeout=10.0) as sock:
        answers = _pipelined(sock, host, int(RATE_PER_S * 2))
        statuses = [a[0] for a in answers]
        assert statuses[0] == 200 and 429 in statuses, "never limited"
        _, headers, body = answers[statuses.index(429)]
        assert headers.get("retry-after") == "1" and "too many requests" in json.loads(body)["detail"]
        assert service.state()["t"] > 0  # another connection is served meanwhile
        time.sleep(1.1)
        assert _pipelined(sock, host, 1)[0][0] == 200


def test_websocket_handshakes_past_the_rate_get_429_and_its_messages_are_limited(service):
    url = service.base.replace("http://", "ws://") + "/ws/state"

    async def burst(n):
        statuses = []
        for _ in range(n):
            try:
                async with websockets.connect(url, open_timeout=5):
                    statuses.append(101)
            except InvalidStatus as e:
                statuses.append(e.response.status_code)
        return statuses

    statuses = asyncio.run(burst(int(WS_HANDSHAKES_PER_S) * 2))
    assert statuses[0] == 101 and 429 in statuses
    time.sleep(1.5)

    async def chatty():
        async with websockets.connect(url + "?rate_hz=5", open_timeout=5) as ws:
            for _ in range(30):
                await ws.send(json.dumps({"rate_hz": 5}))
            deadline = time.monotonic() + 3
            while time.monotonic() < deadline:
                msg = json.loads(await asyncio.wait_for(ws.recv(), 3))
                if "error" in msg:
                    return msg["error"]
        return None

    assert "messages per second" in (asyncio.run(chatty()) or "")


def test_a_zenoh_flood_at_1000_per_second_keeps_real_time_and_the_latest_command_wins(service, zenoh_client):
    session, _ = zenoh_client
    pub = session.declare_publisher(Topics(service.prefix).cmd_rider)
    s0, w0 = service.state()["t"], time.monotonic()
    t0 = time.perf_counter()
    for n in range(2000):
        pub.put(b'{"throttle": 0.%d}' % (n % 3))
        time.sleep(max(0.0, t0 + (n + 1) / 1000.0 - time.perf_counter()))
    pub.put(b'{"throttle": 0.25}')
    time.sleep(0.2)
    s = service.state()
    rtf = (s["t"] - s0) / (time.monotonic() - w0)
    assert s["rider"]["throttle"] == 0.25  # the last one sent is the one applied
    assert rtf > 0.9, f"real-time factor {rtf:.2f} during the flood"
    pub.put(b'{"throttle": 0.0}')
    pub.undeclare()
    service.client.post("/api/sim/reset", json={})


def test_a_flood_of_bad_zenoh_commands_is_rejected_at_a_bounded_event_rate(service, zenoh_client):
    session, events = zenoh_client
    n0 = len(events)
    # Bad commands on three keys, 1000 per second for 2 s: each tick keeps one per key.
    t0 = time.perf_counter()
    for n in range(2000):
        session.put(f"{service.prefix}/cmd/{('rider', 'remote', 'sim')[n % 3]}", b'{"throttle": NaN}')
        time.sleep(max(0.0, t0 + (n + 1) / 1000.0 - time.perf_counter()))
    time.sleep(0.5)
    rejected = [e for e in events[n0:] if e["type"] == "rejected"]
    wall = time.perf_counter() - t0
    assert rejected, "no rejection at all"
    assert len(rejected) <= REJECTION_EVENTS_PER_S * (wall + 1.0), f"{len(rejected)} rejection events in {wall:.1f} s"
    assert any(e.get("suppressed_before", 0) > 0 for e in rejected)  # what was left out is counted
    assert service.state()["rider"]["throttle"] == 0.0
