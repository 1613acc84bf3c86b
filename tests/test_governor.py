"""The governor's guarantee on its own model (control/governor.py, docs/governor.md).

Property tests: the running model of the governor integrated at the balance tick with the governor
in the loop, from an admissible state, under sampled rider requests (steer, remote lean, the VEF's
V_byd) and sampled disturbances from the set (any lean within +-D, thrown to the other side at
random instants). The roll, the rear steer and its rate stay within their bounds at every tick.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from control.config import ControlConfig, GovernorConfig
from control.governor import Governor, largest_step, running_model
from twin.twin import nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)
C = ControlConfig()
DT_S = 0.002
LAMBDAS = (C.balance.lambda1, C.balance.lambda2)


def governor(rider: bool = True) -> Governor:
    return Governor(G.omega_rps, G.l_m, G.l_f_m, G.l_eq_m, LAMBDAS, G.lean_set_d_mps2 if rider else 0.0,
                    G.outrigger_rad, C.drive.front_steer_max_rad, 2.2, C.balance.steer_rate_max_rps, C.governor)


GOV = governor()
GOV_RIDERLESS = governor(rider=False)


def closed_loop_ride(gov: Governor, v_mps: float, seed: int, seconds: float = 6.0, tilt_rad: float = 0.0,
                     told_tilt_rad: float | None = None) -> dict:
    """The model at a frozen grid speed, the governor deciding its references every tick. On a road
    tilted across by tilt_rad the roll reported is the outriggers' (phi_b - tilt); the governor is told
    told_tilt_rad (default: the tilt)."""
    told = tilt_rad if told_tilt_rad is None else told_tilt_rad
    rng = np.random.default_rng(seed)
    a, b, bd, c, dv = running_model(G.omega_rps, v_mps, G.l_m, G.l_f_m, *LAMBDAS, C.governor.steer_servo_s)
    # Exact discretisation over a tick (zero-order hold on the references and d).
    n = 4
    aug = np.zeros((n + 4, n + 4))
    aug[:n, :n], aug[:n, n:n + 3], aug[:n, n + 3] = a * DT_S, b * DT_S, bd * DT_S
    from control.governor import expm

    e = expm(aug)
    phi, gam = e[:n, :n], e[:n, n:]
    gov.reset()
    x = np.zeros(4)
    d_max = gov.lean_set_d_mps2
    d = 0.0
    request = np.zeros(3)
    worst = {"roll": 0.0, "tan_dr": 0.0, "rate": 0.0}
    inadmissible = 0
    for k in range(int(seconds / DT_S)):
        if rng.random() < 0.004:  # a new rider action every 0.5 s on average
            request = np.array([rng.choice([-1.0, 1.0, 0.0, rng.uniform(-1, 1)]) * C.drive.front_steer_max_rad,
                                rng.uniform(-0.06, 0.06) if d_max == 0.0 else 0.0,
                                rng.uniform(-0.3, 0.3)])
        if rng.random() < 0.003:  # a lean thrown anywhere in the set, as a step
            d = float(rng.choice([-d_max, d_max, 0.0, rng.uniform(-d_max, d_max)]))
        gov.observe(d, DT_S)
        refs = gov.step(v_mps, x, request, DT_S, told)
        inadmissible += not gov.status.admissible
        y = c @ x + dv @ refs
        worst["roll"] = max(worst["roll"], abs(y[0] / G.l_eq_m - tilt_rad))
        worst["tan_dr"] = max(worst["tan_dr"], abs(y[1]))
        worst["rate"] = max(worst["rate"], abs(y[2]))
        x = phi @ x + gam @ np.append(refs, d)
    worst["inadmissible_ticks"] = inadmissible
    return worst


@pytest.mark.parametrize("v_mps", [0.6, 0.8, 1.0])
@pytest.mark.parametrize("seed", range(4))
def test_with_a_rider_the_roll_and_the_rear_steer_stay_within_their_bounds_for_any_lean_in_the_set(v_mps, seed):
    w = closed_loop_ride(GOV, v_mps, seed)
    tol = 1.02  # between the prediction's samples (docs/governor.md)
    assert w["roll"] <= tol * GOV.roll_limit_rad, w
    assert w["tan_dr"] <= tol * math.tan(C.governor.rear_steer_limit_rad), w
    assert w["rate"] <= tol * C.governor.rear_steer_rate_share * C.balance.steer_rate_max_rps, w


@pytest.mark.parametrize("v_mps", [1.0, 1.5, 2.0])
@pytest.mark.parametrize("seed", range(3))
def test_riderless_the_remotes_lean_and_steer_keep_the_roll_within_its_bound(v_mps, seed):
    w = closed_loop_ride(GOV_RIDERLESS, v_mps, seed)
    assert w["roll"] <= 1.02 * GOV_RIDERLESS.roll_limit_rad, w


@pytest.mark.parametrize("tilt_rad", [-0.01, 0.01])
@pytest.mark.parametrize("seed", range(4))
def test_on_a_cross_slope_the_roll_against_the_road_stays_within_its_bound(tilt_rad, seed):
    """The road's cross tilt (control/road.py) told to the governor: the outriggers' clearance,
    |phi_b - c|, stays within the bound (at 0.8 m/s, where the set still fits at rest on this tilt)."""
    w = closed_loop_ride(GOV, 0.8, seed, tilt_rad=tilt_rad)
    assert w["roll"] <= 1.02 * GOV.roll_limit_rad, w


@pytest.mark.parametrize("tilt_rad", [-0.01, 0.01])
def test_on_a_cross_slope_the_tilt_untold_lets_the_roll_against_the_road_past_its_bound(tilt_rad):
    worst = max(closed_loop_ride(GOV, 0.8, seed, tilt_rad=tilt_rad, told_tilt_rad=0.0)["roll"] for seed in range(4))
    assert worst > 1.02 * GOV.roll_limit_rad


def test_a_tilt_shrinks_the_speeds_at_which_the_set_fits_at_rest():
    """Each 0.01 rad of cross tilt is 0.01 rad less clearance on the downhill side: the set fits at rest
    up to 1.1 m/s on 0.005 rad, 0.9 m/s on 0.01 rad and 0.5 m/s on 0.02 rad."""
    def top(c):
        fits = [v for k, v in enumerate(GOV.speeds_mps)
                if np.max(np.abs(GOV.free[k] @ np.zeros(4) - GOV.tilt_rows * c) - GOV.room[k]) <= 0.0]
        return round(float(max(fits)), 6) if fits else None

    assert top(0.0) > top(0.005) > top(0.01) > top(0.02) == pytest.approx(0.5)
    assert top(-0.01) == top(0.01)


def test_without_the_governor_the_same_requests_leave_the_bounds():
    """The counter-case: the requests of the property tests, applied as they come, break the bound."""
    a, b, bd, c, dv = running_model(G.omega_rps, 1.0, G.l_m, G.l_f_m, *LAMBDAS, C.governor.steer_servo_s)
    x = np.zeros(4)
    refs = np.array([C.drive.front_steer_max_rad, 0.0, 0.3])  # full steer, and a V_byd the VEF may ask
    peak = 0.0
    for _ in range(int(4.0 / 0.001)):
        x = x + 0.001 * (a @ x + b @ refs + bd * G.lean_set_d_mps2)
        peak = max(peak, abs(x[0]) / G.l_eq_m)
    assert peak > GOV.roll_limit_rad


def test_holding_the_last_reference_is_always_admissible_after_an_admissible_step():
    """kappa = 0 keeps the state inside the set: the governor can always hold (its recursive feasibility)."""
    i = GOV.bin_of(0.8)
    base = GOV.pair_free[i] @ np.zeros(4)
    assert np.all(np.abs(base) <= GOV.pair_room[i])
    assert largest_step(base, np.zeros_like(base), GOV.pair_room[i]) == 1.0


def test_the_disturbance_set_is_the_heaviest_riders_full_lean():
    heaviest = nominal_geometry(True, 110.0).full_lean_d_mps2
    assert G.lean_set_d_mps2 == pytest.approx(heaviest)
    assert nominal_geometry(True, 45.0).lean_set_d_mps2 == pytest.approx(heaviest)  # whoever the controller is told of
    assert nominal_geometry(False, 70.0).lean_set_d_mps2 == 0.0


@pytest.mark.parametrize("rider_kg", [45.0, 70.0, 105.0])
def test_the_full_lean_disturbance_of_the_geometry_is_the_one_the_observer_measures(rider_kg):
    """g dy / h from the model (twin/geometry.py) against the governor's held disturbance after a full
    lean held at standstill for 30 s, nominal plant. Within 15 %: the observer runs the nominal 70 kg model."""
    from twin.twin import Twin

    tw = Twin(rider=True, rider_mass_kg=rider_kg, seed=0)
    tw.set_rider(lean_rad=0.3)
    tw.step(30.0)
    measured = abs(tw.controller.governor.d_slow_mps2)
    assert nominal_geometry(True, rider_kg).full_lean_d_mps2 == pytest.approx(measured, rel=0.15)


def test_the_top_speed_with_a_rider_is_where_the_set_still_fits_at_rest():
    """At rest (x = 0, no references) the set fits from a walk to about 1 m/s with a rider; riderless to 2.2 m/s."""
    def fits(gov, v):
        k = gov.bin_of(v)
        return np.max(np.abs(gov.free[k] @ np.zeros(4)) - gov.room[k]) <= 0.0

    with_rider = [float(v) for v in GOV.speeds_mps if fits(GOV, v)]
    assert 0.9 <= round(max(with_rider), 6) <= 1.2 and min(with_rider) <= 0.6
    assert all(fits(GOV_RIDERLESS, v) for v in GOV_RIDERLESS.speeds_mps)


def test_the_protection_layer_has_at_most_fifteen_constants():
    import dataclasses

    assert len(dataclasses.fields(GovernorConfig)) <= 15


def test_the_governors_sets_follow_live_gains_at_the_end_of_their_ramp():
    from twin.twin import Twin

    tw = Twin()
    tw.step(0.2)
    tw.set_gains(locomotion_poles=[-3.2, -5.0], envelope_margin=0.5)
    tw.step(0.5)
    assert tw.controller.governor.lambdas == (-4.0, -5.0)  # mid-ramp: the sets of the gains in effect before
    tw.step(1.0)
    assert tw.controller.governor.lambdas == (-3.2, -5.0)
    assert tw.controller.governor.roll_limit_rad == pytest.approx(0.5 * G.outrigger_rad)


def test_outside_the_set_a_request_back_toward_zero_is_taken():
    """Riderless in a crawl turn the present rear steer is past its bound: the worst row is the present
    one, which no reference moves. The remote's lean let go (P1yd back to 0) must still be taken, not
    held for want of a change in that row (riderless rides touched in a crawl with the lean held)."""
    gov = governor(rider=False)
    gov.reset()
    v_mps = 0.5
    # A crawl in a full-steer turn (taken from such a ride): rear steer at the clamp, V_ry = 0.6 m/s.
    x0 = np.array([-0.018, 0.36, 0.60, 0.3])
    gov.d_slow_mps2 = 0.033
    gov.v_applied = np.array([0.3, 0.033, 0.0])
    gov.step(v_mps, x0, np.array([0.3, 0.0, 0.0]), C.governor.period_s)
    assert not gov.status.admissible
    assert abs(gov.v_applied[1]) <= 0.5 * 0.033 + 1e-9  # at least half-way back (held at 0.033 by the worst row)
    assert gov.v_applied[0] == pytest.approx(0.3)  # the steer asked for is not a move toward 0: not taken over
