"""`koraidon-smoke`: headless smoke tests against any running twin service.

    koraidon-smoke [--url http://127.0.0.1:8000] [--token T] [--junit FILE]
    koraidon-smoke --start [--junit FILE]     # start a service on free ports, check it, stop it (make smoke)

One line per check with its figure; exit 1 if any check fails; JUnit XML for CI systems.
It drives the robot (a short ride, a brake, the watchdog, a pause): run it against a
service nobody is riding. The token may also come from $KORAIDON_TOKEN.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from urllib.parse import urlsplit

import httpx
import websockets

WS_RATE_HZ = 20.0
STREAM_HZ = 20.0


class CheckFailed(Exception):
    pass


@dataclass
class Result:
    name: str
    ok: bool
    figure: str
    seconds: float


class Smoke:
    def __init__(self, url: str, token: str | None, timeout_s: float = 5.0) -> None:
        self.url = url.rstrip("/")
        self.token = token
        headers = {"content-type": "application/json"}
        if token:
            headers["authorization"] = f"Bearer {token}"
        self.http = httpx.Client(base_url=self.url, timeout=timeout_s, headers=headers)
        self.results: list[Result] = []

    # -- plumbing ----------------------------------------------------------------------
    def get(self, path: str, **kw) -> dict:
        r = self.http.get(path, **kw)
        if r.status_code != 200:
            raise CheckFailed(f"GET {path} answered {r.status_code}: {r.text[:200]}")
        return r.json()

    def post(self, path: str, body: dict) -> None:
        r = self.http.post(path, json=body)
        if r.status_code != 200:
            raise CheckFailed(f"POST {path} answered {r.status_code}: {r.text[:200]}")

    def state(self) -> dict:
        return self.get("/api/state")

    def wait(self, cond, timeout_s: float, what: str, stream: tuple | None = None) -> float:
        """Poll cond(state) until true (sending `stream` = (path, body) at 20 Hz meanwhile); return the time taken."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout_s:
            if stream:
                self.post(*stream)
            if cond(self.state()):
                return time.monotonic() - t0
            time.sleep(1.0 / STREAM_HZ)
        raise CheckFailed(f"{what} not within {timeout_s:g} s (last: mode {self.state()['mode']}, "
                          f"V_ox {self.state()['v_ox_mps']:.2f} m/s)")

    def events_after(self, seq: int) -> list:
        return self.get("/api/events", params={"after_seq": seq, "limit": 500})

    def last_seq(self) -> int:
        ev = self.get("/api/events", params={"limit": 1})
        return ev[-1]["event_seq"] if ev else 0

    def run(self, name: str, fn) -> Result:
        t0 = time.monotonic()
        try:
            res = Result(name, True, fn(), time.monotonic() - t0)
        except CheckFailed as exc:
            res = Result(name, False, str(exc), time.monotonic() - t0)
        except (httpx.HTTPError, OSError, websockets.exceptions.WebSocketException, KeyError, ValueError) as exc:
            res = Result(name, False, f"{type(exc).__name__}: {exc}", time.monotonic() - t0)
        self.results.append(res)
        print(f"{'PASS' if res.ok else 'FAIL'}  {name:<14} {res.figure}", flush=True)
        return res

    # -- the checks --------------------------------------------------------------------
    def check_health(self) -> str:
        h = self.get("/api/health")
        if h["twin"] != "online":
            raise CheckFailed(f"twin {h['twin']} (state age {h['state_age_s']})")
        if h["state_age_s"] is None or h["state_age_s"] > 1.0:
            raise CheckFailed(f"state age {h['state_age_s']} s (want < 1 s)")
        return f"twin online, state age {h['state_age_s'] * 1000:.0f} ms"

    def check_openapi(self) -> str:
        doc = self.get("/openapi.json")
        missing = {"/api/health", "/api/state", "/api/rider", "/api/remote", "/api/sim/reset", "/api/sim/pause"} - set(doc.get("paths", {}))
        if missing:
            raise CheckFailed(f"OpenAPI {doc.get('openapi')} lacks {sorted(missing)}")
        return f"OpenAPI {doc['openapi']}, {len(doc['paths'])} paths"

    def check_rest_state(self) -> str:
        a = self.state()
        time.sleep(0.3)
        b = self.state()
        for k in ("t", "mode", "roll_rad", "v_ox_mps", "rider"):
            if k not in b:
                raise CheckFailed(f"state lacks {k!r}")
        if not b["paused"] and b["t"] <= a["t"]:
            raise CheckFailed(f"simulated time stands still ({a['t']:.3f} -> {b['t']:.3f} s)")
        return f"t {b['t']:.2f} s, mode {b['mode']}, advancing {b['t'] - a['t']:.2f} s in 0.3 s"

    def check_websocket(self) -> str:
        parts = urlsplit(self.url)
        url = f"{'wss' if parts.scheme == 'https' else 'ws'}://{parts.netloc}/ws/state?rate_hz={WS_RATE_HZ:g}"
        protocols = ["koraidon", "koraidon.token." + self.token.encode().hex()] if self.token else None

        async def count(seconds: float) -> int:
            n = 0
            async with websockets.connect(url, subprotocols=protocols, open_timeout=5) as ws:
                json.loads(await asyncio.wait_for(ws.recv(), 5))
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    msg = json.loads(await asyncio.wait_for(ws.recv(), 2))
                    if "error" in msg:
                        raise CheckFailed(f"WebSocket error: {msg['error']}")
                    n += 1
            return n

        rate = asyncio.run(count(2.0)) / 2.0
        if abs(rate - WS_RATE_HZ) > 0.25 * WS_RATE_HZ:
            raise CheckFailed(f"{rate:.1f} Hz at rate_hz={WS_RATE_HZ:g}")
        return f"{rate:.1f} Hz at rate_hz={WS_RATE_HZ:g}"

    def _ensure_rider(self) -> None:
        self.post("/api/sim/resume", {})
        self.post("/api/sim/reset", {"rider": True})
        self.wait(lambda s: s["rider"]["present"] and s["mode"] == "standstill" and s["t"] < 2.0, 10, "reset to standstill")

    def check_drive(self) -> str:
        self._ensure_rider()
        go = ("/api/rider", {"throttle": 0.6})
        took = self.wait(lambda s: s["v_ox_mps"] > 0.5, 15, "V_ox > 0.5 m/s", stream=go)
        top = self.state()["v_ox_mps"]
        brake = ("/api/rider", {"throttle": -0.5})
        stop = self.wait(lambda s: s["mode"] == "standstill", 20, "standstill after braking", stream=brake)
        self.post("/api/rider", {})
        s = self.state()
        if s["mode"] == "fallen" or s["outrigger_events"] > 0:
            raise CheckFailed(f"mode {s['mode']}, {s['outrigger_events']} outrigger contacts")
        return f"{top:.2f} m/s after {took:.1f} s, standstill {stop:.1f} s after braking, upright"

    def check_watchdog(self) -> str:
        seq = self.last_seq()
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.0:
            self.post("/api/rider", {"throttle": 0.4})
            time.sleep(1.0 / STREAM_HZ)
        last = time.monotonic()
        while time.monotonic() - last < 2.0:
            ev = [e for e in self.events_after(seq) if e.get("type") == "watchdog"]
            if ev and self.state()["rider"]["throttle"] <= 0.0:
                fired = time.monotonic() - last
                self.wait(lambda s: s["mode"] == "standstill", 20, "standstill after the watchdog")
                return f"fired {fired:.2f} s after the last command, braked to standstill"
            time.sleep(0.05)
        self.post("/api/rider", {})
        raise CheckFailed("no watchdog event 2 s after the last command, throttle still "
                          f"{self.state()['rider']['throttle']:+.2f} (the dead-man watchdog should act after 0.5 s)")

    def check_bad_input(self) -> str:
        netloc = urlsplit(self.url).netloc
        port = netloc.rsplit(":", 1)[1] if ":" in netloc else "80"
        auth = {"authorization": f"Bearer {self.token}"} if self.token else {}
        cases = [
            ("NaN", "POST", "/api/rider", {"content-type": "application/json"}, b'{"throttle": NaN}', 422),
            ("string for a number", "POST", "/api/rider", {"content-type": "application/json"}, b'{"steer": "0.5"}', 422),
            ("unknown key", "POST", "/api/rider", {"content-type": "application/json"}, b'{"turbo": 1}', 422),
            ("out of range", "POST", "/api/rider", {"content-type": "application/json"}, b'{"throttle": 7}', 422),
            ("not JSON content", "POST", "/api/sim/pause", {"content-type": "text/plain"}, b"{}", 415),
            ("over 64 KiB", "POST", "/api/rider", {"content-type": "application/json"}, b'{"x": "' + b"x" * 70000 + b'"}', 413),
            ("foreign Host", "GET", "/api/state", {"host": f"evil.example:{port}"}, None, 421),
            ("foreign Origin", "POST", "/api/sim/pause", {"content-type": "application/json", "origin": "http://evil.example"}, b"{}", 403),
        ]
        with httpx.Client(base_url=self.url, timeout=5.0) as c:
            for name, method, path, headers, body, want in cases:
                r = c.request(method, path, headers={**auth, **headers}, content=body)
                if r.status_code != want:
                    raise CheckFailed(f"{name}: {method} {path} answered {r.status_code}, want {want}")
        s = self.state()
        if s["paused"] or s["rider"]["throttle"] != 0.0:
            raise CheckFailed("a refused request changed the twin")
        return f"{len(cases)}/{len(cases)} refused with the right 4xx, nothing changed"

    def check_pause(self) -> str:
        self.post("/api/sim/pause", {})
        self.wait(lambda s: s["paused"], 2, "paused in the state")
        a = self.state()["t"]
        time.sleep(0.5)
        b = self.state()["t"]
        self.post("/api/sim/resume", {})
        if b != a:
            raise CheckFailed(f"paused, yet t moved {a:.3f} -> {b:.3f} s")
        took = self.wait(lambda s: not s["paused"] and s["t"] > b, 2, "resumed and advancing")
        return f"t frozen at {b:.2f} s for 0.5 s, advancing again {took * 1000:.0f} ms after resume"

    def run_all(self) -> bool:
        for name, fn in (("health", self.check_health), ("openapi", self.check_openapi),
                         ("rest_state", self.check_rest_state), ("websocket", self.check_websocket),
                         ("drive_brake", self.check_drive), ("watchdog", self.check_watchdog),
                         ("bad_input", self.check_bad_input), ("pause_resume", self.check_pause)):
            res = self.run(name, fn)
            if name == "health" and not res.ok:
                break  # nothing else can work
        failed = [r for r in self.results if not r.ok]
        print(f"{len(self.results) - len(failed)}/{len(self.results)} checks passed against {self.url}", flush=True)
        return not failed

    def junit(self, path: str) -> None:
        suite = ET.Element("testsuite", name="koraidon-smoke", tests=str(len(self.results)),
                           failures=str(sum(not r.ok for r in self.results)),
                           time=f"{sum(r.seconds for r in self.results):.3f}")
        for r in self.results:
            case = ET.SubElement(suite, "testcase", classname="koraidon-smoke", name=r.name, time=f"{r.seconds:.3f}")
            if r.ok:
                ET.SubElement(case, "system-out").text = r.figure
            else:
                ET.SubElement(case, "failure", message=r.figure).text = r.figure
        ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="koraidon-smoke", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--url", default="http://127.0.0.1:8000", help="the service's API (default %(default)s)")
    p.add_argument("--token", default=None, help="the service's token (or $KORAIDON_TOKEN)")
    p.add_argument("--junit", default=None, metavar="FILE", help="also write the results as JUnit XML")
    p.add_argument("--start", action="store_true", help="start the service (python -m server, free loopback ports), check it, stop it")
    args = p.parse_args(argv)
    service = None
    if args.start:
        from server.testing import Service

        service = Service(token=args.token)
        print(f"koraidon-smoke: started the service at {service.base}", flush=True)
        try:
            service.wait_online()
        except AssertionError as exc:
            print(f"FAIL  start          {exc}", flush=True)
            service.stop()
            return 1
        args.url = service.base
    try:
        smoke = Smoke(args.url, args.token or os.environ.get("KORAIDON_TOKEN") or None)
        ok = smoke.run_all()
        if args.junit:
            smoke.junit(args.junit)
    finally:
        if service is not None:
            took = service.stop()
            print(f"koraidon-smoke: service stopped in {took:.1f} s", flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
