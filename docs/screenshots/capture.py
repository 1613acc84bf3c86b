"""Regenerate docs/screenshots/dashboard.png: the dashboard, 3D view embedded, during a healthy ride.

    .venv/bin/python docs/screenshots/capture.py

Starts the whole service (server.testing.Service) and Debian's chromium, rides with the
mouse on the joystick (full throttle to a gallop, then a gentle left turn), and saves the page.
"""

from __future__ import annotations

import time
from pathlib import Path

from server.testing import Service, launch_chromium

OUT = Path(__file__).resolve().parent / "dashboard.png"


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
            box = page.locator("[data-testid=joystick]").bounding_box()
            x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
            page.mouse.move(x, y)
            page.mouse.down()
            page.mouse.move(x, y - 90, steps=3)  # full throttle: trot, then gallop
            end = time.monotonic() + 30
            while s.state()["v_ox_mps"] < 1.9 and time.monotonic() < end:
                time.sleep(0.1)
            page.mouse.move(x - 30, y - 85, steps=3)  # a gentle left turn at speed
            time.sleep(5.0)
            state = s.state()
            page.screenshot(path=str(OUT))
            page.mouse.up()
            print(f"saved {OUT}: V_ox {state['v_ox_mps']:.2f} m/s, gait {state['gait']}, "
                  f"roll {state['roll_rad']:+.3f} rad, outrigger contacts {state['outrigger_events']}")
    finally:
        s.stop()
    return OUT


if __name__ == "__main__":
    main()
