"""Regenerate docs/screenshots/dashboard.png: the dashboard, 3D view embedded, during a healthy ride,
docs/screenshots/timeline.png: the timeline dragged back to an earlier moment of a ride, and
docs/screenshots/course.png and viewer.png: the dashboard and the 3D view during a slalom lap.

    .venv/bin/python docs/screenshots/capture.py [timeline | course]

Starts the whole service (server.testing.Service) and Debian's chromium, rides with the
mouse on the joystick (full throttle to the governor's top speed, then a left turn with the
lean that turns left), and saves the page.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

from server.testing import Service, launch_chromium

OUT = Path(__file__).resolve().parent / "dashboard.png"
OUT_TIMELINE = Path(__file__).resolve().parent / "timeline.png"
OUT_COURSE = Path(__file__).resolve().parent / "course.png"
OUT_VIEWER = Path(__file__).resolve().parent / "viewer.png"


def _dismiss_webgl_notice(page) -> None:
    """Close viser's "Software WebGL rendering detected" notice (headless chromium has no GPU), as a
    visitor would with its close button, so that it does not cover the 3D view in the picture."""
    for frame in page.frames:
        for button in frame.locator("[class*=Notification] button").all():
            try:
                # The button's own click event: a pointer click waits for the frame, which software
                # WebGL keeps busy, and timed out on a loaded machine.
                button.dispatch_event("click", timeout=2000)
            except Exception:  # noqa: BLE001 - a notice that went away by itself
                pass


def main() -> Path:
    s = Service(viewer=True)
    try:
        s.wait_online()
        with launch_chromium() as browser:
            page = browser.new_page()
            page.set_viewport_size({"width": 1440, "height": 1000})
            page.goto(s.base + "/")
            page.wait_for_selector("#online.on", timeout=30000)
            time.sleep(4.0)  # the embedded view builds its scene
            _dismiss_webgl_notice(page)
            box = page.locator("[data-testid=joystick]").bounding_box()
            x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
            page.mouse.move(x, y)
            page.mouse.down()
            page.mouse.move(x, y - 90, steps=3)  # full throttle: a trot at the governor's top speed
            end = time.monotonic() + 30
            while s.state()["v_ox_mps"] < 0.9 and time.monotonic() < end:
                time.sleep(0.1)
            time.sleep(3.0)
            page.locator("[data-testid=lean]").fill("-0.2")  # the lean that turns left, and the grip's steer
            page.mouse.move(x - 60, y - 80, steps=3)
            time.sleep(5.0)
            state = s.state()
            page.screenshot(path=str(OUT))
            page.mouse.up()
            print(f"saved {OUT}: {state['controller']}, V_ox {state['v_ox_mps']:.2f} m/s, gait {state['gait']}, "
                  f"yaw {state['yaw_rate_rps']:+.3f} rad/s, roll {state['roll_rad']:+.3f} rad, "
                  f"limited {state['envelope']['limited']}, speed limit {state['envelope']['speed_limit_mps']:.2f} m/s, "
                  f"outrigger contacts {state['outrigger_events']}")
    finally:
        s.stop()
    return OUT


def timeline() -> Path:
    """Ride (speed up, a turn, a brake), then drag the timeline back 8 s: the frozen moment."""
    s = Service()
    try:
        s.wait_online()
        with launch_chromium() as browser:
            page = browser.new_page()
            page.set_viewport_size({"width": 1440, "height": 1200})
            page.goto(s.base + "/?view=0")
            page.wait_for_selector("#online.on", timeout=30000)
            s.stream("/api/rider", {"throttle": 0.8}, 8.0)
            s.stream("/api/rider", {"throttle": 0.3, "steer": 0.5}, 4.0)
            s.stream("/api/rider", {"throttle": -0.6}, 5.0)
            page.wait_for_timeout(1200)
            t = float(page.get_attribute("#timeline", "max")) - 8.0
            page.locator("#timeline").evaluate(
                "(el, t) => { el.value = t; el.dispatchEvent(new Event('input', { bubbles: true })); }", t)
            page.wait_for_timeout(1500)
            page.locator("#plots").screenshot(path=str(OUT_TIMELINE))
            print(f"saved {OUT_TIMELINE}: frozen at t = {t:.2f} s")
    finally:
        s.stop()
    return OUT_TIMELINE


class _RestRider:
    """The model rider of twin/courses/rider.py riding the service over REST (a script, not leased)."""

    def __init__(self, service) -> None:
        self.s = service

    def set_rider(self, lean_rad: float, throttle: float, steer: float) -> None:
        self.s.client.post("/api/rider", json={"lean_rad": lean_rad, "throttle": throttle, "steer": steer})


def course() -> tuple[Path, Path]:
    """The slalom started from the dashboard's Course panel, ridden by a model rider, 30 s in."""
    from twin.courses import load
    from twin.courses.rider import CourseRider, RiderTraits

    s = Service(viewer=True)
    try:
        s.wait_online()
        with launch_chromium() as browser:
            page = browser.new_page()
            page.set_viewport_size({"width": 1440, "height": 1100})
            page.goto(s.base + "/")
            page.wait_for_selector("#online.on", timeout=30000)
            time.sleep(4.0)
            _dismiss_webgl_notice(page)
            page.select_option("#course-pick", "slalom")
            page.click("#course-start")
            time.sleep(1.0)
            slalom = load("slalom")
            rider = CourseRider(_RestRider(s), slalom, RiderTraits.draw(3, slalom), dt_s=0.05)
            done = threading.Event()

            def ride() -> None:  # its own thread: the pages' loading must not stop the rider (the watchdog would brake)
                while not done.is_set():
                    rider(s.state())
                    time.sleep(0.05)

            threading.Thread(target=ride, daemon=True).start()
            lap = lambda: s.client.get("/api/course").json()  # noqa: E731
            end = time.monotonic() + 60.0
            while time.monotonic() < end and lap().get("gates_passed", 0) < 3:
                time.sleep(0.1)
            time.sleep(1.5)  # a little past the third gate
            at_shot = lap()
            page.screenshot(path=str(OUT_COURSE))
            page.close()  # one software-WebGL page at a time
            view = browser.new_page()
            view.set_viewport_size({"width": 1280, "height": 800})
            view.goto(s.viewer_url())
            view.get_by_text("locomotion").first.wait_for(timeout=30000)
            time.sleep(3.0)
            _dismiss_webgl_notice(view)
            time.sleep(1.0)
            view.screenshot(path=str(OUT_VIEWER))
            done.set()
            lap = at_shot
            print(f"saved {OUT_COURSE} and {OUT_VIEWER}: lap {lap['lap_t_s']:.1f} s, gates {lap['gates_passed']}/{lap['gates_total']}, "
                  f"cones {lap['cones_touched']}")
    finally:
        s.stop()
    return OUT_COURSE, OUT_VIEWER


if __name__ == "__main__":
    import sys

    {"timeline": timeline, "course": course}.get(sys.argv[1] if sys.argv[1:] else "", main)()
