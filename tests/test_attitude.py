"""The attitude estimator (control/attitude.py, issue 12 item 2): gyro + accelerometer, right in turns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control.attitude import ComplementaryFilter, gravity_angles
from twin.campaign.profiles import speed_holder_throttle
from twin.scenarios.library import ride
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


@pytest.mark.parametrize("roll,pitch", [(0.0, 0.0), (0.05, 0.0), (-0.08, 0.02), (0.3, -0.1)])
def test_gravity_angles_invert_the_specific_force_of_a_tilted_body(roll, pitch):
    f = 9.81 * np.array([-math.sin(pitch), math.sin(roll) * math.cos(pitch), math.cos(roll) * math.cos(pitch)])
    assert gravity_angles(f) == pytest.approx((roll, pitch), abs=1e-12)


def test_the_estimate_stays_within_5_mrad_of_the_truth_through_the_ride_scenario():
    s = ride(0).series
    after_levelling = s["t"] > 1.0
    err = np.abs(s["roll_est"][after_levelling] - s["roll"][after_levelling])
    assert err.max() < 0.005, err.max()  # measured 0.0014 rad: gallop, trot, a lean turn, a steer turn, a stop


def _turn_errors(v: float):
    """The twin's estimate, and a naive tilt (no turn compensation) fed the very same samples, in the
    tightest turn a rider asks for: full steer with the lean that turns the same way."""
    tw = Twin(seed=0)
    naive = ComplementaryFilter(1.0, compensate_turns=False)
    inner = tw.controller.step

    def step(sensors, remote, dt_s, support_requested=False):
        naive.step(sensors.imu_gyro_rps, sensors.imu_accel_mps2, 0.0, 0.0, dt_s)
        return inner(sensors, remote, dt_s, support_requested)

    tw.controller.step = step
    st = tw.reset()
    ours, theirs, yaw = [], [], []
    for k in range(int(14 / 0.01)):
        t = k * 0.01
        turning = t > 6
        tw.set_rider(steer=1.0 if turning else 0.0, lean_rad=-0.3 if turning else 0.0,
                     throttle=speed_holder_throttle(v, st["v_ox_mps"], 0.5))
        st = tw.step(0.01)
        if t > 6:
            ours.append(abs(st["roll_est_rad"] - st["roll_rad"]))
            theirs.append(abs(naive.roll_rad - st["roll_rad"]))
        if t > 7:  # the turn, once the front wheel has reached its steer
            yaw.append(st["yaw_rate_rps"])
    return max(ours), max(theirs), float(np.mean(yaw))


def test_in_a_tight_turn_the_estimate_stays_within_10_mrad_where_a_naive_tilt_does_not():
    ours, naive, yaw = _turn_errors(1.0)
    assert yaw > 0.15  # a real turn: a radius under 7 m
    assert ours < 0.01, ours
    assert naive > 3 * ours  # the centripetal acceleration fools the uncompensated accelerometer


def test_the_controller_balances_on_the_estimate_by_default():
    from control.config import ControlConfig

    assert ControlConfig().attitude_source == "estimator"
    tw = Twin(seed=0)
    st = tw.reset()
    for k in range(int(12 / 0.01)):
        tw.set_rider(throttle=speed_holder_throttle(1.5 if k > 200 else 0.0, st["v_ox_mps"], 0.5))
        st = tw.step(0.01)
    assert st["mode"] == "locomotion" and st["outrigger_events"] == 0 and abs(st["roll_rad"]) < 0.02
    with pytest.raises(ValueError, match="attitude_source"):
        Twin(control=ControlConfig(attitude_source="magic"))
