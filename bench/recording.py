"""Recording (issue 11): the twin's real-time factor with the API recording to MCAP at 100 Hz
against the same ride without, measured in one run, and the file size per minute of riding."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from bench.common import write
from server.testing import Service


def _ride(service: Service, seconds: float) -> float:
    """Ride (throttle, a turn, a brake) for `seconds`; the twin's real-time factor over it."""
    s0, w0 = service.state()["t"], time.monotonic()
    while time.monotonic() - w0 < seconds:
        k = time.monotonic() - w0
        service.client.post("/api/rider", json={"throttle": 0.5 if k % 20 < 14 else -0.4, "steer": 0.3 if k % 20 < 4 else 0.0})
        time.sleep(0.05)
    return (service.state()["t"] - s0) / (time.monotonic() - w0)


def run(short: bool = False) -> dict:
    seconds = 8.0 if short else 60.0
    with tempfile.TemporaryDirectory() as out:
        s = Service(extra=["--record-dir", out])
        try:
            s.wait_online()
            time.sleep(1.0)
            rtf_plain = _ride(s, seconds)
            s.client.post("/api/sim/reset", json={})
            time.sleep(1.0)
            s.client.post("/api/record/start", json={})
            rtf_rec = _ride(s, seconds)
            status = s.client.post("/api/record/stop", json={}).json()
        finally:
            s.stop()
        size = Path(status["file"]).stat().st_size
    result = {
        "seconds_each": seconds, "rtf_without_recording": rtf_plain, "rtf_recording": rtf_rec,
        "rtf_ratio_recording_over_not": rtf_rec / rtf_plain, "messages": status["messages"],
        "file_bytes": size, "mib_per_10_min": size / seconds * 600 / 2**20,
    }
    write("recording", result)
    return result
