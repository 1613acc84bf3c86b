"""Issue 15, item 1: every start and stop pattern a rider can produce keeps the robot upright.

Each case rides the closed-loop twin (MuJoCo, the controller on sensors only) through one
pattern and asserts no outrigger contact, no fall, and a peak roll inside 0.06 rad (the issue's example
budget; the envelope's own is 0.055 rad). The patterns are those that fell before (issue 15's trace of seed 102
among them): starts from either standstill sign and at any throttle, starts while rolling,
stop-and-go at several rhythms, throttle reversed or let go mid-transition, a stutter, and hard
brakes from every speed, straight and in a turn.
"""

from __future__ import annotations

import itertools

import pytest

from ablations import controller_without

from twin import Twin
from twin.campaign.profiles import speed_holder_throttle
from twin.campaign.ride import ride_seed, run_ride

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

ROLL_BUDGET_RAD = 0.06  # the issue's example budget (the envelope's own is 0.62 x 0.088 = 0.055 rad); the outriggers touch at 0.088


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
    """The CoM shifted by the lean: the body settles over the support and the rear wheel stops."""
    s, peak, modes = ride([(1.0, raw(0.0)), (12.0, raw(0.0, lean=lean_rad))])
    assert modes == {"standstill"} and s["outrigger_events"] == 0
    assert abs(s["omega_r_rps"]) < 0.05 and abs(s["yaw_rate_rps"]) < 0.005


def test_after_a_stop_the_rear_wheel_comes_to_rest_instead_of_spinning_the_robot():
    s, peak, modes = ride([(8.0, hold(1.0, steer=0.7)), (4.0, raw(-1.0, steer=0.7)), (14.0, raw(0.0, steer=0.7))])
    assert s["mode"] == "standstill"
    assert abs(s["omega_r_rps"]) < 0.05 and abs(s["yaw_rate_rps"]) < 0.005


def test_a_start_waits_for_a_spinning_standstill_to_slow_down():
    """Campaign ride aggressive #1 (fifth session): a hard stop from a leaned turn at 2 m/s ended in
    standstill with the rear wheel driving sideways at 2 m/s, the robot pirouetting at 1.3 rad/s
    with P1y and the DCM near zero; full throttle started it, the spin's wheel speed became forward
    speed at once and the robot capsized 0.4 s later. With the start held until the yaw rate is
    below ModeConfig.start_yaw_rate_max_rps it waits in standstill instead. (The clamp drive is
    off in both rides, and so is the roll brake, so that the ride reaches that stop as it did then.)"""
    seed = ride_seed("aggressive", 1)
    fell = run_ride("aggressive", seed, 20.0, keep_trace="never", control=controller_without())
    assert fell["capsized"] and 16.0 < fell["fallen_t"] < 17.0
    waited = run_ride("aggressive", seed, 20.0, keep_trace="never", control=controller_without(yaw_wait=False))
    assert not waited["capsized"]


def test_a_start_waits_until_the_spins_pull_at_the_handover_is_below_a_full_lean():
    """Campaign ride aggressive #9 (eighth session): full throttle and full steer 1.4 s into the ride,
    the robot still turning at 0.27 rad/s from the first lean. The start waited only for 0.4 rad/s
    (r^2 L_r): it handed over to locomotion at 0.44 m/s with the rear steer at 0.89 rad, the spin's
    pull V_ox r (0.15 m/s^2, more than a full lean's 0.096) threw the body outward, the steer met
    its clamp and the robot capsized. Waiting for 0.2 rad/s (0.096 / 0.5 m/s) it starts 1.5 s later
    and rides the first 8 s without touching an outrigger."""
    seed = ride_seed("aggressive", 9)
    early = run_ride("aggressive", seed, 8.0, keep_trace="never", control=controller_without(
        clamp_drive=False, yaw_wait=False, roll_brake=False, spin_limit=False, steer_rate=False, lean_room=False))
    assert early["capsized"] and early["first_contact_t"] < 3.0
    now = run_ride("aggressive", seed, 8.0, keep_trace="never")
    assert not now["capsized"] and now["first_contact_t"] is None


def test_a_start_from_inside_a_transition_waits_as_a_start_from_standstill_does():
    """Campaign ride aggressive #131 (eighth session's capsize, at 38.07 s): a hard stop at a crawl
    rolled the robot onto its outrigger; full throttle came back while the stop still swept the rear
    wheel, and the start went at once (the wait held only a start from standstill), spinning at
    0.35 rad/s with the wheel at 1.5 rad; on the outrigger the lifted rear wheel then read as a stall
    every other tick and the mode flipped between locomotion and the transition until the robot
    rolled over. With a restart that waits like a start from standstill the ride goes on."""
    seed = ride_seed("aggressive", 131)
    fell = run_ride("aggressive", seed, 39.0, keep_trace="never", control=controller_without(
        clamp_drive=False, yaw_wait=False, roll_brake=False, spin_limit=False, steer_rate=False, lean_room=False,
        still_start=False))
    assert fell["capsized"] and fell["fallen_t"] == pytest.approx(38.07, abs=0.01)
    now = run_ride("aggressive", seed, 45.0, keep_trace="never")
    assert not now["capsized"]
