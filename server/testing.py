"""Start the real service (launcher, twin, API, viewer) on free loopback ports: for tests, benchmarks and scripts."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import contextlib
import shutil
import tempfile

import httpx
import psutil

REPO = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Service:
    """`python -m server` as a child process; logs kept for the failure message."""

    def __init__(self, viewer: bool = False, extra: list[str] | None = None, prefix: str = "koraidon",
                 token: str | None = None) -> None:
        self.port = free_port()
        self.zenoh_port = free_port()
        self.viewer_port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.zenoh_port}"
        self.prefix = prefix
        self.base = f"http://127.0.0.1:{self.port}"
        # Recordings of a test service go to a temporary directory, never into the checkout.
        self._records = tempfile.TemporaryDirectory(prefix="koraidon-rec-")
        extra = list(extra or [])
        if "--record" not in extra and "--record-dir" not in extra:
            extra += ["--record-dir", self._records.name]
        argv = [sys.executable, "-m", "server", "--port", str(self.port), "--endpoint", self.endpoint,
                "--viewer-port", str(self.viewer_port), "--prefix", prefix] + extra
        if not viewer:
            argv.append("--no-viewer")
        self.log: list[str] = []
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        env.pop("KORAIDON_TOKEN", None)
        if token:  # as a user should pass it: in the environment, not on a command line
            env["KORAIDON_TOKEN"] = token
        self.token = token
        self.proc = subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        threading.Thread(target=self._pump, daemon=True).start()
        # Every POST carries Content-Type: application/json, body or not (server/guard.py).
        headers = {"content-type": "application/json"}
        if token:
            headers["authorization"] = f"Bearer {token}"
        self.client = httpx.Client(base_url=self.base, timeout=5.0, headers=headers)

    def _pump(self) -> None:
        for line in self.proc.stdout:
            self.log.append(line.rstrip())

    def logs(self) -> str:
        return "\n".join(self.log[-80:])

    def wait_online(self, timeout_s: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout_s
        last = None
        while time.monotonic() < deadline:
            try:
                last = self.client.get("/api/health").json()
                if last["twin"] == "online":
                    return last
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        raise AssertionError(f"service not online after {timeout_s} s (last {last}):\n{self.logs()}")

    def viewer_url(self, timeout_s: float = 30.0) -> str | None:
        """The 3D view's real URL as /api/health reports it (None if it never comes up)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            url = self.client.get("/api/health").json().get("viewer_url")
            if url:
                return url
            time.sleep(0.2)
        return None

    def state(self) -> dict:
        r = self.client.get("/api/state")
        r.raise_for_status()
        return r.json()

    def children(self) -> list[psutil.Process]:
        try:
            return psutil.Process(self.proc.pid).children(recursive=True)
        except psutil.NoSuchProcess:
            return []

    def child(self, module: str) -> psutil.Process:
        for c in self.children():
            try:
                if module in " ".join(c.cmdline()):
                    return c
            except psutil.NoSuchProcess:
                continue
        raise AssertionError(f"no child running {module}:\n{self.logs()}")

    def stream(self, path: str, payload: dict, seconds: float, hz: float = 20.0) -> None:
        """Send a command at a steady rate, like the dashboard does while a control is held."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            r = self.client.post(path, json=payload)
            assert r.status_code == 200, r.text
            time.sleep(1.0 / hz)

    def stop(self) -> float:
        """SIGINT the launcher; return how long until it and all its children were gone."""
        kids = self.children()
        t0 = time.monotonic()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        gone, alive = psutil.wait_procs(kids, timeout=10)
        for p in alive:
            p.kill()
        self.client.close()
        self._records.cleanup()
        return time.monotonic() - t0 if not alive else float("inf")


@contextlib.contextmanager
def running_service(extra: list[str] | None = None, stop_within_s: float = 5.0):
    """A Service online for the block, then stopped; the stop must take under stop_within_s."""
    s = Service(extra=extra)
    try:
        s.wait_online()
        yield s
    finally:
        took = s.stop()
        assert took < stop_within_s, f"launcher took {took:.1f} s to stop:\n{s.logs()}"


def wait_for(pred, timeout_s: float, step_s: float = 0.05):
    """pred()'s first truthy value within timeout_s (polled every step_s), else its last value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = pred()
        if value:
            return value
        time.sleep(step_s)
    return pred()


def events_since(service: Service, after_seq: int) -> list:
    return service.client.get("/api/events", params={"after_seq": after_seq, "limit": 500}).json()


def last_event_seq(service: Service) -> int:
    ev = service.client.get("/api/events", params={"limit": 1}).json()
    return ev[-1]["event_seq"] if ev else 0


def dumps(obj) -> str:
    return json.dumps(obj)


CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
    "--no-first-run", "--disable-sync", "--disable-quic", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
]


def chromium_path() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if not path:
        raise RuntimeError("Debian's chromium is not installed: `apt-get install chromium` (.ci/run does this)")
    return path


@contextlib.contextmanager
def launch_chromium():
    """Debian's Chromium driven by Playwright (no browser download is possible on these machines)."""
    from playwright.sync_api import sync_playwright  # a test extra

    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        browser = p.chromium.launch_persistent_context(
            profile, executable_path=chromium_path(), headless=True, args=CHROMIUM_ARGS, viewport={"width": 1280, "height": 800}
        )
        try:
            yield browser
        finally:
            browser.close()
