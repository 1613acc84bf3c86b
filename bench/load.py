"""The twin at real time with the 3D view attached (and a browser on it), 10 WebSocket clients at
30 Hz and 50 REST requests/s: real-time factor, publish rate, drops, server p99, peak RSS."""

from __future__ import annotations

import asyncio
import json
import threading
import time

import httpx
import psutil
import websockets
import zenoh

from bench.common import percentiles, write
from server.testing import Service
from twin.bus import Topics, zenoh_config

WS_CLIENTS = 10
WS_RATE_HZ = 30
REST_RATE_HZ = 50


async def _ws_client(url: str, seconds: float, out: dict) -> None:
    n, gaps, last = 0, 0, None
    async with websockets.connect(url, max_size=2**22) as ws:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
            n += 1
            if last is not None and msg["seq"] - last > 10:  # > 100 ms of states skipped at 30 Hz
                gaps += 1
            last = msg["seq"]
    out.setdefault("received", []).append(n)
    out.setdefault("late", []).append(gaps)


async def _rest_load(base: str, seconds: float, lat: list, errors: list) -> None:
    async with httpx.AsyncClient(base_url=base, timeout=5.0) as client:
        end = time.monotonic() + seconds
        k = 0
        next_at = time.perf_counter()
        while time.monotonic() < end:
            t0 = time.perf_counter()
            path = ("/api/state", "/api/health", "/api/rider")[k % 3]
            try:
                r = await (client.post(path, json={}) if path == "/api/rider" else client.get(path))
                if r.status_code != 200:
                    errors.append(r.status_code)
            except httpx.HTTPError as exc:
                errors.append(str(exc))
            lat.append(time.perf_counter() - t0)
            k += 1
            next_at += 1.0 / REST_RATE_HZ  # deadline pacing: 50 requests/s whatever each took
            await asyncio.sleep(max(0.0, next_at - time.perf_counter()))


def _browser_on_viewer(url: str, stop: threading.Event, started: threading.Event) -> None:
    from server.testing import launch_chromium

    with launch_chromium() as browser:
        page = browser.new_page()
        page.goto(url)
        started.set()
        while not stop.wait(0.5):
            pass


def run(short: bool = False, browser: bool = True) -> dict:
    seconds = 8.0 if short else 60.0
    service = Service(viewer=True)
    try:
        service.wait_online()
        url = service.viewer_url()
        stop, started = threading.Event(), threading.Event()
        if browser and url:
            threading.Thread(target=_browser_on_viewer, args=(url, stop, started), daemon=True).start()
            started.wait(60)
            time.sleep(2.0)
        topics = Topics(service.prefix)
        session = zenoh.open(zenoh_config(connect=[service.endpoint]))
        states = []
        sub = session.declare_subscriber(topics.state, lambda s: states.append((time.perf_counter(), json.loads(s.payload.to_bytes()))))
        procs = {"twin": service.child(" -m twin"), "api": service.child("server.api"), "viewer": service.child("web_panels.viewer")}
        peak = {k: 0 for k in procs}
        sampling = threading.Event()

        def sample_rss():
            while not sampling.wait(0.5):
                for k, p in procs.items():
                    try:
                        peak[k] = max(peak[k], p.memory_info().rss)
                    except psutil.NoSuchProcess:
                        pass

        threading.Thread(target=sample_rss, daemon=True).start()
        ws_out: dict = {}
        rest_lat, rest_err = [], []

        async def load():
            url_ws = f"ws://127.0.0.1:{service.port}/ws/state?rate_hz={WS_RATE_HZ}"
            await asyncio.gather(*[_ws_client(url_ws, seconds, ws_out) for _ in range(WS_CLIENTS)],
                                 _rest_load(service.base, seconds, rest_lat, rest_err))

        t0 = time.perf_counter()
        asyncio.run(load())
        wall = time.perf_counter() - t0
        sampling.set()
        window = [s for t, s in states if t0 <= t <= t0 + wall]
        sim_advance = window[-1]["t"] - window[0]["t"] if len(window) > 1 else 0.0
        seqs = [s["seq"] for s in window]
        missing = sum(max(0, b - a - 1) for a, b in zip(seqs, seqs[1:]))
        info = [json.loads(r.ok.payload.to_bytes()) for r in session.get(topics.viewer_info, timeout=2.0) if r.ok]
        sub.undeclare()
        session.close()
        stop.set()
    finally:
        service.stop()
    res = {
        "seconds": seconds,
        "browser_on_viewer": bool(browser and url),
        "real_time_factor": sim_advance / wall if wall > 0 else 0.0,
        "state_publish_rate_hz": len(window) / wall,
        "states_missing_at_zenoh_client": missing,
        "ws_clients": WS_CLIENTS,
        "ws_rate_hz": WS_RATE_HZ,
        "ws_messages_per_client_per_s": [n / seconds for n in ws_out.get("received", [])],
        "ws_late_gaps": ws_out.get("late", []),
        "rest_requests": len(rest_lat),
        "rest_errors": len(rest_err),
        "rest_latency": percentiles(rest_lat),
        "viewer_fps": info[0]["fps"] if info else None,
        "peak_rss_mb": {k: v / 2**20 for k, v in peak.items()},
        "targets": {"real_time_factor_min": 0.99, "state_publish_rate_hz_min": 100.0, "viewer_fps_min": 30.0},
    }
    write("load", res)
    return res


if __name__ == "__main__":
    run()
