"""The browser dashboard in a real headless Chromium against the whole service (launcher, twin, API, view)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from PIL import Image

from control.config import GovernorConfig, ModeConfig
from server.testing import launch_chromium
from server.testing import Service, events_since, last_event_seq


@pytest.fixture(scope="module")
def service():
    s = Service(viewer=True)
    try:
        s.wait_online()
        yield s
    finally:
        assert s.stop() < 5.0


@pytest.fixture(scope="module")
def browser():
    with launch_chromium() as b:
        yield b


def _open(service, browser, query: str):
    service.client.post("/api/sim/reset", json={"rider": True})
    _wait(lambda: service.state()["rider"]["present"] and service.state()["t"] < 1.0, 10)
    pg = browser.new_page()
    pg.set_viewport_size({"width": 1440, "height": 1000})
    pg.goto(service.base + "/" + query)
    pg.wait_for_selector("#online.on", timeout=20000)
    return pg


def _close(service, pg) -> None:
    """Close, then let go of the page's controls: Playwright's close skips the page's pagehide, which
    a browser's tab close runs (server/lease.py), and the next test's page would watch for 3 s.
    After the close: the page's last neutral command, sent as it let go of a control, renews the lease."""
    if not pg.is_closed():
        driver = pg.evaluate("() => sessionStorage.getItem('koraidon-driver')")
        pg.close()
        # A command the page sent just before it closed can reach the API after the release, on its
        # own connection: let go until the controls have stayed free for 0.5 s.
        headers = {"x-koraidon-driver": driver}
        free_since = None
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            holder = service.client.post("/api/controls/release", json={}, headers=headers).json()["holder"]
            now = time.monotonic()
            free_since = (free_since or now) if holder == "none" else None
            if free_since is not None and now - free_since >= 0.5:
                return
            time.sleep(0.1)
        raise AssertionError("the closed page's controls were never free")


@pytest.fixture
def page(service, browser):
    """The dashboard with the 3D view as a link (?view=0). On this 2-core machine without a GPU,
    Chromium's software WebGL for the embedded view takes about 1.5 cores, and the twin, the
    viewer and the API then share what is left; the embedded page is tested on its own below."""
    pg = _open(service, browser, "?view=0")
    yield pg
    _close(service, pg)


@pytest.fixture
def page_with_view(service, browser):
    """The dashboard exactly as a visitor gets it, with the 3D view embedded."""
    pg = _open(service, browser, "")
    yield pg
    _close(service, pg)


def test_with_the_view_embedded_the_joystick_still_streams_at_20_hz(service, page_with_view):
    """The Web Worker keeps the command stream steady while software WebGL loads the tab."""
    page = page_with_view
    assert _wait(lambda: page.locator("#viewer").get_attribute("src"), 20)
    x, y = _joystick_centre(page)
    seq0 = last_event_seq(service)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x, y - 50, steps=5)
    time.sleep(4.0)
    page.mouse.up()
    assert not [e for e in events_since(service, seq0) if e["type"] == "watchdog"]  # no gap of 0.5 s
    assert _wait(lambda: service.state()["rider"]["throttle"] == 0.0, 3)


def test_view_0_leaves_the_3d_view_out_and_links_to_it(service, page):
    assert _wait(lambda: page.locator("#viewer-link").get_attribute("href"), 20)
    assert page.locator("#viewer").get_attribute("src") is None


def _wait(pred, timeout_s, step_s=0.05):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            v = pred()
        except Exception:
            v = None
        if v:
            return v
        time.sleep(step_s)
    return pred()


def _status_v(pg) -> float:
    return float(pg.locator("[data-testid=v_ox]").inner_text().split()[0])


def _joystick_centre(pg):
    box = pg.locator("[data-testid=joystick]").bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def _not_blank(path, min_colours=60):
    img = np.asarray(Image.open(path).convert("RGB"))
    colours = {tuple(c) for c in (img.reshape(-1, 3) // 8)}
    assert len(colours) > min_colours, len(colours)


def test_dashboard_shows_the_view_status_and_plots(service, page_with_view, artifacts_dir):
    page = page_with_view
    assert _wait(lambda: page.locator("#viewer").get_attribute("src"), 20)
    assert page.locator("#viewer").is_visible()
    assert page.locator("[data-testid=mode]").inner_text() == "standstill"
    assert page.locator("#plot-roll canvas").count() >= 1
    time.sleep(3.0)
    path = artifacts_dir / "dashboard.png"
    page.screenshot(path=str(path))
    _not_blank(path)


def test_joystick_forward_drives_and_release_slows_down(service, page, artifacts_dir):
    x, y = _joystick_centre(page)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x, y - 50, steps=5)
    assert _wait(lambda: _status_v(page) > 0.8, 20), _status_v(page)
    assert service.state()["v_ox_mps"] > 0.8 and service.state()["mode"] == "locomotion"
    page.screenshot(path=str(artifacts_dir / "dashboard_riding.png"))
    page.mouse.up()
    assert _wait(lambda: service.state()["rider"]["throttle"] == 0.0, 2), service.state()["rider"]
    v_release = service.state()["v_ox_mps"]
    time.sleep(2.5)
    v_later = service.state()["v_ox_mps"]
    assert v_later < v_release - 0.2, (v_release, v_later)


def test_keyboard_arrow_up_drives(service, page):
    page.locator(".panel.howto h2").click()  # focus our page, not the 3D view's iframe
    page.keyboard.down("ArrowUp")
    try:
        assert _wait(lambda: service.state()["v_ox_mps"] > 0.4, 10)
    finally:
        page.keyboard.up("ArrowUp")
    assert _wait(lambda: service.state()["rider"]["throttle"] == 0.0, 2)


def test_lean_control_moves_the_robot_sideways(service, page):
    y0 = service.state()["base"]["pos_m"][1]
    page.locator("[data-testid=lean]").fill("0.15")
    assert _wait(lambda: abs(service.state()["rider"]["lean_cmd_rad"] - 0.15) < 1e-6, 3)
    time.sleep(4.0)
    s = service.state()
    assert s["base"]["pos_m"][1] - y0 > 0.05 and s["mode"] == "standstill"
    page.locator("#lean-zero").click()


def test_push_button_makes_the_roll_react(service, page):
    time.sleep(0.5)
    page.locator("[data-testid=push-force]").fill("600")
    page.locator("#push-left").click()
    peak = 0.0
    end = time.monotonic() + 1.5
    while time.monotonic() < end:
        peak = max(peak, abs(service.state()["roll_rad"]))
        time.sleep(0.01)
    assert peak > 1e-3


def test_an_invalid_push_force_shows_the_422_message(service, page):
    page.locator("[data-testid=push-force]").fill("5000")
    page.locator("#push-right").click()
    err = page.locator("[data-testid=error]").first
    err.wait_for(timeout=5000)
    assert "422" in err.inner_text() and "2000" in err.inner_text()


def _remote_pad_to(service, page, share_of_width: float) -> None:
    """Riderless, the remote enabled, its pad dragged right by share_of_width of the pad (0.4: full)."""
    page.locator("#riderless").click()
    assert _wait(lambda: service.state()["rider"]["present"] is False, 15)
    assert _wait(lambda: "inactive" in (page.locator("#rider-panel").get_attribute("class") or ""), 5)
    page.locator("[data-testid=remote-enabled]").check()
    box = page.locator("[data-testid=pad]").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    page.mouse.move(cx + share_of_width * box["width"], cy, steps=4)
    page.mouse.up()


def _remote_off_rider_back(service, page) -> None:
    page.locator("#pad-zero").click()
    page.locator("[data-testid=remote-enabled]").uncheck()
    page.locator("#with-rider").click()
    assert _wait(lambda: service.state()["rider"]["present"] is True, 15)


def test_remote_emulator_moves_p1yd_in_riderless_mode(service, page, artifacts_dir):
    _remote_pad_to(service, page, 0.25 * 0.8)  # half way right: P1yd = +0.04 m
    assert _wait(lambda: abs(service.state()["p1yd_m"] - 0.04) < 0.01, 5), service.state()["p1yd_m"]
    assert _wait(lambda: service.state()["p1y_m"] > 0.015, 5)
    page.screenshot(path=str(artifacts_dir / "dashboard_riderless.png"))
    _remote_off_rider_back(service, page)


def test_a_remote_lean_held_at_standstill_spins_the_robot_boundedly_and_the_note_says_so(service, page):
    """The remote's full lean held at standstill: the robot pirouettes (control/standstill.spin_share),
    never past the spin limit, and the dashboard names the limit at standstill."""
    _remote_pad_to(service, page, 0.4)  # full right: P1yd asked 0.08 m
    note = page.locator("[data-testid=envelope-note]")
    assert _wait(lambda: note.is_visible() and "limited at standstill" in note.inner_text(), 5)
    peak_r, t_end = 0.0, time.monotonic() + 12.0
    while time.monotonic() < t_end:
        s = service.state()
        assert s["mode"] == "standstill", s["mode"]
        peak_r = max(peak_r, abs(s["yaw_rate_rps"]))
        time.sleep(0.1)
    assert 0.3 < peak_r < 1.1 * GovernorConfig().standstill_spin_max_rps, peak_r  # it spins, boundedly
    _remote_off_rider_back(service, page)


def test_a_start_asked_while_a_held_lean_spins_the_robot_waits_and_the_dashboard_says_why(service, page):
    """At standstill the paper's robot moves toward a held lean (Sec. IV-A), pirouetting about its
    front contact; a start waits until that turn has slowed below ModeConfig.start_yaw_rate_max_rps
    (control/mode.py). The dashboard says why, instead of leaving the rider at a robot that ignores
    the throttle; let go of the lean and it starts."""
    assert _wait(lambda: service.state()["mode"] == "standstill", 15)
    page.locator("[data-testid=lean]").fill("0.3")
    lim = ModeConfig().start_yaw_rate_max_rps
    assert _wait(lambda: abs(service.state()["yaw_rate_rps"]) > 1.1 * lim, 10), service.state()["yaw_rate_rps"]
    note = page.locator("[data-testid=start-wait-note]")
    page.locator(".panel.howto h2").click()  # focus our page for the keyboard
    page.keyboard.down("ArrowUp")
    try:
        assert _wait(lambda: note.is_visible() and "still turning" in note.inner_text(), 3)
        s = service.state()
        assert s["mode"] == "standstill" and s["start_wait"] == "spin" and s["rider"]["throttle"] > 0.05
        page.locator("#lean-zero").click()
        assert _wait(lambda: service.state()["mode"] in ("transition", "locomotion"), 20), service.state()["start_wait"]
        assert _wait(lambda: note.is_hidden(), 3)
    finally:
        page.keyboard.up("ArrowUp")
    page.locator(".panel.howto h2").click()
    page.keyboard.down("ArrowDown")  # brake back to standstill for the tests after this one
    try:
        assert _wait(lambda: service.state()["mode"] == "standstill", 20)
    finally:
        page.keyboard.up("ArrowDown")


def test_closing_the_page_while_throttle_is_held_lets_the_watchdog_brake(service, page):
    seq = last_event_seq(service)
    x, y = _joystick_centre(page)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x, y - 50, steps=5)
    assert _wait(lambda: service.state()["v_ox_mps"] > 0.8, 20), service.state()
    page.close()  # the visitor closes the tab with the stick held
    assert _wait(lambda: any(e["type"] == "watchdog" for e in events_since(service, seq)), 3)
    assert _wait(lambda: service.state()["mode"] == "standstill", 20), service.state()["mode"]
    assert service.state()["outrigger_events"] == 0



def test_a_gamepad_stick_drives_through_the_gamepad_api(service, page):
    """A stand-in gamepad (this machine has none): the page must read navigator.getGamepads()."""
    page.evaluate("""() => {
        const pad = { index: 0, id: "test pad", connected: true, axes: [0, -0.8, 0, 0], buttons: [] };
        navigator.getGamepads = () => [pad];
        const ev = new Event("gamepadconnected"); ev.gamepad = pad; window.dispatchEvent(ev);
        window.__pad = pad;
    }""")
    assert "test pad" in page.locator("#gamepad").inner_text()
    try:
        assert _wait(lambda: service.state()["v_ox_mps"] > 0.4, 12), service.state()["v_ox_mps"]
        assert service.state()["rider"]["throttle"] == pytest.approx(0.8, abs=0.05)
    finally:
        page.evaluate("() => { window.__pad.axes[1] = 0; }")
    assert _wait(lambda: service.state()["rider"]["throttle"] == 0.0, 3)


def test_a_touch_drag_on_the_joystick_drives(service, page):
    """Touch input through Chromium's DevTools protocol (a finger on a tablet)."""
    cdp = page.context.new_cdp_session(page)
    x, y = _joystick_centre(page)

    def touch(kind, px, py):
        points = [] if kind == "touchEnd" else [{"x": px, "y": py, "id": 1}]
        cdp.send("Input.dispatchTouchEvent", {"type": kind, "touchPoints": points})

    touch("touchStart", x, y)
    for k in range(1, 6):
        touch("touchMove", x, y - 10 * k)
    try:
        assert _wait(lambda: service.state()["rider"]["throttle"] > 0.3, 5), service.state()["rider"]
        assert _wait(lambda: service.state()["v_ox_mps"] > 0.3, 12)
    finally:
        touch("touchEnd", x, y - 50)
    assert _wait(lambda: service.state()["rider"]["throttle"] == 0.0, 3)

def test_a_command_while_the_twin_is_offline_shows_the_503_message(service, page):
    """Last in this module: it kills the twin (the launcher brings it back)."""
    service.child(" -m twin").kill()
    assert _wait(lambda: page.locator("#online.off").count() == 1, 5)
    page.locator("#reset").click()
    err = page.locator("[data-testid=error]").filter(has_text="503").first
    err.wait_for(timeout=5000)
    assert "offline" in err.inner_text()
    assert _wait(lambda: service.client.get("/api/health").json()["twin"] == "online", 40)


def test_a_newcomer_full_throttle_full_diagonal_brake_and_go_stays_upright(service, page, artifacts_dir):
    """Issue 15's newcomer, with the mouse: full throttle to top speed, then the stick up and to the
    right, then a full brake to standstill and at once full throttle again. No outrigger contact."""
    x, y = _joystick_centre(page)
    seen_modes, peak = set(), 0.0

    def watch(seconds):
        nonlocal peak
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            s = service.state()
            seen_modes.add(s["mode"])
            peak = max(peak, abs(s["roll_rad"]))
            time.sleep(0.05)

    def until(pred, timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            s = service.state()
            seen_modes.add(s["mode"])
            if pred(s):
                return True
            watch(0.1)
        return False

    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x, y - 90, steps=3)  # full throttle
    assert until(lambda s: s["v_ox_mps"] > 0.8, 30), service.state()["v_ox_mps"]  # the governor's top speed with a rider
    page.mouse.move(x + 90, y - 90, steps=2)  # full diagonal: up and to the right
    watch(1.5)
    note = page.locator("[data-testid=envelope-note]")
    assert note.is_visible() and "steering" in note.inner_text() and "limited at this speed" in note.inner_text()
    watch(3.0)
    page.screenshot(path=str(artifacts_dir / "dashboard_turn_at_speed.png"))
    page.mouse.move(x, y + 90, steps=2)  # full brake
    assert until(lambda s: s["mode"] == "standstill", 20), service.state()["mode"]
    page.mouse.move(x, y - 90, steps=2)  # and at once full throttle again
    assert until(lambda s: s["mode"] == "locomotion" and s["v_ox_mps"] > 0.5, 15), service.state()
    watch(2.0)
    page.mouse.up()
    s = service.state()
    assert "fallen" not in seen_modes
    assert s["outrigger_events"] == 0, f"outrigger contacts, peak roll {peak:.3f} rad"
    assert peak < 0.088


def test_a_fall_shows_the_banner_and_its_reset_button_stands_the_robot_up(service, page):
    banner = page.locator("[data-testid=fallen-banner]")
    assert banner.is_hidden()
    time.sleep(1.0)
    seq0 = last_event_seq(service)
    r = service.client.post("/api/sim/push", json={"force_n": [0, 2000, 0], "duration_s": 1.0})
    assert r.status_code == 200, r.text
    assert _wait(lambda: banner.is_visible(), 10)
    # The fall went out on koraidon/events (the API server's event log is fed from it).
    assert _wait(lambda: any(e["type"] == "fallen" for e in events_since(service, seq0)), 5)
    assert page.locator("[data-testid=mode]").inner_text() == "fallen"
    assert service.state()["tau_drive_nm"] == 0.0
    page.locator("[data-testid=fallen-reset]").click()
    assert _wait(lambda: banner.is_hidden(), 10)
    assert _wait(lambda: service.state()["mode"] == "standstill" and service.state()["t"] > 2.0, 10)
    assert abs(service.state()["roll_rad"]) < 0.01


def test_a_hung_twin_shows_the_stale_banner_until_its_replacement_streams(service, page):
    import signal

    banner = page.locator("[data-testid=stale-banner]")
    assert _wait(lambda: banner.is_hidden(), 5)
    hung = service.child(" -m twin")
    hung.send_signal(signal.SIGSTOP)
    t0 = time.monotonic()
    assert _wait(lambda: banner.is_visible(), 3.0)
    assert time.monotonic() - t0 < 2.0  # within 1 s of the last state, plus the page's 0.2 s check
    assert "s old" in page.locator("#stale-age").inner_text()
    # The launcher replaces the hung twin; the banner goes once the new one streams.
    assert _wait(lambda: banner.is_hidden(), 40), service.logs()


def test_the_dashboard_shows_the_limits_the_api_serves(service, page):
    limits = service.client.get("/api/limits").json()
    page.wait_for_function("document.getElementById('p1yd-max').textContent !== ''", timeout=5000)
    assert page.inner_text("#lean-range") == f"±{limits['lean_rad'][1]:.2f}"
    assert page.inner_text("#p1yd-max") == f"{limits['p1yd_m'][1]:.2f}"
    assert page.inner_text("#remote-speed-max") == f"{limits['remote_speed_max_mps']:.1f}"
