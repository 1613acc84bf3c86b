"""One driver at a time (server/lease.py): the lease's rule, over REST, and between two dashboards
in a real headless Chromium against the whole service."""

from __future__ import annotations

import time

import pytest

from server.lease import ControlLease, LeaseRefused
from server.testing import Service, launch_chromium, wait_for


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_the_first_to_command_holds_and_others_wait_until_it_is_idle():
    clock = Clock()
    lease = ControlLease(idle_s=3.0, clock=clock)
    lease.command("driver-aaaa")
    clock.t = 2.9
    with pytest.raises(LeaseRefused, match="another browser is riding"):
        lease.command("driver-bbbb")
    lease.command("driver-aaaa")  # renewed
    clock.t = 5.8
    with pytest.raises(LeaseRefused):
        lease.take("driver-bbbb")
    clock.t = 5.9 + 0.01
    lease.take("driver-bbbb")
    assert lease.status("driver-bbbb")["holder"] == "you" and lease.status("driver-aaaa")["holder"] == "other"


def test_letting_go_frees_the_controls_at_once_and_only_the_holder_can():
    lease = ControlLease(idle_s=3.0, clock=Clock())
    lease.command("driver-aaaa")
    assert not lease.release("driver-bbbb")
    assert lease.status(None)["holder"] == "other"
    assert lease.release("driver-aaaa")
    lease.command("driver-bbbb")
    assert lease.status("driver-bbbb")["holder"] == "you"


@pytest.mark.parametrize("bad", ["short", "x" * 65, "has space1", "semi;colon1"])
def test_a_bad_driver_id_is_refused(bad):
    with pytest.raises(ValueError, match="8-64"):
        ControlLease.check_id(bad)


@pytest.fixture(scope="module")
def service():
    s = Service()
    try:
        s.wait_online()
        yield s
    finally:
        assert s.stop() < 5.0


_wait = wait_for  # server/testing.py


def test_over_rest_a_second_dashboard_is_refused_and_scripts_are_not_leased(service):
    a, b = {"x-koraidon-driver": "dashboard-a1"}, {"x-koraidon-driver": "dashboard-b1"}
    assert service.client.post("/api/rider", json={"throttle": 0.0}, headers=a).status_code == 200
    r = service.client.post("/api/rider", json={"throttle": 0.5}, headers=b)
    assert r.status_code == 409 and r.json()["detail"].startswith("watching: another browser is riding")
    assert service.client.get("/api/controls", headers=b).json()["holder"] == "other"
    assert service.client.get("/api/controls", headers=a).json()["holder"] == "you"
    assert service.client.post("/api/sim/reset", json={}).status_code == 200  # a script: no header, as before
    bad = service.client.post("/api/rider", json={}, headers={"x-koraidon-driver": "no"})
    assert bad.status_code == 422 and "8-64" in bad.json()["detail"]
    assert service.client.post("/api/controls/release", json={}, headers=a).json()["holder"] == "none"
    assert service.client.post("/api/controls/take", json={}, headers=b).json()["holder"] == "you"
    assert service.client.post("/api/controls/release", json={}, headers=b).status_code == 200


def test_two_dashboards_one_drives_the_other_watches_and_takes_over_when_it_is_idle(service):
    with launch_chromium() as browser:
        first, second = browser.new_page(), browser.new_page()
        for page in (first, second):
            page.goto(service.base + "/?view=0")
            page.wait_for_selector("#online.on", timeout=20000)
        first.focus("#joystick")
        first.keyboard.down("ArrowUp")  # the first to drive holds the controls
        assert _wait(lambda: service.state()["rider"]["throttle"] > 0.5, 5.0)
        assert _wait(lambda: first.text_content("#controls") == "you drive", 3.0)
        assert _wait(lambda: not second.is_hidden("#watching-banner"), 3.0)
        assert "another browser is riding" in second.text_content("#watching-banner")
        assert second.is_disabled("#take-over")
        # The watcher's keys do not drive: the throttle stays the driver's.
        second.focus("#joystick")
        second.keyboard.down("ArrowDown")
        time.sleep(1.0)
        assert service.state()["rider"]["throttle"] > 0.5
        assert second.locator("[data-testid=error]").count() == 0  # said by the banner, not an error flood
        second.keyboard.up("ArrowDown")
        first.keyboard.up("ArrowUp")  # the driver lets go of the keys; the lease runs out after 3 s idle
        assert _wait(lambda: second.is_enabled("#take-over"), 6.0)
        second.click("#take-over")
        assert _wait(lambda: second.text_content("#controls") == "you drive", 3.0)
        assert _wait(lambda: not first.is_hidden("#watching-banner"), 3.0)
        second.focus("#joystick")
        second.keyboard.down("ArrowUp")
        assert _wait(lambda: service.state()["rider"]["throttle"] > 0.5, 5.0)
        second.keyboard.up("ArrowUp")
        # Let go: the first may drive again at once.
        second.click("#let-go")
        assert _wait(lambda: first.is_hidden("#watching-banner"), 3.0)
