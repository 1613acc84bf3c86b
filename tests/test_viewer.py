"""The 3D view: scene building without a browser, and the page in a real headless Chromium."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
import viser

from server.testing import launch_chromium
from server.testing import Service, free_port
from twin.model import load_model
from twin.model_export import export_model
from twin import Twin
from web_panels.scene import STANCE_RGB, SWING_RGB, RobotScene, foot_colour, phase_dials_svg


@pytest.fixture(scope="module")
def viser_server():
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield server
    server.stop()


@pytest.mark.parametrize("terrain", ["flat", "cable_ramp"])
def test_every_geom_of_the_model_gets_a_scene_node(viser_server, terrain):
    model = export_model(load_model(terrain=terrain))
    scene = RobotScene(viser_server, model, root=f"/test_{terrain}")
    assert set(scene.geom_nodes) == {g["id"] for g in model["geoms"]}
    assert set(scene.body_frames) == {b["id"] for b in model["bodies"][1:]}
    names = {g["name"] for g in model["geoms"]}
    assert {"front_tyre", "rear_tyre", "head", "rider_torso", "outrigger_left", "lf_upper", "lh_shank"} <= names
    scene.remove()


def test_scene_update_poses_bodies_like_the_state_says(viser_server):
    tw = Twin()
    tw.set_rider(throttle=0.5)
    state = tw.step(2.0)
    model = export_model(tw.model)
    scene = RobotScene(viser_server, model, root="/test_pose")
    scene.update(state)
    torso = next(b["id"] for b in model["bodies"] if b["name"] == "torso")
    assert np.allclose(scene.body_frames[torso].position, state["base"]["pos_m"], atol=1e-6)
    rear = next(b["id"] for b in model["bodies"] if b["name"] == "rear_wheel")
    import mujoco

    mujoco.mj_kinematics(tw.model, tw.data)  # xpos is one step old after mj_step
    assert np.allclose(scene.body_frames[rear].position, tw.data.xpos[rear], atol=1e-6)
    scene.remove()


def test_feet_are_coloured_by_the_stance_flags(viser_server):
    tw = Twin()
    state = tw.step(0.1)
    scene = RobotScene(viser_server, export_model(tw.model), root="/test_feet")
    for pattern in ((True, False, False, True), (False, True, True, False)):
        for j, st in zip(("LF", "RF", "LH", "RH"), pattern):
            state["limbs"][j]["stance"] = st
        scene.update(state)
        for j, st in zip(("LF", "RF", "LH", "RH"), pattern):
            assert tuple(scene.foot_nodes[j].color) == (STANCE_RGB if st else SWING_RGB)
    assert foot_colour(True) != foot_colour(False)
    svg = phase_dials_svg(state)
    assert svg.count("<circle") == 4 and all(j in svg for j in ("LF", "RF", "LH", "RH"))
    scene.remove()


def test_the_view_renders_the_robot_in_headless_chromium(artifacts_dir):
    service = Service(viewer=True)
    try:
        service.wait_online()
        url = service.viewer_url()
        assert url, service.logs()
        with launch_chromium() as browser:
            page = browser.new_page()
            page.goto(url)
            page.wait_for_selector("canvas", timeout=30000)
            page.get_by_text("standstill").first.wait_for(timeout=30000)
            time.sleep(6.0)  # let the scene arrive and render
            path = artifacts_dir / "viewer.png"
            page.screenshot(path=str(path))
        from PIL import Image

        img = np.asarray(Image.open(path).convert("RGB"))
        centre = img[200:600, 340:940].reshape(-1, 3) // 16
        colours = {tuple(c) for c in centre}
        assert len(colours) > 40, len(colours)  # robot, rider, wheels, shading, grid
        r, g, b = (img[..., k].astype(int) for k in range(3))
        red = np.mean((r > g + 60) & (r > b + 60))
        assert red > 0.01, red  # the red body is on screen
    finally:
        assert service.stop() < 5.0


@pytest.fixture
def view():
    """A fresh service with the 3D view open in Chromium, showing the standing robot."""
    service = Service(viewer=True)
    try:
        service.wait_online()
        url = service.viewer_url()
        with launch_chromium() as browser:
            page = browser.new_page()
            page.goto(url)
            page.get_by_text("standstill").first.wait_for(timeout=30000)
            yield service, page
    finally:
        assert service.stop() < 5.0


def test_the_view_says_twin_offline_and_recovers_by_itself(view):
    service, page = view
    service.child(" -m twin").kill()
    page.get_by_text("Twin offline").first.wait_for(timeout=10000)
    # The launcher restarts the twin; the view comes back without a reload.
    page.get_by_text("standstill").first.wait_for(timeout=40000)
    assert page.get_by_text("Twin offline").count() == 0


def test_the_view_says_fallen_after_a_capsize_and_standstill_after_the_reset(view):
    service, page = view
    r = service.client.post("/api/sim/push", json={"force_n": [0, 2000, 0], "duration_s": 1.0})
    assert r.status_code == 200, r.text
    page.get_by_text("FALLEN").first.wait_for(timeout=15000)
    assert service.state()["mode"] == "fallen"
    service.client.post("/api/sim/reset", json={})
    page.get_by_text("standstill").first.wait_for(timeout=15000)
    assert page.get_by_text("FALLEN").count() == 0


def test_the_view_notices_a_hung_twin_as_stale_and_recovers_when_it_is_replaced(view):
    """A SIGSTOPped twin keeps its liveliness token; the view goes by the state's age (its banner
    says "State stale" for the second before the launcher replaces the twin; the log says so too)."""
    import signal

    service, page = view
    service.child(" -m twin").send_signal(signal.SIGSTOP)
    end = time.monotonic() + 5.0
    while "viewer: state stale" not in service.logs() and time.monotonic() < end:
        time.sleep(0.05)
    assert "viewer: state stale" in service.logs()
    page.get_by_text("standstill").first.wait_for(timeout=40000)  # the launcher's replacement


def test_dragging_the_dashboards_timeline_moves_the_view_to_that_moment_and_live_returns_it(view):
    """The robot standing at the start, shown while it is riding at speed; Live brings the ride back."""
    service, viewer_page = view
    service.client.post("/api/sim/reset", json={})
    time.sleep(1.0)
    t_standing = service.state()["t"]
    service.stream("/api/rider", {"throttle": 0.7}, seconds=6.0)
    live = service.state()
    assert live["mode"] == "locomotion" and live["v_ox_mps"] > 0.5
    dash = viewer_page.context.new_page()  # the dashboard beside the view, in the same browser
    dash.goto(service.base + "/?view=0")
    dash.wait_for_selector("#online.on", timeout=20000)
    dash.wait_for_function(f"parseFloat(document.getElementById('timeline').max) > {live['t'] - 1.0}")
    # Drag: the range set to the moment it stood, as a pointer drag sets it (an input event).
    dash.eval_on_selector("#timeline", f"(e) => {{ e.value = {t_standing:.2f}; e.dispatchEvent(new Event('input')); }}")
    viewer_page.get_by_text(f"history t = {t_standing:.2f} s").first.wait_for(timeout=10000)
    viewer_page.get_by_text("standstill").first.wait_for(timeout=5000)  # the mode then, not the ride's
    shown = re.search(r"V_ox\s+(-?\d+\.\d+) m/s", viewer_page.inner_text("body"))
    assert shown and abs(float(shown.group(1))) < 0.1, shown  # standing then, riding now
    service.stream("/api/rider", {"throttle": 0.7}, seconds=1.0)  # still riding meanwhile
    assert service.state()["mode"] == "locomotion"
    assert viewer_page.get_by_text("history t =").count() > 0
    dash.click("#live")
    viewer_page.get_by_text("locomotion").first.wait_for(timeout=10000)
    time.sleep(1.0)
    assert viewer_page.get_by_text("history t =").count() == 0
    dash.close()
