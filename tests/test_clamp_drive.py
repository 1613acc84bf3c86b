"""The drive takes over from the rear steer (ours, issue 15; control/README.md, "Additions for
riders"): at the 0.9 rad clamp it delivers Eq. (u_run)'s V_ry_dot at a crawl and brakes faster;
a roll past the budget and still growing brakes. Each addition against the campaign rides it
was made for, with the additions of this test's name taken out (tests/ablations.py)."""

from __future__ import annotations

import math

import pytest

from control import locomotion
from ablations import controller_without
from control.config import BalanceConfig, ControlConfig
from twin.campaign.ride import ride_seed, run_ride

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

M_Y_R_KGM = 28.0  # m_y,rear R_r of the robot, about 186 kg x 0.15 m


@pytest.mark.parametrize("delta_r", [0.9, -0.9, 0.6])
@pytest.mark.parametrize("u", [3.0, -3.0])
def test_the_clamp_torque_realises_the_laws_v_ry_dot_through_the_wheel(delta_r, u):
    tau = locomotion.clamp_drive_torque(u, delta_r, M_Y_R_KGM, lateral_authority_min=0.5)
    # The torque accelerates the contact along the wheel at tau / (m_y R_r); its sideways part is V_ry_dot.
    assert (tau / M_Y_R_KGM) * math.sin(delta_r) == pytest.approx(u)
    # Rolling forward with the wheel at +0.9 rad, more V_ry takes more speed, not a brake.
    assert (tau > 0) == (u * delta_r > 0)


def test_the_clamp_torque_keeps_its_lateral_authority_bounded_near_straight():
    tau = locomotion.clamp_drive_torque(1.0, 0.01, M_Y_R_KGM, lateral_authority_min=0.5)
    assert tau == pytest.approx(M_Y_R_KGM / 0.5)


def test_the_clamp_drive_is_whole_at_a_crawl_and_gone_at_speed():
    b = BalanceConfig()
    w = [locomotion.clamp_drive_weight(v, b.clamp_drive_full_below_mps, b.clamp_drive_none_above_mps)
         for v in (0.0, 0.3, 0.4, 0.5, 0.6, 1.0, 2.0)]
    assert w[:3] == [1.0, 1.0, 1.0] and w[3] == pytest.approx(0.5) and w[4:] == [0.0, 0.0, 0.0]


# The five stop_and_go rides of the fifth session's campaign that touched an outrigger (ride index,
# time of the first contact then). Each started, was handed to the locomotion law at 0.4 m/s with
# the rear wheel still at 0.7-0.87 rad, sat at the clamp for 1-2 s and rolled onto an outrigger.
CLAMP_RIDES = [(17, 42.37), (48, 3.93), (68, 24.73), (85, 10.82), (178, 36.18)]


def test_stop_and_go_rides_that_held_the_clamp_stay_off_the_outriggers_with_the_clamp_drive():
    off, on = controller_without(), controller_without(clamp_drive=False)  # the fifth session's; + the clamp drive
    for index, first_contact_s in CLAMP_RIDES:
        seconds = first_contact_s + 2.0
        seed = ride_seed("stop_and_go", index)
        without = run_ride("stop_and_go", seed, seconds, keep_trace="never", control=off)
        assert without["outrigger_events"] > 0, f"ride {index} no longer touches without the clamp drive"
        with_it = run_ride("stop_and_go", seed, seconds, keep_trace="never", control=on)
        assert with_it["contact_free"] and not with_it["capsized"], f"ride {index}"


# Campaign rides of `aggressive` (full throttle, full-lock steer and full leans switched every
# 0.5-2 s) that capsized within 6 s in the fifth session: a turn at 1.5-2 m/s saturated the rear
# steer, and the robot rolled over. (index, time of the fall then)
CLAMP_AT_SPEED_RIDES = [(16, 4.24), (19, 5.56), (22, 5.20)]


def test_a_turn_that_saturates_the_rear_steer_at_speed_is_braked_out_of_instead_of_rolling_over():
    off, on = controller_without(), controller_without(clamp_drive=False)
    for index, fallen_s in CLAMP_AT_SPEED_RIDES:
        seed = ride_seed("aggressive", index)
        without = run_ride("aggressive", seed, 9.0, keep_trace="never", control=off)
        assert without["capsized"] and without["fallen_t"] == pytest.approx(fallen_s, abs=0.01), f"ride {index}"
        with_it = run_ride("aggressive", seed, 9.0, keep_trace="never", control=on)
        assert not with_it["capsized"], f"ride {index} capsized at {with_it['fallen_t']} s"


def test_the_state_says_when_the_drive_takes_over_at_the_clamp():
    """envelope.limited names "rear_steer" while the clamp drive acts (the dashboard says so)."""
    from twin.campaign.profiles import make_profile
    from twin.campaign.ride import vary_plant
    from twin.campaign.trace import TICK_S, apply

    seed = ride_seed("stop_and_go", 48)  # handed over at 0.4 m/s with the wheel at the clamp (above)
    profile = make_profile("stop_and_go", seed)
    tw = vary_plant("stop_and_go", profile.rider, seed).build()
    state, last, said = tw.reset(), None, []
    for _ in range(int(round(6.0 / TICK_S))):
        command = profile(state)
        if command != last:
            apply(tw, *command)
            last = command
        state = tw.step(TICK_S)
        env = state["envelope"]
        if "rear_steer" in env["limited"]:
            assert env["limiting"] and state["mode"] == "locomotion"
            # The rear steer held at its clamp: 0.9 rad, widened at a crawl (BalanceConfig.clamp_widen_max_rad),
            # within the tick's step (the target is clipped before the clamp moves).
            b = ControlConfig().balance
            clamp, step = b.locomotion_steer_max_rad + tw.controller.clamp_widen_rad, b.clamp_widen_rate_rps * tw.control_dt_s
            assert clamp - step - 1e-9 <= abs(tw.controller.rear_steer_target_rad) <= clamp + step + 1e-9
            said.append(state["t"])
    assert said, "the clamp drive never acted on this ride"


def test_the_roll_brake_is_off_inside_the_budget_and_whole_near_the_outriggers():
    from control.envelope import roll_brake_share

    e = ControlConfig().envelope
    budget = 0.06
    share = [roll_brake_share(r, budget, e.roll_brake_from_share, e.roll_brake_full_share) for r in (0.0, 0.05, 0.06, -0.069, 0.078, 0.088)]
    assert share[:3] == [0.0, 0.0, 0.0] and share[3] == pytest.approx(0.5) and share[4:] == [1.0, 1.0]


# Campaign rides of `newcomer` (raw joystick values: full leans held at 1.5-2 m/s) that capsized
# with the clamp drive and the spin wait but without the roll brake. (index, seconds to ride)
ROLL_BRAKE_RIDES = [(14, 9.0), (29, 15.0)]


def test_a_roll_creeping_past_the_budget_at_speed_is_braked_before_the_robot_rolls_over():
    for index, seconds in ROLL_BRAKE_RIDES:
        seed = ride_seed("newcomer", index)
        without = run_ride("newcomer", seed, seconds, keep_trace="never",
                           control=controller_without(clamp_drive=False, yaw_wait=False))
        assert without["capsized"], f"ride {index} no longer capsizes without the roll brake"
        with_it = run_ride("newcomer", seed, seconds, keep_trace="never")
        assert not with_it["capsized"], f"ride {index} capsized at {with_it['fallen_t']} s"
