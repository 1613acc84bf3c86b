"""Issue 15, item 2: the closed-loop analysis with delta_f and a disturbance, and the envelope built on it."""

from __future__ import annotations

import numpy as np
import pytest

from control.config import ControlConfig
from control.envelope import Envelope, closed_loop, steady_gains, steady_state
from twin import Twin
from twin.campaign.profiles import speed_holder_throttle
from twin.twin import nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)
B = ControlConfig().balance
SPEEDS = (0.3, 0.5, 1.0, 1.5, 2.0, 2.2)


def loop(v, vef=True, ff=True):
    return closed_loop(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, B.k_dob_per_s, B.k_vef_per_s, vef, ff)


@pytest.mark.parametrize("v", SPEEDS)
@pytest.mark.parametrize("vef,ff", [(True, True), (True, False), (False, False)])
def test_the_closed_loop_with_front_steer_is_stable_at_every_speed(v, vef, ff):
    a, _ = loop(v, vef, ff)
    assert np.linalg.eigvals(a).real.max() < -0.5


@pytest.mark.parametrize("v", SPEEDS)
def test_the_closed_form_steady_state_is_the_linear_loops(v):
    a, b = loop(v, vef=False, ff=False)
    xs = -np.linalg.solve(a, b)
    for j, kw in enumerate(({"delta_f_rad": 1.0}, {"d_mps2": 1.0})):
        ss = steady_state(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, **kw)
        assert ss.p1y_m == pytest.approx(xs[0, j], rel=1e-9, abs=1e-12)
        assert ss.v_ry_mps == pytest.approx(xs[2, j], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("v", SPEEDS)
def test_feeding_delta_f_into_the_observer_stops_the_vef_amplifying_the_steer(v):
    off = steady_gains(*loop(v, vef=False, ff=False), v, G.l_m, G.l_eq_m)["delta_f"]
    ff = steady_gains(*loop(v, vef=True, ff=True), v, G.l_m, G.l_eq_m)["delta_f"]
    literal = steady_gains(*loop(v, vef=True, ff=False), v, G.l_m, G.l_eq_m)["delta_f"]
    assert ff["yaw_rate"] == pytest.approx(off["yaw_rate"], rel=1e-6)
    assert ff["roll"] == pytest.approx(off["roll"], rel=1e-6)
    # The footnote read literally: the VEF multiplies the steer's yaw rate (issue 15's capsizes).
    assert literal["yaw_rate"] > (2.0 if v >= 0.5 else 1.5) * off["yaw_rate"]
    if v >= 2.0:
        assert literal["yaw_rate"] > 3.4 * off["yaw_rate"]


def envelope():
    e = ControlConfig().envelope
    return Envelope(G.omega_rps, G.l_m, G.l_f_m, G.l_eq_m, B.lambda1, B.lambda2, e.roll_budget_fraction * G.outrigger_rad,
                    ControlConfig().drive.front_steer_max_rad, e.delta_f_rate_max_rps, e.disturbance_filter_s,
                    ControlConfig().mode.locomotion_on_speed_mps, e.p1yd_rate_max_mps, e.rear_steer_ss_max_rad,
                    e.steer_budget_share, held_disturbance_share=e.held_disturbance_share)


@pytest.mark.parametrize("v", (1.5, 1.8, 2.0))
def test_full_steer_is_allowed_exactly_its_share_of_the_roll_budget_at_speed(v):
    env = envelope()
    for _ in range(2000):  # rate-limited: let delta_f settle
        df, _, _ = env.step(v, 1.0, 0.0, 0.0, 0.0, 0.002)
    ss = steady_state(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, delta_f_rad=df)
    roll = -np.arcsin(ss.p1y_m / G.l_eq_m)
    assert abs(roll) == pytest.approx(env.steer_budget_share * env.roll_budget_rad, rel=1e-3)
    assert env.steer_budget_share < 1.0  # the rest is the transient's room
    assert env.status.limiting and "steer" in env.status.limited
    assert env.status.steer_limit_rad == pytest.approx(abs(df), rel=1e-6)


def test_at_a_walk_full_steer_is_the_front_wheels_whole_range():
    env = envelope()
    for _ in range(2000):
        df, _, _ = env.step(0.5, -1.0, 0.0, 0.0, 0.0, 0.002)
    assert df == pytest.approx(-ControlConfig().drive.front_steer_max_rad)
    assert not env.status.limiting


def test_a_lean_the_budget_cannot_hold_is_countered_by_the_vef_and_the_speed():
    env = envelope()
    d = 0.3  # m/s^2 held: a strong lean (omega^2 x its shift of the mass)
    for _ in range(3000):
        _, _, v_byd = env.step(2.0, 0.0, 0.0, 0.5, d, 0.002)
    assert env.d_slow_mps2 == pytest.approx(d, rel=0.01)  # the governor's slow estimate has settled
    ss = steady_state(G.omega_rps, 2.0, G.l_m, G.l_f_m, B.lambda1, B.lambda2, d_mps2=env.d_slow_mps2, v_byd_mps=v_byd)
    assert abs(ss.p1y_m) <= env.p1y_limit_m + 1e-9  # the VEF saturated, even counteracting
    assert "lean" in env.status.limited
    assert env.speed_allowance_mps(2.2) < 2.0


# -- the analysis against MuJoCo --------------------------------------------------------------
PREDICTION_TOLERANCE = 0.10  # relative, on the steady yaw rate and roll (measured: within 4 %)


@pytest.mark.parametrize("v", (1.5, 1.8, 2.0))
def test_predicted_steady_turn_matches_the_simulated_one_within_the_roll_budget(v):
    """Full steer held at speed: the envelope's prediction (the analysis, fed with the observer's
    slow disturbance estimate) matches MuJoCo's yaw rate and roll, and the roll stays in budget."""
    tw = Twin(seed=1)
    s = tw.reset()
    sim, pred, peak = [], [], 0.0
    for i in range(1600):
        tw.set_rider(throttle=speed_holder_throttle(v, s["v_ox_mps"], 0.5), steer=0.0 if i < 800 else 1.0)
        s = tw.step(0.01)
        if i >= 800:
            peak = max(peak, abs(s["roll_rad"]))
        if i >= 1300:
            sim.append((s["yaw_rate_rps"], s["roll_rad"]))
            pred.append((s["envelope"]["predicted_yaw_rate_rps"], s["envelope"]["predicted_roll_rad"]))
    (r_sim, roll_sim), (r_pred, roll_pred) = np.mean(sim, axis=0), np.mean(pred, axis=0)
    assert r_sim == pytest.approx(r_pred, rel=PREDICTION_TOLERANCE)
    assert roll_sim == pytest.approx(roll_pred, rel=PREDICTION_TOLERANCE)
    budget = s["envelope"]["roll_budget_rad"] * ControlConfig().envelope.steer_budget_share  # the steer's share
    assert abs(roll_sim) <= budget * (1 + PREDICTION_TOLERANCE)
    assert abs(roll_sim) >= 0.8 * budget  # and it turns as tightly as its share allows
    assert s["envelope"]["limiting"] and "steer" in s["envelope"]["limited"]
    assert s["outrigger_events"] == 0 and peak < 0.088


@pytest.mark.parametrize("v", SPEEDS)
def test_the_governors_unit_responses_are_the_steady_states(v):
    from control.envelope import unit_responses

    got = unit_responses(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2)
    for h, kw in zip(got, ({"p1yd_m": 1.0}, {"v_byd_mps": 1.0}, {"delta_f_rad": 1.0}, {"d_mps2": 1.0})):
        ss = steady_state(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, **kw)
        assert h == pytest.approx([ss.p1y_m, ss.v_ry_mps], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("d", (0.05, 0.2, 0.5))
def test_the_speed_allowance_is_where_the_held_disturbance_uses_its_share_of_the_budget(d):
    env = envelope()
    env.d_slow_mps2 = d
    v = env.speed_allowance_mps(2.2)
    resp = abs(steady_state(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, d_mps2=d).p1y_m)
    share = ControlConfig().envelope.held_disturbance_share
    if env.min_speed_mps < v < 2.2:
        assert resp == pytest.approx(share * env.p1y_limit_m, rel=1e-6)
    elif v == 2.2:
        assert resp <= share * env.p1y_limit_m
    else:  # more than even a crawl can take: the allowance bottoms out at the locomotion law's lowest speed
        assert v == env.min_speed_mps and resp >= share * env.p1y_limit_m
