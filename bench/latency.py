"""Command-to-effect latency over the live service on loopback (Zenoh and REST)."""

from __future__ import annotations

import json
import threading
import time

import zenoh

from bench.common import percentiles, write
from server.testing import Service
from twin.bus import Topics, zenoh_config


class StateWatch:
    """Wall time at which each lean command value was first seen in a published state."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.value = None
        self.seen_at = None
        self.count = 0

    def on_state(self, sample) -> None:
        s = json.loads(sample.payload.to_bytes())
        with self.cond:
            self.count += 1
            if self.value is not None and self.seen_at is None and abs(s["rider"]["lean_cmd_rad"] - self.value) < 1e-12:
                self.seen_at = time.perf_counter()
                self.cond.notify_all()

    def expect(self, value: float) -> None:
        with self.cond:
            self.value, self.seen_at = value, None

    def wait(self, timeout_s: float = 1.0) -> float | None:
        with self.cond:
            self.cond.wait_for(lambda: self.seen_at is not None, timeout_s)
            return self.seen_at


def run(short: bool = False) -> dict:
    n = 60 if short else 500
    service = Service()
    try:
        service.wait_online()
        topics = Topics(service.prefix)
        session = zenoh.open(zenoh_config(connect=[service.endpoint]))
        watch = StateWatch()
        sub = session.declare_subscriber(topics.state, watch.on_state)
        time.sleep(1.0)
        results = {}
        for via in ("zenoh", "rest"):
            lat, lost = [], 0
            for i in range(n):
                value = round(0.001 * (1 + i % 200), 6) * (1 if i % 2 else -1)
                watch.expect(value)
                t0 = time.perf_counter()
                if via == "zenoh":
                    session.put(topics.cmd_rider, json.dumps({"lean_rad": value, "throttle": 0.0, "steer": 0.0}))
                else:
                    service.client.post("/api/rider", json={"lean_rad": value})
                seen = watch.wait(1.0)
                if seen is None:
                    lost += 1
                else:
                    lat.append(seen - t0)
                time.sleep(0.013)  # not in phase with the 100 Hz publisher
            results[via] = {**percentiles(lat), "lost": lost}
        t0, c0 = time.perf_counter(), watch.count
        time.sleep(2.0)
        rate = (watch.count - c0) / (time.perf_counter() - t0)
        sub.undeclare()
        session.close()
    finally:
        service.stop()
    res = {"commands_per_path": n, "zenoh_cmd_to_state": results["zenoh"], "rest_cmd_to_state": results["rest"],
           "state_rate_hz": rate, "targets": {"p99_ms_max": 20.0, "state_rate_hz_min": 100.0}}
    write("latency", res)
    return res


if __name__ == "__main__":
    run()
