"""A course in the running service: REST and Zenoh start it, the twin scores the lap and publishes it
on `koraidon/course`, bad input is refused and changes nothing (real launcher, uvicorn and Zenoh)."""

from __future__ import annotations

import json
import time

import pytest
import zenoh

from server.testing import events_since, last_event_seq, running_service, wait_for
from twin.bus import Topics, zenoh_config

pytestmark = pytest.mark.io


@pytest.fixture(scope="module")
def service():
    with running_service(["--speed", "4"]) as s:
        yield s


_wait = wait_for  # server/testing.py


def test_the_courses_are_served_with_their_geometry(service):
    docs = service.client.get("/api/courses").json()["courses"]
    assert [c["name"] for c in docs] == ["slalom", "figure_eight", "u_turn", "stop_box"]
    slalom = docs[0]
    assert len(slalom["cones"]) == 6 and len(slalom["gates"]) == 6 and slalom["finish"] is not None
    assert "model_rider" in slalom


def test_a_lap_of_the_stop_box_ridden_over_rest_is_timed_gated_and_finished(service):
    seq = last_event_seq(service)
    r = service.client.post("/api/course/start", json={"name": "stop_box"})
    assert r.status_code == 200, r.text
    assert _wait(lambda: service.client.get("/api/course").json().get("course") == "stop_box", 3.0)
    st = service.client.get("/api/course").json()
    assert st["active"] and st["gates_passed"] == 0 and st["lap_t_s"] < 2.0
    assert service.state()["base"]["pos_m"][0] < 0.5  # reset to the start line
    # Ride in along the line y = 0 (a rider steers back to it, + is left), brake into the box
    # (x 21-23 m, y within 1 m), stand still.
    def ride(throttle):
        s = service.state()
        steer = max(-1.0, min(1.0, -0.5 * s["base"]["pos_m"][1] - 1.5 * s["yaw_rad"])) if s["v_ox_mps"] > 0.3 else 0.0
        service.client.post("/api/rider", json={"throttle": throttle, "steer": steer})
        time.sleep(0.05)
        return s

    deadline = time.monotonic() + 40.0
    while time.monotonic() < deadline and ride(0.8)["base"]["pos_m"][0] < 20.2:
        pass
    while time.monotonic() < deadline and ride(-0.6)["v_ox_mps"] > 0.03:
        pass
    assert _wait(lambda: not service.client.get("/api/course").json()["active"], 10.0)
    st = service.client.get("/api/course").json()
    assert st["finished"] and st["gates_passed"] == 1 and st["cones_touched"] == 0
    assert st["stopped_in_box"] and st["completed"], (st, service.state()["base"]["pos_m"])
    assert 10.0 < st["lap_time_s"] < 60.0
    kinds = [e["type"] for e in events_since(service, seq)]
    assert "course_start" in kinds and "course_gate" in kinds and "course_finish" in kinds


def test_a_reset_ends_the_lap_and_stop_leaves_course_mode(service):
    assert service.client.post("/api/course/start", json={"name": "slalom"}).status_code == 200
    assert _wait(lambda: service.client.get("/api/course").json().get("course") == "slalom", 3.0)
    assert service.client.post("/api/sim/reset", json={}).status_code == 200
    assert _wait(lambda: service.client.get("/api/course").json()["active"] is False
                 and service.client.get("/api/course").json()["course"] is None, 3.0)
    assert service.client.post("/api/course/start", json={"name": "u_turn"}).status_code == 200
    assert _wait(lambda: service.client.get("/api/course").json().get("course") == "u_turn", 3.0)
    assert service.client.post("/api/course/stop", json={}).status_code == 200
    assert _wait(lambda: service.client.get("/api/course").json()["course"] is None, 3.0)


@pytest.mark.parametrize("body", [{"name": "moon"}, {}, {"name": 3}, {"name": "slalom", "extra": 1}, {"name": None}])
def test_a_bad_course_request_is_refused_and_changes_nothing(service, body):
    before = service.client.get("/api/course").json()
    t_before = service.state()["t"]
    r = service.client.post("/api/course/start", json=body)
    assert r.status_code == 422, r.text
    time.sleep(0.3)
    assert service.client.get("/api/course").json().get("course") == before.get("course")
    assert service.state()["t"] > t_before  # not reset, still running


def test_bad_zenoh_course_commands_are_rejected_with_events(service):
    topics = Topics(service.prefix)
    session = zenoh.open(zenoh_config(connect=[service.endpoint]))
    try:
        seq = last_event_seq(service)
        for raw in (b"{", b'{"action": "start"}', b'{"action": "start", "name": "moon"}', b'{"action": "fly"}',
                    json.dumps({"action": "start", "name": "slalom", "x": 1}).encode()):
            session.put(topics.cmd_course, raw)
            time.sleep(0.05)
        rejected = _wait(lambda: [e for e in events_since(service, seq) if e["type"] == "rejected"
                                  and e.get("topic") == topics.cmd_course], 3.0)
        assert len(rejected) == 5, rejected
        assert any("course name is needed" in e["reason"] for e in rejected)
        assert service.client.get("/api/course").json().get("course") is None
    finally:
        session.close()
