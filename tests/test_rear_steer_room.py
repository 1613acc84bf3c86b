"""The governor holds the steady rear steer to 0.5 rad (ours, eighteenth session;
EnvelopeConfig.rear_steer_ss_max_rad, control/README.md "Additions for riders"). It was 0.6 rad.
Most of the aggressive rider's last contacts were heavy riders at a crawl flipping a full lean
and full steer from side to side: a turn held at 0.6 rad of rear steer left 0.3 rad of the
locomotion law's 0.9 rad clamp for the flip, and the rear wheel swung from clamp to clamp."""

from __future__ import annotations

import math

import pytest

from ablations import default_without
from control.config import ControlConfig
from control.envelope import steady_state
from twin.campaign.ride import ride_seed, run_ride
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


@pytest.mark.parametrize("v_mps", [0.4, 0.6, 0.9])
def test_at_a_crawl_the_governor_predicts_no_more_than_0_5_rad_of_steady_rear_steer(v_mps):
    """Full steer and a VEF asking for a hard turn: the steady state the governor lets through
    needs |V_ry| <= V_ox tan 0.5 (the steady rear steer of Eqs. (state_eq_run), (u_run), (K_P))."""
    assert ControlConfig().envelope.rear_steer_ss_max_rad == pytest.approx(0.5)
    tw = Twin(seed=0)
    env, c = tw.controller.envelope, tw.controller.config.balance
    for _ in range(3000):  # delta_f and P1yd are rate limited: let them settle
        df, p1yd, v_byd = env.step(v_mps, 1.0, 0.0, -1.0, 0.0, 0.002)
    ss = steady_state(env.omega, v_mps, env.l, env.l_f, env.lambda1, env.lambda2,
                      delta_f_rad=df, v_byd_mps=v_byd, p1yd_m=p1yd)
    assert abs(ss.v_ry_mps) <= v_mps * math.tan(0.5) * (1 + 1e-6)
    assert abs(ss.v_ry_mps) > v_mps * math.tan(0.45)  # the bound is what holds it, not the roll budget
    assert "lean" in env.status.limited
    assert c.lambda1 == env.lambda1  # the governor predicts with the law's own poles


@pytest.mark.parametrize("index, touch_t", [(3, 18.34), (112, 18.85)])
def test_aggressive_rides_that_touched_with_0_6_rad_ride_the_minute_free_with_0_5(index, touch_t):
    """Aggressive #3 (96 kg) of the seventeenth campaign touched at 18.34 s (peak 0.102 rad): a
    crawl at the rear steer's clamp with a full lean, a stop, and a start with the lean flipped
    while the transition turned the wheel. #112 (68 kg) touched at 18.85 s (0.088 rad): the speed
    limit's full brake from 1.68 m/s with a full lean held. With 0.5 rad both ride the whole minute
    contact-free (peaks 0.074 and 0.071 rad measured)."""
    seed = ride_seed("aggressive", index)
    without = run_ride("aggressive", seed, touch_t + 1.0, keep_trace="never", control=default_without("rear_room"))
    assert without["first_contact_t"] == pytest.approx(touch_t, abs=0.05)
    with_it = run_ride("aggressive", seed, 60.0, keep_trace="never")
    assert with_it["contact_free"] and not with_it["capsized"]
    assert with_it["peak_roll_rad"] < 0.08
