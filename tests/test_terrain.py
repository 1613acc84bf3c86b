"""Inclined roads (twin/terrain.py) and the cant and slope scenarios (issue 12, item 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twin import terrain
from twin.scenarios import run_scenario
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


@pytest.mark.parametrize("name,angle", [("cross_slope", 0.035), ("cross_slope", -0.05), ("slope", 0.05), ("slope", -0.052)])
def test_gravity_tilts_with_the_road_and_the_imu_reads_attitude_against_gravity(name, angle):
    g = terrain.gravity(name, angle)
    assert np.linalg.norm(g) == pytest.approx(terrain.G_MPS2)
    q = terrain.gravity_tilt_quat(g)
    w, x, y, z = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(r @ (g / np.linalg.norm(g)), [0.0, 0.0, -1.0], atol=1e-12)
    assert 2 * math.acos(min(1.0, w)) == pytest.approx(abs(angle), rel=1e-9)


def test_a_cant_shows_in_the_model_and_the_sensors_but_not_on_the_flat():
    tw = Twin(terrain="cross_slope", terrain_angle_rad=0.035)
    np.testing.assert_allclose(tw.model.opt.gravity, terrain.gravity("cross_slope", 0.035))
    tw.step(1.5)  # the attitude estimator starts 0.1 s after a reset and has levelled by 1.1 s
    # Upright to the road is 0.035 rad off gravity: the controller sees that, the state's truth does not.
    assert tw.controller.t["roll_rad"] == pytest.approx(tw.state()["roll_rad"] + 0.035, abs=2e-3)
    flat = Twin()
    assert flat.backend.sensors._tilt is None
    with pytest.raises(ValueError, match="terrain_angle_rad"):
        Twin(terrain="flat", terrain_angle_rad=0.1)
    with pytest.raises(ValueError, match="terrain_angle_rad"):
        Twin(terrain="slope", terrain_angle_rad=0.5)


@pytest.fixture(scope="module")
def cant_result():
    return run_scenario("cant")


def test_the_cant_is_ridden_by_all_three_controllers_without_contact(cant_result):
    assert cant_result.passed, cant_result.checks
    for label in ("base model + VEF (paper)", "base model, no VEF", "front_rear (ours)"):
        m = cant_result.metrics[f"{label} | cross_slope"]
        assert m["outrigger_events"] == 0 and m["final_mode"] == "locomotion"
        assert m["mean_roll_rad"] == pytest.approx(-0.035, abs=0.01)  # upright to gravity, 2 deg off the road


def test_on_the_cant_with_the_tilt_known_the_protected_paper_law_holds_the_line(cant_result):
    # Standing on the cant the robot yaws enough for the road filter to measure the tilt
    # (control/road.py); with it off the roll bound, the paper's law holds a straight line on the
    # cant, with the VEF and without, as on the flat (docs/CANT.md).
    m = cant_result.metrics
    vef, no_vef = m["base model + VEF (paper) | cross_slope"], m["base model, no VEF | cross_slope"]
    assert vef["rms_delta_r_rad"] == pytest.approx(no_vef["rms_delta_r_rad"], rel=0.2)
    for run in (vef, no_vef):
        assert abs(run["lateral_drift_m"]) < 0.1 and abs(run["heading_drift_rad"]) < 0.02, run
    assert vef["outrigger_events"] == 0 and no_vef["outrigger_events"] == 0
    for label in ("base model + VEF (paper)", "base model, no VEF", "front_rear (ours)"):
        flat = m[f"{label} | flat"]
        assert abs(flat["lateral_drift_m"]) < 0.2 and abs(flat["heading_drift_rad"]) < 0.02  # the flat road holds the line


def test_the_slope_scenario_starts_rides_and_stops_up_and_down():
    r = run_scenario("slope")
    assert r.passed, r.checks
    up, down = r.metrics["uphill"], r.metrics["downhill"]
    assert up["mean_v_ox_riding_mps"] < down["mean_v_ox_riding_mps"]  # the same grip holds less speed uphill
