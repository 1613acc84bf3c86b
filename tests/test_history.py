"""The last 10 minutes (issue 11, item 5): GET /api/history returns a window of the states the
twin published, downsampled; the dashboard's timeline scrubs back to an earlier moment (plots and
status frozen there) and returns to live; a window downloads as MCAP."""

from __future__ import annotations

import io
import json
import time

import pytest
from mcap.reader import make_reader

from server.history import History
from server.testing import launch_chromium

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)


def test_history_keeps_the_window_downsamples_and_starts_over_after_a_reset():
    h = History(seconds=2.0)  # 2 s at 100 Hz: 3 blocks of 100
    for i in range(500):
        h.add(json.dumps({"t": i * 0.01, "seq": i}).encode(), i * 0.01)
    a, b = h.span()
    assert b == pytest.approx(4.99) and 1.9 <= b - a <= 3.0  # older blocks dropped
    win = h.window(4.0, 4.5, rate_hz=10)
    assert [s["seq"] for s in win] == list(range(400, 451, 10))
    assert [s["seq"] for s in h.window(4.0, 4.47, rate_hz=10)][-2:] == [440, 447]  # ends at the moment
    assert len(h.window(4.0, 4.5)) == 51
    h.add(b'{"t": 0.0}', 0.0)  # a reset
    assert h.span() == (0.0, 0.0)


def test_the_history_api_returns_published_states_of_a_window(service):
    service.stream("/api/rider", {"throttle": 0.4}, 3.0)
    span = service.client.get("/api/history/span").json()
    assert span["t_to"] - span["t_from"] > 2.5
    t1 = span["t_to"] - 0.5
    win = service.client.get("/api/history", params={"t_from": t1 - 1.0, "t_to": t1, "rate_hz": 10}).json()
    ts = [s["t"] for s in win["states"]]
    assert 9 <= len(ts) <= 12 and all(t1 - 1.0 - 1e-9 <= t <= t1 + 1e-9 for t in ts)
    assert all(set(s) >= {"roll_rad", "v_ox_mps", "limbs"} for s in win["states"])
    whole = service.client.get("/api/history", params={"t_from": -1e9, "t_to": 1e9, "rate_hz": 100}).json()
    assert whole["t_from"] >= span["t_from"] and len(whole["states"]) <= 20001  # clamped to what is held
    assert service.client.get("/api/history", params={"t_from": 5, "t_to": 1}).json()["states"] == []
    assert service.client.get("/api/history", params={"t_from": "nan"}).status_code == 422
    r = service.client.get("/api/history.mcap", params={"t_from": t1 - 1.0, "t_to": t1})
    assert r.status_code == 200 and "attachment" in r.headers["content-disposition"]
    n = sum(1 for _ in make_reader(io.BytesIO(r.content)).iter_messages())
    assert 95 <= n <= 101
    service.client.post("/api/sim/reset", json={})


def test_dragging_the_timeline_back_5_s_shows_that_moment_and_live_returns(service):
    service.client.post("/api/sim/reset", json={"rider": True})
    time.sleep(0.5)
    with launch_chromium() as browser:
        pg = browser.new_page()
        pg.set_viewport_size({"width": 1440, "height": 1100})
        pg.goto(service.base + "/?view=0")
        pg.wait_for_selector("#online.on", timeout=20000)
        service.stream("/api/rider", {"throttle": 0.3}, 6.0)  # speeding up gently (below the governor's top speed): 5 s ago it was slower
        service.stream("/api/rider", {"throttle": 0.0}, 1.0)
        pg.wait_for_function("parseFloat(document.getElementById('timeline').max) > 6", timeout=5000)
        t_now = float(pg.get_attribute("#timeline", "max"))
        target = t_now - 5.0
        # Drag the slider's thumb: Playwright sets the value and fires `input`, as a drag does.
        pg.locator("#timeline").evaluate(
            "(el, t) => { el.value = t; el.dispatchEvent(new Event('input', { bubbles: true })); }", target)
        pg.wait_for_function("document.getElementById('timeline-t').textContent.includes('frozen')", timeout=5000)
        then = service.client.get("/api/history", params={"t_from": target - 0.06, "t_to": float(pg.input_value("#timeline")), "rate_hz": 100}).json()["states"][-1]
        want = f"{then['v_ox_mps']:+.2f} m/s"
        pg.wait_for_function(f"document.getElementById('s-vox').textContent === '{want}'", timeout=5000)
        live_v = service.state()["v_ox_mps"]
        assert abs(live_v - then["v_ox_mps"]) > 0.1  # the earlier moment differs from now
        time.sleep(1.0)
        assert pg.inner_text("#s-vox") == want  # frozen: live states do not overwrite it
        # The plots show the window that ends at that moment.
        last_plotted = pg.evaluate("plots.vox.data[0][plots.vox.data[0].length - 1]")
        assert abs(last_plotted - target) < 0.1
        assert pg.get_attribute("#download-window", "href").startswith("/api/history.mcap?")
        pg.click("#live")
        pg.wait_for_function("!document.getElementById('timeline-t').textContent.includes('frozen')", timeout=5000)
        pg.wait_for_function(f"document.getElementById('s-vox').textContent !== '{want}'", timeout=5000)
        pg.close()
    service.client.post("/api/sim/reset", json={})
