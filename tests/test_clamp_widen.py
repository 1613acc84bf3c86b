"""At a crawl the rear steer's clamp widens while the law holds it there, and the rider's steer
away from the crab is held at 0 (fifteenth session, issue 15; control/README.md, "Additions for
riders"). The clamp drive holds a robot whose rear wheel sits at its 0.9 rad clamp near 0.55 m/s;
there the rear wheel holds |omega xi + d| only up to V_ox (L_f omega - V_ox) tan(delta_r) / L, and
the heavy rider's contacts of the fourteenth campaign were such crawls."""

from __future__ import annotations

import math

import pytest

from ablations import SINCE_16, default_without
from control.config import ControlConfig
from control.controller import Controller
from control.estimation import Estimate
from twin.campaign.ride import ride_seed, run_ride
from twin.twin import nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)
DT_S = 0.002


def _rolling(v_ox_mps: float, delta_r_rad: float) -> Estimate:
    """An estimate of the robot rolling at v_ox with the rear wheel at delta_r, upright."""
    omega_r = v_ox_mps / (G.r_r_m * math.cos(delta_r_rad))
    return Estimate(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, delta_r_rad, omega_r, v_ox_mps, 0.0, 0.0)


def _hold(ctl: Controller, u_mps2: float, v_ox_mps: float, seconds: float) -> None:
    for _ in range(int(round(seconds / DT_S))):
        ctl._rear_steer_and_fore_aft(u_mps2, _rolling(v_ox_mps, ctl.rear_steer_target_rad), 0.0, DT_S)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_held_at_the_clamp_at_a_crawl_the_clamp_widens_at_its_rate_and_narrows_after(side):
    b = ControlConfig().balance
    ctl = Controller(G, ControlConfig())
    ctl.rear_steer_target_rad = side * b.locomotion_steer_max_rad
    _hold(ctl, side * 5.0, 0.5, 0.5)  # the law pushes on into the clamp at 0.5 m/s
    assert ctl.at_clamp
    assert ctl.clamp_widen_rad == pytest.approx(b.clamp_widen_rate_rps * 0.5, abs=1e-3)
    assert abs(ctl.rear_steer_target_rad) == pytest.approx(b.locomotion_steer_max_rad + ctl.clamp_widen_rad, abs=1e-3)
    _hold(ctl, side * 5.0, 0.5, 2.0)  # no further than clamp_widen_max_rad
    assert ctl.clamp_widen_rad == pytest.approx(b.clamp_widen_max_rad)
    assert ctl.rear_steer_target_rad == pytest.approx(side * (b.locomotion_steer_max_rad + b.clamp_widen_max_rad))
    _hold(ctl, side * 5.0, 0.8, 0.5)  # faster than clamp_widen_below_mps: it narrows, and takes the wheel back
    assert ctl.clamp_widen_rad == pytest.approx(b.clamp_widen_max_rad - b.clamp_widen_rate_rps * 0.5, abs=1e-3)
    # The wheel goes back with it, within the tick's step (the target is clipped before the clamp narrows).
    assert abs(ctl.rear_steer_target_rad) <= b.locomotion_steer_max_rad + ctl.clamp_widen_rad + b.clamp_widen_rate_rps * DT_S + 1e-9
    _hold(ctl, 0.0, 0.5, 1.0)  # the law lets go at a crawl: it narrows too
    assert ctl.clamp_widen_rad == 0.0


def test_without_the_widening_the_clamp_stays_at_0_9_rad():
    b = ControlConfig().balance
    ctl = Controller(G, default_without("clamp_widen"))
    ctl.rear_steer_target_rad = b.locomotion_steer_max_rad
    _hold(ctl, 5.0, 0.5, 1.0)
    assert ctl.at_clamp and ctl.clamp_widen_rad == 0.0
    assert ctl.rear_steer_target_rad == pytest.approx(b.locomotion_steer_max_rad)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_at_the_clamp_the_riders_steer_away_from_the_crab_is_held_at_zero(side):
    ctl = Controller(G, ControlConfig())
    ctl.rear_steer_target_rad, ctl.at_clamp = side * 0.9, True
    assert ctl._steer_beside_crab(-side * 1.0) == 0.0  # away from the rear wheel's side: held
    assert ctl._steer_beside_crab(side * 0.5) == side * 0.5  # toward it: as the rider steers
    ctl.at_clamp = False
    assert ctl._steer_beside_crab(-side * 1.0) == -side * 1.0  # off the clamp: as the rider steers
    ablated = Controller(G, default_without("crab_holds_steer"))
    ablated.rear_steer_target_rad, ablated.at_clamp = side * 0.9, True
    assert ablated._steer_beside_crab(-side * 1.0) == -side * 1.0


def test_a_full_throttle_start_into_a_full_steer_crawl_rides_on_with_the_clamp_widening():
    """Aggressive #33 (96 kg): full throttle and full steer from standstill put both wheels at their
    stops at 0.54 m/s; the roll crept out over a second and it touched at 4.95 s."""
    seed = ride_seed("aggressive", 33)
    without = run_ride("aggressive", seed, 8.0, keep_trace="never", control=default_without("clamp_widen", *SINCE_16))
    assert without["first_contact_t"] == pytest.approx(4.95, abs=0.05)
    with_it = run_ride("aggressive", seed, 8.0, keep_trace="never")
    assert with_it["contact_free"] and not with_it["capsized"]


def test_a_brake_at_the_clamp_with_the_steer_against_the_crab_rides_on_with_the_steer_held():
    """Aggressive #65 (108 kg): braking at the clamp at 0.56 m/s with full lean and full steer the
    other way, the rider's steer took the crab's front wheel back to straight and it touched at
    9.73 s. Both without the widening, which saves this ride on its own too."""
    seed = ride_seed("aggressive", 65)
    without = run_ride("aggressive", seed, 12.0, keep_trace="never", control=default_without("clamp_widen", "crab_holds_steer", *SINCE_16))
    assert without["first_contact_t"] == pytest.approx(9.73, abs=0.05)
    with_it = run_ride("aggressive", seed, 12.0, keep_trace="never", control=default_without("clamp_widen", *SINCE_16))
    assert with_it["contact_free"] and not with_it["capsized"]
