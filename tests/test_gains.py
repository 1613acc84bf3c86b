"""Live gain tuning (issue 13, item 5): a request is checked against the closed loop's eigenvalues
over 0-2.2 m/s (422 naming the speed and the eigenvalue), an accepted one ramps in bumplessly and
shows in the state's `gains`, and the Gains panel in the dashboard does it from the browser."""

from __future__ import annotations

import json
import time

import pytest
import zenoh

from control.config import ControlConfig
from control.gains import Gains, UnstableGains, check_stable
from server.testing import launch_chromium
from twin.bus import Topics, zenoh_config
from twin.twin import Twin, nominal_geometry

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)

DEFAULTS = Gains.from_config(ControlConfig())


def _geometry():
    g = nominal_geometry(True, 70.0)
    return g.omega_rps, g.l_m, g.l_f_m


@pytest.mark.parametrize("change,where", [
    ({"locomotion_poles": (1.0, -4.0)}, "+1.000"), ({"k_vef": -0.5}, "+0.500"), ({"k_dob": -2.0}, "eigenvalue"),
    ({"standstill_pole": 0.5}, "standstill_pole"), ({"envelope_margin": 1.2}, "envelope_margin"),
])
def test_an_unstable_request_is_refused_naming_the_speed_and_the_eigenvalue(change, where):
    with pytest.raises(UnstableGains, match=where.replace("+", r"\+")) as e:
        check_stable(DEFAULTS.replace(**change), *_geometry())
    if "locomotion_poles" in change or "k_vef" in change:
        assert "V_ox = " in str(e.value) and "eigenvalue" in str(e.value)


def test_the_paper_defaults_and_slower_poles_are_stable_at_every_speed():
    assert check_stable(DEFAULTS, *_geometry()) < 0
    assert check_stable(DEFAULTS.replace(locomotion_poles=(-2.0, -3.0), k_dob=2.0), *_geometry()) < 0


def test_an_accepted_change_ramps_in_over_a_second_and_a_refused_one_changes_nothing():
    tw = Twin(seed=0)
    tw.reset()
    tw.set_gains(locomotion_poles=[-3.0, -4.0])
    tw.step(0.5)
    mid = tw.state()["gains"]["locomotion_poles"]
    assert -4.0 < mid[0] < -3.0 and -5.0 < mid[1] < -4.0  # half way
    tw.step(0.6)
    assert tw.state()["gains"]["locomotion_poles"] == [-3.0, -4.0]
    with pytest.raises(ValueError, match="eigenvalue"):
        tw.set_gains(locomotion_poles=[2.0, -4.0])
    tw.step(1.1)
    assert tw.state()["gains"]["locomotion_poles"] == [-3.0, -4.0]
    tw.reset_gains()
    tw.step(1.1)
    assert tw.state()["gains"] == DEFAULTS.as_dict()


def test_moving_the_poles_while_riding_is_bumpless():
    tw = Twin(seed=1)
    tw.reset()
    for _ in range(600):
        tw.set_rider(throttle=0.35)
        s = tw.step(0.01)
    assert s["mode"] == "locomotion" and s["v_ox_mps"] > 0.8
    tw.set_gains(locomotion_poles=[-2.5, -3.5], k_dob=3.0)
    peak = 0.0
    for _ in range(300):
        tw.set_rider(throttle=0.35)
        s = tw.step(0.01)
        peak = max(peak, abs(s["roll_rad"]))
    assert peak < 0.02 and s["outrigger_events"] == 0 and s["mode"] == "locomotion"
    assert s["gains"]["locomotion_poles"] == [-2.5, -3.5] and s["gains"]["k_dob"] == 3.0


def test_rest_refuses_an_unstable_pole_with_the_eigenvalue_and_applies_a_stable_one(service):
    r = service.client.post("/api/gains", json={"locomotion_poles": [0.5, -4.0]})
    assert r.status_code == 422 and "eigenvalue +0.500" in r.json()["detail"]
    time.sleep(0.3)
    assert service.state()["gains"] == DEFAULTS.as_dict()
    r = service.client.post("/api/gains", json={"locomotion_poles": [-3.0, -4.0]})
    assert r.status_code == 200 and r.json()["gains"]["locomotion_poles"] == [-3.0, -4.0]
    time.sleep(1.3)
    assert service.state()["gains"]["locomotion_poles"] == [-3.0, -4.0]
    assert service.client.post("/api/gains/reset", json={}).status_code == 200
    time.sleep(1.3)
    assert service.state()["gains"] == DEFAULTS.as_dict()


def test_zenoh_gains_commands_apply_or_are_rejected_with_the_eigenvalue(service):
    session = zenoh.open(zenoh_config(connect=[service.endpoint]))
    events: list = []
    topics = Topics(service.prefix)
    sub = session.declare_subscriber(topics.events, lambda s: events.append(json.loads(s.payload.to_bytes())))
    try:
        time.sleep(0.5)
        session.put(topics.cmd_gains, b'{"k_vef": -1.0}')
        session.put(topics.cmd_gains + "x", b"{}")  # not a real key, to separate the ticks
        time.sleep(0.3)
        session.put(topics.cmd_gains, b'{"k_vef": 0.8}')
        time.sleep(1.5)
        rejected = [e for e in events if e["type"] == "rejected" and e["topic"] == topics.cmd_gains]
        assert rejected and "eigenvalue" in rejected[0]["reason"]
        assert any(e["type"] == "gains" and e["gains"]["k_vef"] == 0.8 for e in events)
        assert service.state()["gains"]["k_vef"] == 0.8
    finally:
        sub.undeclare()
        session.close()
        service.client.post("/api/gains/reset", json={})
        time.sleep(1.2)


def test_the_gains_panel_moves_a_pole_and_the_state_shows_it(service):
    with launch_chromium() as browser:
        pg = browser.new_page()
        pg.set_viewport_size({"width": 1440, "height": 1100})
        pg.goto(service.base + "/?view=0")
        pg.wait_for_selector("#online.on", timeout=20000)
        pg.wait_for_function("document.getElementById('g-l1').value !== ''", timeout=10000)
        assert float(pg.input_value("#g-l1")) == DEFAULTS.locomotion_poles[0]
        pg.fill("#g-l1", "-3.2")
        pg.click("#gains-apply")
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and service.state()["gains"]["locomotion_poles"][0] != -3.2:
            time.sleep(0.1)
        assert service.state()["gains"]["locomotion_poles"][0] == -3.2
        pg.wait_for_function("document.getElementById('gains-now').textContent.includes('-3.20')", timeout=5000)
        pg.fill("#g-l1", "0.4")  # unstable: the page shows the refusal in words
        pg.click("#gains-apply")
        pg.wait_for_selector("[data-testid=error]:has-text('eigenvalue')", timeout=5000)
        pg.click("#gains-reset")
        pg.close()
    time.sleep(1.3)
    assert service.state()["gains"] == DEFAULTS.as_dict()
