"""Hostile input on every channel (issue 14, item 3), as a table: one row per case, each row sent
over REST (422 naming the field), over Zenoh (a `rejected` event naming the field) and through the
Python API (ValueError naming the field); none of them changes the twin or stops it."""

from __future__ import annotations

import math
import time

import httpx
import pytest

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)


BIG = b"9" * 400
# (case, REST path, Zenoh key suffix, raw JSON body, the field the answer must name)
TABLE = [
    ("nan_literal", "/api/rider", "cmd/rider", b'{"throttle": NaN}', "throttle"),
    ("infinity_literal", "/api/rider", "cmd/rider", b'{"lean_rad": Infinity}', "lean_rad"),
    ("minus_infinity_literal", "/api/rider", "cmd/rider", b'{"steer": -Infinity}', "steer"),
    ("float_overflow_1e999", "/api/rider", "cmd/rider", b'{"throttle": 1e999}', "throttle"),
    ("400_digit_integer", "/api/rider", "cmd/rider", b'{"throttle": ' + BIG + b"}", "throttle"),
    ("boolean_for_a_number", "/api/rider", "cmd/rider", b'{"throttle": true}', "throttle"),
    ("string_for_a_number", "/api/rider", "cmd/rider", b'{"steer": "0.5"}', "steer"),
    ("null_for_a_number", "/api/rider", "cmd/rider", b'{"lean_rad": null}', "lean_rad"),
    ("list_for_a_number", "/api/rider", "cmd/rider", b'{"throttle": [1]}', "throttle"),
    ("out_of_range", "/api/rider", "cmd/rider", b'{"throttle": 1.5}', "throttle"),
    ("unknown_key", "/api/rider", "cmd/rider", b'{"throttle": 0.1, "turbo": 1}', "turbo"),
    ("remote_nan", "/api/remote", "cmd/remote", b'{"p1yd_m": NaN, "enabled": false}', "p1yd_m"),
    ("remote_number_for_a_boolean", "/api/remote", "cmd/remote", b'{"enabled": 1}', "enabled"),
    ("remote_string_for_a_boolean", "/api/remote", "cmd/remote", b'{"enabled": "yes"}', "enabled"),
    ("remote_unknown_key", "/api/remote", "cmd/remote", b'{"enabled": false, "boost": true}', "boost"),
    ("push_nan_component", "/api/sim/push", "cmd/sim", b'{"action": "push", "force_n": [0, NaN, 0]}', "force_n"),
    ("push_huge_integer", "/api/sim/push", "cmd/sim", b'{"action": "push", "force_n": [0, ' + BIG + b', 0]}', "force_n"),
    ("push_two_components", "/api/sim/push", "cmd/sim", b'{"action": "push", "force_n": [1, 2]}', "force_n"),
    ("push_string_duration", "/api/sim/push", "cmd/sim", b'{"action": "push", "duration_s": "1"}', "duration_s"),
    ("reset_string_for_a_boolean", "/api/sim/reset", "cmd/sim", b'{"action": "reset", "rider": "no"}', "rider"),
    ("support_number_for_a_boolean", "/api/sim/support", "cmd/sim", b'{"action": "support", "enabled": 2}', "enabled"),
]
IDS = [row[0] for row in TABLE]


def _rest_body(path: str, raw: bytes) -> bytes:
    """The REST routes take the command without its Zenoh `action` (the path names it)."""
    if path.startswith("/api/sim/"):
        action = path.rsplit("/", 1)[1]
        return raw.replace(f'"action": "{action}", '.encode(), b"").replace(f'"action": "{action}"'.encode(), b"")
    return raw


def _unchanged(state: dict) -> None:
    assert state["rider"]["throttle"] == 0.0 and state["rider"]["steer"] == 0.0 and state["rider"]["lean_cmd_rad"] == 0.0
    assert not state["paused"] and state["mode"] == "standstill"
    assert all(math.isfinite(state[k]) for k in ("roll_rad", "v_ox_mps", "t"))


@pytest.mark.parametrize("case,path,suffix,raw,field", TABLE, ids=IDS)
def test_rest_answers_422_naming_the_field(service, case, path, suffix, raw, field):
    with httpx.Client(base_url=service.base, timeout=5.0) as c:
        r = c.post(path, content=_rest_body(path, raw), headers={"Content-Type": "application/json"})
    assert r.status_code == 422, r.text
    assert field in r.json()["detail"], r.json()["detail"]
    _unchanged(service.state())


@pytest.mark.parametrize("case,path,suffix,raw,field", TABLE, ids=IDS)
def test_zenoh_rejects_with_an_event_naming_the_field(service, zenoh_client, case, path, suffix, raw, field):
    session, events = zenoh_client
    t_before = service.state()["t"]
    n = len(events)
    key = f"{service.prefix}/{suffix}"
    session.put(key, raw)
    deadline = time.monotonic() + 3.0
    mine = []
    while time.monotonic() < deadline and not mine:
        mine = [e for e in events[n:] if e["type"] == "rejected" and e.get("topic") == key]
        time.sleep(0.02)
    assert mine, f"no rejection event for {raw!r}"
    assert field in mine[0]["reason"], mine[0]["reason"]
    time.sleep(0.05)
    s = service.state()
    assert s["t"] > t_before  # the simulation kept running
    _unchanged(s)


PYTHON_ROWS = [
    ("set_rider", {"throttle": math.nan}, "throttle"), ("set_rider", {"lean_rad": math.inf}, "lean_rad"),
    ("set_rider", {"steer": True}, "steer"), ("set_rider", {"throttle": "1"}, "throttle"),
    ("set_rider", {"throttle": 10**400}, "throttle"), ("set_remote", {"p1yd_m": -math.inf}, "p1yd_m"),
    ("push", {"force_n": (0.0, math.nan, 0.0)}, "force_n"),
]


@pytest.mark.parametrize("method,kwargs,field", PYTHON_ROWS, ids=[f"{m}-{f}-{i}" for i, (m, _, f) in enumerate(PYTHON_ROWS)])
def test_the_python_api_raises_a_value_error_naming_the_field_and_changes_nothing(method, kwargs, field):
    from twin.twin import Twin

    tw = Twin(seed=0, rider=method != "set_remote")
    tw.reset()
    before = (tw.rider_input, tw.remote)
    with pytest.raises(ValueError, match=field):
        getattr(tw, method)(**kwargs)
    assert (tw.rider_input, tw.remote) == before
    assert math.isfinite(tw.step(0.05)["roll_rad"])
