"""The typed contract (issue 13, item 1): the state's JSON Schema is served at GET /api/schema and
on the Zenoh queryable koraidon/schema, validates every published state, names truth and estimate
apart, and the dashboard and the 3D view copy no limits."""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import jsonschema
import zenoh

from twin.bus import Topics, zenoh_config
from twin.contract import STATE_SCHEMA_VERSION, State, state_schema

WEB_PANELS = Path(__file__).resolve().parents[1] / "web_panels"


def test_the_served_schema_validates_1000_published_states_through_standstill_start_and_ride(service):
    schema = service.client.get("/api/schema").json()
    assert schema == state_schema() and schema["properties"]["schema"]["const"] == STATE_SCHEMA_VERSION
    validator = jsonschema.Draft202012Validator(schema)
    session = zenoh.open(zenoh_config(connect=[service.endpoint]))
    states: list = []
    sub = session.declare_subscriber(Topics(service.prefix).state, lambda s: states.append(s.payload.to_bytes()))
    try:
        time.sleep(1.0)  # a second at standstill first
        end = time.monotonic() + 30
        while len(states) < 1000 and time.monotonic() < end:
            service.client.post("/api/rider", json={"throttle": 0.5, "steer": 0.3})  # standstill -> transition -> locomotion
            time.sleep(0.05)
    finally:
        sub.undeclare()
        session.close()
        service.client.post("/api/rider", json={})
    assert len(states) >= 1000
    decoded = [json.loads(raw) for raw in states[:1000]]
    errors = [f"{s['seq']}: {e.message}" for s in decoded for e in validator.iter_errors(s)]
    assert errors == []
    assert {"standstill", "locomotion"} <= {s["mode"] for s in decoded}
    service.client.post("/api/sim/reset", json={})


def test_the_zenoh_schema_queryable_answers_the_same_schema(service):
    session = zenoh.open(zenoh_config(connect=[service.endpoint]))
    try:
        replies = list(session.get(Topics(service.prefix).schema, timeout=5.0))
    finally:
        session.close()
    assert replies and json.loads(replies[0].ok.payload.to_bytes()) == state_schema()


def test_every_mode_the_twin_can_be_in_gives_a_valid_state():
    from twin.twin import Twin

    tw = Twin(seed=0)
    seen = {}
    s = tw.reset()
    for k in range(1200):  # standstill, start, ride, then a shove that capsizes it
        tw.set_rider(throttle=0.6 if 100 <= k < 600 else 0.0)
        if k == 700:
            tw.push((0.0, 2000.0, 0.0), 1.0)
        s = tw.step(0.01)
        seen.setdefault(s["mode"], s)
    assert {"standstill", "transition", "locomotion", "fallen"} <= set(seen)
    for s in seen.values():
        State.model_validate(s)
    riderless = Twin(seed=0, rider=False)
    State.model_validate(riderless.reset())


def test_the_state_names_truth_and_estimate_apart():
    from twin.twin import Twin

    tw = Twin(seed=0)
    tw.reset()
    for _ in range(500):
        tw.set_rider(throttle=0.6)
        s = tw.step(0.01)
    assert s["v_ox_mps"] > 0.5
    assert abs(s["v_ox_est_mps"] - s["v_ox_mps"]) < 0.1 and s["v_ox_est_mps"] != s["v_ox_mps"]


def test_the_web_panels_copy_no_limits():
    literal = re.compile(r"(?<![\w.])(0\.088|1\.5)(?![\d])")
    hits = []
    for path in sorted(WEB_PANELS.rglob("*")):
        if path.suffix not in (".js", ".py", ".html", ".css") or "vendor" in path.parts:
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if literal.search(line):
                hits.append(f"{path.relative_to(WEB_PANELS)}:{n}: {line.strip()}")
    assert hits == [], "limits copied into web_panels/ (take them from /api/limits or the state):\n" + "\n".join(hits)
