"""A service started with a token (issue 14, item 2): every route needs it, the dashboard takes it
once into sessionStorage and keeps it out of the address bar, the launcher hands it to its children
in their environment; the embedded view's URL must be an http(s) loopback one."""

from __future__ import annotations

import asyncio
import json
import time

import httpx
import pytest
import websockets
from websockets.exceptions import ConnectionClosed

from server.app import WS_SUBPROTOCOL, WS_TOKEN_PREFIX, loopback_http_url
from server.api import TOKEN_ENV
from server.testing import Service, launch_chromium

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)

TOKEN = "tok-3f9a.c0ffee"


@pytest.fixture(scope="module")
def secured():
    s = Service(token=TOKEN)
    try:
        s.wait_online()
        yield s
    finally:
        assert s.stop() < 5.0


@pytest.mark.parametrize("path", ["/api/health", "/api/state", "/api/limits", "/api/events"])
def test_with_a_token_every_get_route_needs_it(secured, path):
    with httpx.Client(base_url=secured.base, timeout=5.0) as c:
        assert c.get(path).status_code == 401
        assert c.get(path, headers={"Authorization": "Bearer wrong"}).status_code == 401
        assert c.get(path, headers={"Authorization": f"Bearer {TOKEN}"}).status_code == 200


def test_with_a_token_a_command_without_it_is_refused_and_changes_nothing(secured):
    with httpx.Client(base_url=secured.base, timeout=5.0) as c:
        r = c.post("/api/sim/pause", json={})
    assert r.status_code == 401 and "token" in r.json()["detail"]
    time.sleep(0.3)
    assert not secured.state()["paused"]


def test_with_a_token_the_websocket_takes_it_as_a_subprotocol_and_refuses_without(secured):
    url = secured.base.replace("http://", "ws://") + "/ws/state?rate_hz=20"

    async def first(subprotocols):
        async with websockets.connect(url, subprotocols=subprotocols, open_timeout=5) as ws:
            try:
                return ws.subprotocol, json.loads(await asyncio.wait_for(ws.recv(), 5))
            except ConnectionClosed as e:
                return ws.subprotocol, e.rcvd

    proto, state = asyncio.run(first([WS_SUBPROTOCOL, WS_TOKEN_PREFIX + TOKEN.encode().hex()]))
    assert proto == WS_SUBPROTOCOL and "t" in state
    _, closed = asyncio.run(first(None))
    assert closed.code == 1008 and "token" in closed.reason


def test_the_launcher_hands_the_token_to_its_children_in_the_environment_not_on_the_command_line(secured):
    kids = secured.children()
    assert len(kids) >= 2
    for k in kids:
        assert TOKEN not in " ".join(k.cmdline())
        assert k.environ().get(TOKEN_ENV) == TOKEN


@pytest.mark.parametrize("url,ok", [
    ("http://127.0.0.1:8080/", True), ("http://localhost:8081", True), ("https://[::1]:8443/", True),
    ("http://evil.example:8080/", False), ("javascript:alert(1)", False), ("file:///etc/passwd", False),
    ("http://user:pw@127.0.0.1:8080/", False), ("http://127.0.0.1:99999/", False), ("ftp://127.0.0.1/", False),
    ("http://127.0.0.1.evil.example/", False), ("", False), (None, False),
])
def test_the_embedded_view_url_must_be_http_on_loopback(url, ok):
    assert loopback_http_url(url) == (url if ok else None)


@pytest.fixture(scope="module")
def browser():
    with launch_chromium() as b:
        yield b


def _wait(cond, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.05)
    return bool(cond())


def test_the_dashboard_drives_with_a_token_set_and_keeps_it_out_of_the_url(secured, browser):
    pg = browser.new_page()
    try:
        pg.goto(secured.base + f"/?view=0&token={TOKEN}")
        pg.wait_for_selector("#online.on", timeout=20000)
        assert TOKEN not in pg.url and "token" not in pg.evaluate("location.href")
        assert pg.evaluate("sessionStorage.getItem('koraidon-token')") == TOKEN
        pg.locator(".panel.howto h2").click()
        pg.keyboard.down("ArrowUp")
        try:
            assert _wait(lambda: secured.state()["v_ox_mps"] > 0.4, 10), "no drive with the token set"
        finally:
            pg.keyboard.up("ArrowUp")
        assert _wait(lambda: secured.state()["rider"]["throttle"] == 0.0, 2)
        pg.reload()  # the token stays for this tab, still not in the URL
        pg.wait_for_selector("#online.on", timeout=20000)
        assert "token" not in pg.url
    finally:
        pg.close()
        secured.client.post("/api/sim/reset", json={})


def test_the_dashboard_opened_without_the_token_asks_for_it_once(secured, browser):
    pg = browser.new_page()
    try:
        pg.goto(secured.base + "/?view=0")
        pg.wait_for_selector("[data-testid=token-form]:not([hidden])", timeout=10000)
        assert pg.locator("#online").inner_text() == "token needed"
        pg.fill("#token-input", TOKEN)
        pg.click("#token-form button[type=submit]")
        pg.wait_for_selector("#online.on", timeout=20000)
        assert pg.locator("[data-testid=token-form]").is_hidden()
        # The state now streams over the WebSocket (with the token as its subprotocol).
        pg.wait_for_function("document.getElementById('mode').textContent.includes('standstill')", timeout=10000)
    finally:
        pg.close()
