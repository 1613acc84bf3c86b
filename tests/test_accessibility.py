"""The dashboard passes an axe-core audit in Chromium (issue 14, item 8): with a rider, riderless
with the wireless controller enabled, and with the fallen banner up."""

from __future__ import annotations

import time

import pytest
from axe_playwright_python.sync_playwright import Axe

from server.testing import launch_chromium

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)


@pytest.fixture(scope="module")
def browser():
    with launch_chromium() as b:
        yield b


def _violations(page) -> list:
    res = Axe().run(page)
    return [f"{v['id']} ({v['impact']}): " + "; ".join(f"{n['target']} {n['failureSummary'][:160]}" for n in v["nodes"][:5])
            for v in res.response["violations"]]


def _open(service, browser, rider: bool):
    service.client.post("/api/sim/reset", json={"rider": rider})
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and service.state()["rider"]["present"] is not rider:
        time.sleep(0.1)
    pg = browser.new_page()
    pg.set_viewport_size({"width": 1440, "height": 1000})
    pg.goto(service.base + "/?view=0")
    pg.wait_for_selector("#online.on", timeout=20000)
    pg.wait_for_timeout(1200)  # a second of state: plots, badges and panels drawn
    return pg


def test_the_dashboard_with_a_rider_has_no_axe_violations(service, browser):
    pg = _open(service, browser, rider=True)
    try:
        assert _violations(pg) == []
    finally:
        pg.close()


def test_the_riderless_dashboard_with_the_remote_enabled_has_no_axe_violations(service, browser):
    pg = _open(service, browser, rider=False)
    try:
        pg.check("#remote-enabled")
        pg.wait_for_timeout(500)
        assert _violations(pg) == []
    finally:
        pg.close()
        service.client.post("/api/sim/reset", json={"rider": True})


def test_the_fallen_banner_has_no_axe_violations(service, browser):
    pg = _open(service, browser, rider=True)
    try:
        service.client.post("/api/sim/push", json={"force_n": [0, 2000, 0], "duration_s": 1.0})
        pg.wait_for_selector("#fallen-banner:not([hidden])", timeout=10000)
        assert _violations(pg) == []
    finally:
        pg.close()
        service.client.post("/api/sim/reset", json={"rider": True})
