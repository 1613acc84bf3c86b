"""A loopback service in an ordinary browser (issue 14, item 2 and the hostile numbers of item 3):
foreign Hosts, cross-site writes and WebSockets are refused; every POST is JSON; non-finite and
over-long numbers get 422 naming the field, and nothing changes."""

from __future__ import annotations

import asyncio
import time

import httpx
import pytest
import websockets
from websockets.exceptions import InvalidStatus

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)


def raw(service, method, path, headers=None, content=None):
    """A request with exactly these headers (no client defaults)."""
    with httpx.Client(base_url=service.base, timeout=5.0) as c:
        return c.request(method, path, headers=headers or {}, content=content)


def test_a_cross_site_body_less_post_is_refused_and_does_not_pause_the_twin(service):
    r = raw(service, "POST", "/api/sim/pause", {"Origin": "http://evil.example", "Content-Type": "text/plain"})
    assert r.status_code == 403 and "cross-origin" in r.json()["detail"]
    time.sleep(0.3)
    assert not service.state().get("paused")


def test_a_cross_site_json_post_is_refused(service):
    r = raw(service, "POST", "/api/rider", {"Origin": "http://evil.example", "Content-Type": "application/json"}, b'{"throttle": 1.0}')
    assert r.status_code == 403
    assert service.state()["rider"]["throttle"] == 0.0


def test_a_same_origin_post_and_one_without_origin_are_allowed(service):
    own = service.base.removeprefix("http://")
    r = raw(service, "POST", "/api/sim/resume", {"Origin": service.base, "Host": own, "Content-Type": "application/json"}, b"{}")
    assert r.status_code == 200, r.text
    assert raw(service, "POST", "/api/sim/resume", {"Content-Type": "application/json"}, b"{}").status_code == 200


@pytest.mark.parametrize("ctype", [None, "text/plain", "application/x-www-form-urlencoded", "multipart/form-data"])
def test_every_post_needs_application_json_even_without_a_body(service, ctype):
    headers = {"Content-Type": ctype} if ctype else {}
    r = raw(service, "POST", "/api/sim/pause", headers)
    assert r.status_code == 415 and "application/json" in r.json()["detail"]
    assert not service.state().get("paused")


@pytest.mark.parametrize("method,path,body", [("GET", "/api/state", None), ("POST", "/api/rider", b'{"throttle": 0.5}'), ("GET", "/", None)])
def test_a_foreign_host_is_refused_dns_rebinding(service, method, path, body):
    port = service.base.rsplit(":", 1)[1]
    r = raw(service, method, path, {"Host": f"evil.example:{port}", "Content-Type": "application/json"}, body)
    assert r.status_code == 421 and "host not allowed" in r.json()["detail"]
    assert service.state()["rider"]["throttle"] == 0.0


@pytest.mark.parametrize("host", ["localhost", "127.0.0.1"])
def test_loopback_host_names_are_served(service, host):
    port = service.base.rsplit(":", 1)[1]
    assert raw(service, "GET", "/api/health", {"Host": f"{host}:{port}"}).status_code == 200


def test_a_cross_site_websocket_is_refused_and_a_same_origin_one_streams(service):
    url = service.base.replace("http://", "ws://") + "/ws/state"

    async def connect(origin):
        async with websockets.connect(url, origin=origin, open_timeout=5) as ws:
            return await asyncio.wait_for(ws.recv(), 5)

    with pytest.raises(InvalidStatus) as e:
        asyncio.run(connect("http://evil.example"))
    assert e.value.response.status_code == 403
    assert '"t"' in asyncio.run(connect(service.base))


@pytest.mark.parametrize("body,field", [
    (b'{"throttle": NaN}', "throttle"),
    (b'{"lean_rad": Infinity}', "lean_rad"),
    (b'{"steer": -Infinity}', "steer"),
    (b'{"throttle": ' + b"9" * 400 + b"}", "throttle"),
    (b'{"throttle": true}', "throttle"),
    (b'{"steer": "0.5"}', "steer"),
    (b'{"throttle": 0.1, "turbo": 1}', "turbo"),
])
def test_hostile_numbers_get_422_naming_the_field_and_change_nothing(service, body, field):
    r = raw(service, "POST", "/api/rider", {"Content-Type": "application/json"}, body)
    assert r.status_code == 422, r.text
    assert field in r.json()["detail"]
    s = service.state()
    assert s["rider"]["throttle"] == 0.0 and s["rider"]["steer"] == 0.0 and s["rider"]["lean_cmd_rad"] == 0.0


def test_a_body_over_64_kib_gets_413(service):
    big = b'{"throttle": 0.0, "pad": "' + b"x" * (70 * 1024) + b'"}'
    r = raw(service, "POST", "/api/rider", {"Content-Type": "application/json"}, big)
    assert r.status_code == 413
