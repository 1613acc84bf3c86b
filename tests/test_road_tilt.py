"""The road's cross tilt from the IMU's pitch (control/road.py), and the outriggers' clearance the
protected controller bounds with it (control/governor.py, docs/governor.md "The road's tilt")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control.config import RoadConfig
from control.locomotion import v_ox, v_ox_dot
from control.road import RoadTilt
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

DT_S = 0.002


def synthetic_ride(gradient, yaw_rate_of_t, seconds: float, p0_rad: float = 0.004, noise_rad: float = 0.0, seed: int = 0):
    """The filter fed the pitch a chassis on a plane of this gradient (world frame) would read, at the
    heading the yaw rate gives; returns (filter, true cross tilt at the end)."""
    rng = np.random.default_rng(seed)
    road, psi = RoadTilt(RoadConfig()), 0.0
    for k in range(int(seconds / DT_S)):
        r = yaw_rate_of_t(k * DT_S)
        psi += r * DT_S
        pitch = p0_rad - (gradient[0] * math.cos(psi) + gradient[1] * math.sin(psi)) + noise_rad * rng.standard_normal()
        road.step(r, pitch, DT_S)
    return road, -gradient[0] * math.sin(psi) + gradient[1] * math.cos(psi)


def test_before_the_robot_has_turned_the_cross_tilt_stays_at_its_prior_zero():
    """Straight ahead the pitch sees only the slope along the heading: the cross slope is unobserved,
    and the governor is told none of it."""
    road, truth = synthetic_ride((0.02, 0.03), lambda t: 0.0, 20.0)
    assert truth == pytest.approx(0.03)
    assert abs(road.cross_tilt_rad) < 0.003
    assert road.cross_tilt_std_rad > 0.03 and road.bound_tilt_rad == 0.0


@pytest.mark.parametrize("gradient", [(0.0, 0.035), (0.02, -0.015), (-0.03, 0.0)])
def test_once_the_robot_has_turned_the_cross_tilt_is_the_roads(gradient):
    """A half turn each way (0.3 rad/s for 5 s) through a pitch with the estimator's typical error
    (0.002 rad, white): the plane is found, and the governor takes off all but its deviation."""
    road, truth = synthetic_ride(gradient, lambda t: 0.3 if (t % 20.0) < 5.0 else (-0.3 if 10.0 <= (t % 20.0) < 15.0 else 0.0),
                                 60.0, noise_rad=0.002, seed=1)
    assert road.cross_tilt_rad == pytest.approx(truth, abs=0.002)
    assert road.cross_tilt_std_rad < 0.004
    assert abs(road.bound_tilt_rad) <= abs(road.cross_tilt_rad) and road.bound_tilt_rad * truth >= 0.0


def test_v_ox_dot_is_the_time_derivative_of_v_ox_with_the_steers_term():
    r, w, wd, d, dd = 0.2, 3.0, 1.5, 0.5, -1.2
    h = 1e-6
    numeric = (v_ox(r, w + wd * h, d + dd * h) - v_ox(r, w, d)) / h
    assert v_ox_dot(r, w, wd, d, dd) == pytest.approx(numeric, rel=1e-4)
    assert abs(v_ox_dot(r, w, wd, d, dd) - v_ox(r, wd, d)) > 0.1  # the steer's term is not small here


def cross_slope_ride(angle_rad: float, seconds: float = 30.0):
    """A 90 kg rider starts, turns one way then the other with full steer and lean, on a road rising to
    the left by angle_rad. Yields (state, controller) at 10 Hz."""
    tw = Twin(terrain="cross_slope" if angle_rad else "flat", terrain_angle_rad=angle_rad or None, rider_mass_kg=90.0, seed=3)
    c = tw.controller
    plan = [(3.0, {}), (5.0, dict(throttle=1.0)), (8.0, dict(throttle=1.0, steer=1.0, lean_rad=0.2)),
            (seconds - 16.0, dict(throttle=0.6, steer=-1.0, lean_rad=-0.2))]
    for duration, rider in plan:
        tw.set_rider(**rider)
        for _ in range(int(round(duration / 0.1))):
            yield tw.step(0.1), c


def test_on_a_cross_slope_the_controller_finds_the_tilt_the_outriggers_see():
    """Truth: the estimator's roll (against gravity) less the state's roll (against the road). Once the
    robot has turned (from 8 s) the governor's tilt never exceeds the truth by more than the filter's
    own deviation (it lags as the heading sweeps the tilt through 0), and is at least half of it
    wherever the tilt across is over 0.015 rad (60-80 % measured: it is short of the filter's
    estimate by one deviation, 3-6 mrad). The state publishes it."""
    seen = 0
    for s, c in cross_slope_ride(0.035):
        if s["t"] >= 8.0:
            truth, told = c.roll_est_rad - s["roll_rad"], c.road.bound_tilt_rad
            std = c.road.cross_tilt_std_rad
            assert abs(told) <= abs(truth) + std and (told * truth >= 0.0 or abs(told) <= std), (s["t"], told, truth)
            if abs(truth) > 0.015:
                seen += 1
                assert abs(told) >= 0.5 * abs(truth), (s["t"], told, truth)
            assert s["envelope"]["road_tilt_rad"] == pytest.approx(told, abs=1e-9)
    assert seen >= 20


def test_on_the_flat_the_tilt_stays_near_zero():
    """Hard turns leave a few mrad of error in the pitch for a second (0.006 rad after a rear steer swung
    at 5 rad/s), which a slight heading change could read as a slope: the governor is told little of it."""
    assert max(abs(c.road.bound_tilt_rad) for s, c in cross_slope_ride(0.0)) < 0.003


def test_the_pitch_estimate_holds_through_a_start_on_a_cross_slope():
    """The rear steer swinging from sideways to ahead changes V_ox by its own term (v_ox_dot): left out
    of the accelerometer's compensation, it tilted the pitch estimate by 0.02 rad in a start, which the
    road's filter then took for a slope."""
    worst = 0.0
    for s, c in cross_slope_ride(0.035, seconds=16.0):
        if c.attitude.levelled:
            # On a plane rising to +y by a, a chassis at heading psi pitches by -a sin(psi) against gravity.
            expected = -math.atan(math.tan(0.035) * math.sin(s["yaw_rad"])) + s["pitch_rad"]
            worst = max(worst, abs(c.attitude.pitch_rad - expected))
    assert worst < 0.008, worst
