"""Floods (issue 14, item 4): the twin's real-time factor while 1000 commands/s arrive on Zenoh
(valid rider commands with one bad one in ten), measured against the same service at rest in one
run, and a REST client sending as fast as it can (how much the per-client limit answers 429)."""

from __future__ import annotations

import threading
import time

import httpx
import zenoh

from bench.common import write
from server.testing import Service
from twin.bus import Topics, zenoh_config

FLOOD_HZ = 1000.0
REST_FLOOD_S = 10.0  # the limit (server/guard.py, 200/s with a burst of 200) allows 2,200 requests in it


def _rtf_over(service: Service, seconds: float) -> dict:
    """Simulated seconds per wall second from the state's clock, and the states received."""
    s0, w0 = service.state()["t"], time.monotonic()
    time.sleep(seconds)
    s1, w1 = service.state()["t"], time.monotonic()
    return {"rtf": (s1 - s0) / (w1 - w0), "sim_s": s1 - s0}


def _zenoh_flood(endpoint: str, prefix: str, seconds: float, sent: list) -> None:
    session = zenoh.open(zenoh_config(connect=[endpoint]))
    pub = session.declare_publisher(Topics(prefix).cmd_rider)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if n % 10 == 9:
            pub.put(b'{"throttle": NaN}')
        else:
            pub.put(b'{"throttle": 0.%d, "steer": 0.0}' % (n % 4))
        n += 1
        time.sleep(max(0.0, t0 + n / FLOOD_HZ - time.perf_counter()))
    pub.put(b'{"throttle": 0.0}')
    sent.append(n)
    pub.undeclare()
    session.close()


def run(short: bool = False) -> dict:
    seconds = 3.0 if short else 10.0
    s = Service()
    try:
        s.wait_online()
        time.sleep(1.0)
        rest = _rtf_over(s, seconds)
        sent: list = []
        t = threading.Thread(target=_zenoh_flood, args=(s.endpoint, s.prefix, seconds + 1.0, sent))
        t.start()
        time.sleep(0.5)
        flooded = _rtf_over(s, seconds)
        t.join()
        events = s.client.get("/api/events", params={"limit": 500}).json()
        rejected_events = sum(e["type"] == "rejected" for e in events)
        # One REST client as fast as it can go, for REST_FLOOD_S even when short: the limit's
        # burst is a second's worth, so in 3 s the client had to go past 267 requests/s to meet
        # the limit at all (a fresh clone's run sent 793 in 3 s against the 800 allowed).
        codes: dict = {}
        with httpx.Client(base_url=s.base, timeout=5.0) as c:
            t0 = time.monotonic()
            while time.monotonic() - t0 < REST_FLOOD_S:
                code = c.get("/api/limits").status_code
                codes[code] = codes.get(code, 0) + 1
            rest_wall = time.monotonic() - t0
        after = s.state()  # another connection: its own budget
        result = {
            "zenoh_commands_sent": sent[0], "zenoh_rate_hz": sent[0] / (seconds + 1.0),
            "rtf_at_rest": rest["rtf"], "rtf_under_flood": flooded["rtf"],
            "rtf_ratio_flood_over_rest": flooded["rtf"] / rest["rtf"],
            "rejected_events_in_last_500": rejected_events,
            "rest_requests": sum(codes.values()), "rest_rate_hz": sum(codes.values()) / rest_wall,
            "rest_status_counts": {str(k): v for k, v in sorted(codes.items())},
            "throttle_after_flood": after["rider"]["throttle"],
        }
    finally:
        s.stop()
    write("flood", result)
    return result
