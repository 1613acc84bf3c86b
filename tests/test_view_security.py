"""The 3D view under the API's rules (issue 14, item 2): loopback only, a Host allow-list, no
WebSocket from another site's page."""

from __future__ import annotations

import asyncio
import subprocess
import sys
import time

import httpx
import pytest
import websockets
from websockets.exceptions import InvalidStatus

from server.testing import REPO, free_port

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)


@pytest.fixture(scope="module")
def view():
    """The viewer process on its own (no twin: it shows its offline banner)."""
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "web_panels.viewer", "--port", str(port),
                             "--endpoint", f"tcp/127.0.0.1:{free_port()}"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    url = None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and url is None:
        line = proc.stdout.readline()
        if line.startswith("viewer: http://"):
            url = line.split()[1].rstrip("/")
    assert url, "the viewer did not start"
    yield url
    proc.terminate()
    proc.wait(timeout=10)


def test_the_view_serves_its_page_to_loopback_host_names(view):
    port = view.rsplit(":", 1)[1]
    for host in ("127.0.0.1", "localhost"):
        r = httpx.get(view + "/", headers={"Host": f"{host}:{port}"})
        assert r.status_code == 200 and "<html" in r.text.lower()


def test_the_view_refuses_a_foreign_host(view):
    port = view.rsplit(":", 1)[1]
    r = httpx.get(view + "/", headers={"Host": f"evil.example:{port}"})
    assert r.status_code == 421 and "host not allowed" in r.text


def _handshake(view: str, origin: str | None):
    async def go():
        headers = {"Origin": origin} if origin else {}
        async with websockets.connect(view.replace("http://", "ws://") + "/", additional_headers=headers,
                                      subprotocols=["viser-v1"], origin=None, open_timeout=5):
            return 101

    try:
        return asyncio.run(go())
    except InvalidStatus as e:
        return e.response.status_code


def test_a_cross_site_websocket_to_the_view_is_refused_and_its_own_page_connects(view):
    assert _handshake(view, "http://evil.example") == 403
    assert _handshake(view, view) == 101
    assert _handshake(view, None) == 101  # scripts send no Origin


def test_the_view_refuses_to_bind_off_loopback():
    r = subprocess.run([sys.executable, "-m", "web_panels.viewer", "--host", "0.0.0.0", "--port", str(free_port())],
                       cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "loopback only" in r.stderr
