"""Issue 15, item 1: every start and stop pattern a rider can produce keeps the robot upright.

Each case rides the closed-loop twin (MuJoCo, the controller on sensors only) through one
pattern and asserts no outrigger contact, no fall, and a peak roll inside 0.06 rad (the issue's example
budget). The patterns: starts from either standstill sign and at any throttle, starts while rolling,
stop-and-go at several rhythms, throttle reversed or let go mid-transition, a stutter, and hard
brakes from every speed, straight and in a turn.
"""

from __future__ import annotations

import itertools

import pytest

from twin import Twin
from twin.campaign.profiles import speed_holder_throttle

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

ROLL_BUDGET_RAD = 0.06  # the issue's example budget; the outriggers touch at 0.088


def hold(v_mps, steer=0.0, lean=0.0, brake=0.5):
    return lambda s: (lean, speed_holder_throttle(v_mps, s["v_ox_mps"], brake), steer)


def raw(throttle, steer=0.0, lean=0.0):
    return lambda s: (lean, throttle, steer)


def ride(segments, standstill_sign=1.0, wheel_rps=0.0, seed=0):
    tw = Twin(seed=seed)
    s = tw.reset(standstill_sign=standstill_sign)
    if wheel_rps:
        tw.data.qvel[tw.rear_wheel_dof] = wheel_rps  # rolling when the rider asks to go
    peak, modes = 0.0, set()
    for seconds, rider in segments:
        for _ in range(int(round(seconds / 0.01))):
            lean, throttle, steer = rider(s)
            tw.set_rider(lean_rad=lean, throttle=throttle, steer=steer)
            s = tw.step(0.01)
            peak = max(peak, abs(s["roll_rad"]))
            modes.add(s["mode"])
    return s, peak, modes


def assert_upright(s, peak, modes):
    assert "fallen" not in modes
    assert s["outrigger_events"] == 0, f"outrigger touched (peak roll {peak:.3f} rad)"
    assert peak < ROLL_BUDGET_RAD, f"peak roll {peak:.3f} rad"


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("throttle", [0.2, 0.5, 1.0])
def test_a_start_from_either_standstill_sign_at_any_throttle_reaches_locomotion(sign, throttle):
    s, peak, modes = ride([(1.0, raw(0.0)), (6.0, raw(throttle))], standstill_sign=sign)
    assert_upright(s, peak, modes)
    assert s["mode"] == "locomotion" and s["v_ox_mps"] > 0.3


@pytest.mark.parametrize("wheel_rps", [-3.0, -1.5, 1.5, 3.0])
def test_a_start_while_the_robot_still_rolls_forward_or_backward(wheel_rps):
    s, peak, modes = ride([(0.01, raw(0.0)), (6.0, raw(0.5))], wheel_rps=wheel_rps)
    assert_upright(s, peak, modes)
    assert s["mode"] == "locomotion"


@pytest.mark.parametrize("go_s,stop_s", list(itertools.product((0.5, 1.5, 3.0), (0.0, 0.5, 2.0))))
def test_stop_and_go_at_any_rhythm(go_s, stop_s):
    s, peak, modes = ride([(1.0, raw(0.0))] + [(go_s, hold(1.0)), (stop_s, hold(0.0))] * 4 + [(4.0, hold(0.8))])
    assert_upright(s, peak, modes)
    assert s["mode"] == "locomotion"


def test_the_issue_trace_ride_brake_wait_and_go_again_holds():
    """Issue 15's seed-102 trace: 1 m/s, brake to standstill, wait 4 s, ask for 0.5 m/s."""
    s, peak, modes = ride([(6.0, hold(1.0)), (4.0, hold(0.0)), (4.0, raw(0.0)), (6.0, hold(0.5))], seed=102)
    assert_upright(s, peak, modes)
    assert s["mode"] == "locomotion" and abs(s["v_ox_mps"] - 0.5) < 0.15


@pytest.mark.parametrize("then", [-1.0, 0.0], ids=["reversed", "let_go"])
def test_throttle_reversed_or_let_go_in_the_middle_of_a_transition(then):
    s, peak, modes = ride([(1.0, raw(0.0)), (0.4, raw(0.6)), (3.0, raw(then)), (4.0, raw(0.6))])
    assert_upright(s, peak, modes)
    assert s["mode"] == "locomotion"


def test_a_stuttering_throttle_through_the_start():
    s, peak, modes = ride([(1.0, raw(0.0))] + [(0.15, raw(0.8)), (0.15, raw(0.0))] * 10 + [(4.0, raw(0.5))])
    assert_upright(s, peak, modes)


@pytest.mark.parametrize("v_mps", [0.5, 1.0, 1.5, 2.0, 2.2])
@pytest.mark.parametrize("steer", [0.0, 0.7], ids=["straight", "in_a_turn"])
def test_a_hard_brake_from_any_speed_stops_upright_and_goes_again(v_mps, steer):
    s, peak, modes = ride([(1.0, raw(0.0)), (8.0, hold(v_mps)), (2.0, hold(v_mps, steer)), (5.0, raw(-1.0, steer)), (3.0, raw(0.5))])
    assert_upright(s, peak, modes)
    assert "standstill" in modes  # it did stop


@pytest.mark.parametrize("lean_rad", [0.1, -0.2])
def test_a_rider_leaning_at_standstill_settles_without_spinning(lean_rad):
    """The CoM shifted by the lean: the body settles over the support and the rear wheel stops.
    16 s: on the attitude estimator a -0.2 rad lean settles about 2 s later than on the IMU's own
    attitude (yaw 0.006 rad/s at 12 s, 0.0035 at 14 s): the pirouette while it settles is not
    wholly removed from the accelerometer (twin/README.md)."""
    s, peak, modes = ride([(1.0, raw(0.0)), (16.0, raw(0.0, lean=lean_rad))])
    assert modes == {"standstill"} and s["outrigger_events"] == 0
    assert abs(s["omega_r_rps"]) < 0.05 and abs(s["yaw_rate_rps"]) < 0.005


def test_after_a_stop_the_rear_wheel_comes_to_rest_instead_of_spinning_the_robot():
    # Stopped in a turn, then the steer let go (held, it turns the robot in place: tests/test_standing_turn.py).
    s, peak, modes = ride([(8.0, hold(1.0, steer=0.7)), (4.0, raw(-1.0, steer=0.7)), (14.0, raw(0.0, steer=0.0))])
    assert s["mode"] == "standstill"
    assert abs(s["omega_r_rps"]) < 0.05 and abs(s["yaw_rate_rps"]) < 0.005






