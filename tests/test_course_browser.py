"""Racing a course in the dashboard: picked, started and ridden with the keyboard only, in a real
headless Chromium against the whole service; the lap timer, gates and summary agree with the twin."""

from __future__ import annotations

import json
import re
import time

import pytest

from server.testing import Service, launch_chromium, wait_for
from twin import courses


@pytest.fixture(scope="module")
def service():
    s = Service()
    try:
        s.wait_online()
        yield s
    finally:
        assert s.stop() < 5.0


_wait = wait_for  # server/testing.py


STOPPING_M = 1.0  # the robot's stop under the keyboard's brake from the 1.2 m/s the governor holds with a rider


def test_a_keyboard_lap_of_the_stop_box_shows_the_timer_gates_and_summary(service):
    with launch_chromium() as browser:
        page = browser.new_page()
        page.goto(service.base + "/?view=0")
        page.wait_for_selector("#online.on", timeout=20000)
        page.wait_for_function("document.querySelectorAll('#course-pick option').length === 5")
        # Keyboard only: focus the picker, choose the stop box with the arrow keys, Tab to Start, Enter.
        page.focus("#course-pick")
        for _ in range(4):
            page.keyboard.press("ArrowDown")
        assert page.eval_on_selector("#course-pick", "e => e.value") == "stop_box"
        assert "2 m box" in page.text_content("#course-about")
        page.keyboard.press("Tab")
        assert page.evaluate("document.activeElement.id") == "course-start"
        page.keyboard.press("Enter")
        assert _wait(lambda: service.client.get("/api/course").json().get("course") == "stop_box", 5.0)
        # The focus moves when the start's answer reaches the page, which may be after the twin has it.
        assert _wait(lambda: page.evaluate("document.activeElement.id") == "joystick", 5.0)  # the arrow keys drive from here
        assert _wait(lambda: page.text_content("#lap-gates") == "0/1", 5.0)
        # The scripted ride: hold ↑ until the box is near, then ↓ until the robot stands still,
        # tapping ← or → as a rider does to keep to the line y = 0 (the box is 1 m either side).
        steering = {"key": None}

        def keep_to_the_line():
            s = service.state()
            y, yaw = s["base"]["pos_m"][1], s["yaw_rad"]
            want = None
            if s["v_ox_mps"] > 0.3 and abs(y) > 0.2:
                want = "ArrowRight" if y > 0 and yaw > -0.05 else "ArrowLeft" if y < 0 and yaw < 0.05 else None
            if want != steering["key"]:
                if steering["key"]:
                    page.keyboard.up(steering["key"])
                if want:
                    page.keyboard.down(want)
                steering["key"] = want
            time.sleep(0.05)
            return s

        page.keyboard.down("ArrowUp")
        deadline = time.monotonic() + 60.0
        # Brake a stopping distance before the box's middle: a rider aiming at
        # the box's near edge stops short of it whenever the approach is a little slower.
        box = courses.load("stop_box").stop_box
        brake_at_m = 0.5 * (box.x_min_m + box.x_max_m) - STOPPING_M
        while time.monotonic() < deadline and keep_to_the_line()["base"]["pos_m"][0] < brake_at_m:
            pass
        page.keyboard.up("ArrowUp")
        assert page.text_content("#lap-gates") == "1/1"  # the approach gate at 10 m, passed on the way
        page.keyboard.down("ArrowDown")
        while time.monotonic() < deadline and keep_to_the_line()["v_ox_mps"] > 0.03:
            pass
        if steering["key"]:
            page.keyboard.up(steering["key"])
        page.keyboard.up("ArrowDown")
        assert _wait(lambda: not page.is_hidden("#lap-summary"), 10.0), service.client.get("/api/course").json()
        st = service.client.get("/api/course").json()
        # The whole lap record on a failure (pytest shortens a dict): which of box, gates, street missed.
        assert st["finished"] and st["completed"] and st["stopped_in_box"], "lap record: " + json.dumps(st)
        summary = page.text_content("#lap-summary")
        assert f"finished in {st['lap_time_s']:.1f} s" in summary and "1/1 gates" in summary
        assert "0 cones touched" in summary and "stopped in the box" in summary and "model riders' median" in summary
        assert page.text_content("#lap-time") == f"{st['lap_time_s']:.1f} s (finished)"
        assert page.text_content("#lap-cones") == "0"
        # The best time is kept in this browser, per course.
        assert float(page.evaluate("localStorage.getItem('koraidon-best-stop_box')")) == pytest.approx(st["lap_time_s"])
        assert re.fullmatch(r"\d+\.\d s", page.text_content("#lap-best"))
        # Leave course mode from the keyboard too.
        page.focus("#course-stop")
        page.keyboard.press("Enter")
        assert _wait(lambda: service.client.get("/api/course").json().get("course") is None, 5.0)
        assert _wait(lambda: page.text_content("#lap-time") == "–", 3.0)
