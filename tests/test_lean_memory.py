"""The speed limit remembers the largest lean held (eleventh session, issue 15; control/README.md,
"Additions for riders"). Two thirds of the aggressive rider's first outrigger contacts were a full
lean thrown from upright at 1.6-2.2 m/s, where the paper's loop answers a disturbance with a roll
that grows as 1/(L_f omega - V_ox). The governor now keeps the speed at which the largest held
disturbance of the last lean_memory_s, thrown again, uses lean_memory_share of the roll budget.
Since the fourteenth session a ride begins remembering a full lean of the rider the controller was
told of (EnvelopeConfig.lean_memory_prior_share): a newcomer's first full lean came while the
memory had seen nothing."""

from __future__ import annotations

import math

import pytest

from ablations import SINCE_16, default_without
from control.config import ControlConfig
from control.controller import Controller
from control.envelope import steady_state
from twin.campaign.ride import ride_seed, run_ride
from twin.twin import Twin, nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)
D_FULL_LEAN = 0.15  # m/s^2: a 105 kg rider's full 0.3 rad lean held at standstill (measured: d_slow 0.148)


def _envelope(control: ControlConfig | None = None, geometry=G):
    return Controller(geometry, control or ControlConfig()).envelope


def test_the_memory_holds_the_largest_held_disturbance_and_fades_with_its_time_constant():
    env, tau = _envelope(), ControlConfig().envelope.lean_memory_s
    env.d_slow_mps2 = -D_FULL_LEAN  # either side
    env.remember_disturbance(0.002)
    env.d_slow_mps2 = 0.05  # a smaller one does not replace it
    env.remember_disturbance(0.002)
    assert env.d_peak_mps2 == pytest.approx(D_FULL_LEAN, rel=1e-3)
    env.d_slow_mps2 = 0.0
    for _ in range(int(round(tau / 0.002))):
        env.remember_disturbance(0.002)
    assert env.d_peak_mps2 == pytest.approx(D_FULL_LEAN / math.e, rel=0.01)


@pytest.mark.parametrize("rider_kg", [45.0, 70.0, 105.0])
def test_the_full_lean_disturbance_of_the_geometry_is_the_one_the_observer_measures(rider_kg):
    """g dy / h from the model (twin/geometry.py) against the observer's slow d after a full lean
    held at standstill for 30 s (it has settled by 20 s), nominal plant. Within 15 %: the observer
    runs the nominal 70 kg model (measured: 45 kg 0.093 against 0.083, 70 kg 0.129 against 0.116,
    105 kg 0.147 against 0.153 m/s^2)."""
    tw = Twin(rider=True, rider_mass_kg=rider_kg, seed=0)
    tw.set_rider(lean_rad=0.3)
    tw.step(30.0)
    measured = abs(tw.controller.envelope.d_slow_mps2)
    assert nominal_geometry(True, rider_kg).full_lean_d_mps2 == pytest.approx(measured, rel=0.15)


def test_a_ride_begins_remembering_a_full_lean_of_the_rider_it_was_told_of():
    env, c = _envelope(), ControlConfig()
    assert G.full_lean_d_mps2 > 0.0
    assert env.d_peak_mps2 == pytest.approx(c.envelope.lean_memory_prior_share * G.full_lean_d_mps2)
    v_start = env.speed_allowance_mps(2.2)
    assert 1.6 < v_start < 1.9  # not the paper's 2.2 m/s until the prior has faded
    env.d_peak_mps2 = 0.0
    env.reset()  # a reset (after a fall, or the dashboard's) begins a ride again
    assert env.d_peak_mps2 == pytest.approx(c.envelope.lean_memory_prior_share * G.full_lean_d_mps2)
    for _ in range(int(round(20.0 / 0.002))):  # no lean for 20 s
        env.remember_disturbance(0.002)
    assert env.speed_allowance_mps(2.2) > 2.15
    assert _envelope(default_without("lean_prior")).d_peak_mps2 == 0.0  # the eleventh session's start
    assert _envelope(geometry=nominal_geometry(False, 70.0)).d_peak_mps2 == 0.0  # riderless: no lean to expect


def test_the_speed_limit_is_where_the_remembered_lean_thrown_again_uses_its_share_of_the_budget():
    env, c = _envelope(), ControlConfig()
    v_max = 2.2
    env.d_slow_mps2, env.d_peak_mps2 = 0.0, 0.0
    assert env.speed_allowance_mps(v_max) == v_max  # a rider who has not leaned keeps the paper's top speed
    env.d_peak_mps2 = D_FULL_LEAN  # upright now, a full lean remembered
    v = env.speed_allowance_mps(v_max)
    assert 1.2 < v < 1.6
    ss = steady_state(G.omega_rps, v, G.l_m, G.l_f_m, c.balance.lambda1, c.balance.lambda2, d_mps2=D_FULL_LEAN)
    assert abs(ss.p1y_m) == pytest.approx(c.envelope.lean_memory_share * env.p1y_limit_m, rel=1e-6)
    env.d_peak_mps2 = D_FULL_LEAN / 3  # the cautious rider's 0.1 rad lean
    assert env.speed_allowance_mps(v_max) > 2.0


# Campaign rides of `aggressive` whose first outrigger contact, without the memory, was a full lean
# thrown at speed (index, ride length here, time of that contact).
LEAN_AT_SPEED_RIDES = [(35, 6.0, 4.87), (14, 12.0, 9.15)]


@pytest.mark.parametrize("index,seconds,contact_s", LEAN_AT_SPEED_RIDES)
def test_a_full_lean_thrown_at_speed_stays_off_the_outriggers_once_a_lean_has_been_held(index, seconds, contact_s):
    _touches_without_and_rides_free_with("aggressive", index, seconds, contact_s, "lean_memory")


# Campaign rides of `newcomer` whose first outrigger contact, without the memory's prior, was the
# ride's first full lean thrown at speed (index, ride length here, time of that contact).
FIRST_LEAN_RIDES = [(44, 8.0, 3.83), (100, 8.0, 4.70)]


@pytest.mark.parametrize("index,seconds,contact_s", FIRST_LEAN_RIDES)
def test_a_newcomers_first_full_lean_at_speed_stays_off_the_outriggers(index, seconds, contact_s):
    _touches_without_and_rides_free_with("newcomer", index, seconds, contact_s, "lean_prior")


def _touches_without_and_rides_free_with(profile, index, seconds, contact_s, addition):
    """The campaign ride touches at contact_s with `addition` taken out, and rides contact-free with it."""
    seed = ride_seed(profile, index)
    without = run_ride(profile, seed, seconds, keep_trace="never", control=default_without(addition, *SINCE_16))
    assert without["first_contact_t"] == pytest.approx(contact_s, abs=0.05)
    with_it = run_ride(profile, seed, seconds, keep_trace="never")
    assert with_it["contact_free"] and not with_it["capsized"]
