"""Ours (twelfth session, the default since the thirteenth; issue 15; control/README.md, "Additions
for riders"): the locomotion law
takes a start over from its own lowest speed with the rear wheel anywhere up to its clamp. The
transition's DCM law does not model the turn a rolling, turned rear wheel makes: between 0.2 and
0.4 m/s a start with a full lean held built roll in it and handed the locomotion law a body already
thrown out of the turn."""

from __future__ import annotations

import pytest

from ablations import default_without
from control.config import ControlConfig
from control.mode import ModeMachine
from twin.campaign.ride import ride_seed, run_ride

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

# The start handed over early, alone (the turned start taken out), against neither.
EARLY = default_without("turned_start")
NEITHER = default_without("early_handover", "turned_start")


@pytest.mark.parametrize("delta_r_rad", [0.3, 0.6, 0.85, -0.85, 0.9])
def test_a_start_rolling_at_the_laws_lowest_speed_is_handed_over_with_the_wheel_up_to_the_clamp(delta_r_rad):
    c = EARLY.mode
    on = c.locomotion_on_speed_mps
    assert ModeMachine(c).locomotion_law_allowed(on, delta_r_rad)
    assert not ModeMachine(c).locomotion_law_allowed(on - 0.01, delta_r_rad)  # below it: still the transition
    assert not ModeMachine(c).locomotion_law_allowed(on, 0.95)  # beyond the locomotion clamp: still the transition


def test_by_default_a_start_with_the_wheel_at_its_clamp_is_handed_over_at_0_2_m_s():
    m = ModeMachine(ControlConfig().mode)
    assert m.locomotion_law_allowed(0.2, 0.85) and not m.locomotion_law_allowed(0.19, 0.85)


def test_without_it_a_start_with_the_wheel_past_0_6_rad_waits_for_0_4_m_s():
    c = NEITHER.mode
    assert not ModeMachine(c).locomotion_law_allowed(0.3, 0.85)
    assert ModeMachine(c).locomotion_law_allowed(0.4, 0.85)
    assert ModeMachine(c).locomotion_law_allowed(0.2, 0.5)


def test_a_full_throttle_start_with_a_full_lean_and_full_steer_stays_off_the_outriggers():
    """Ride aggressive #10 (105 kg): a start at 19.1 s with a full lean and full steer held. Handed
    over at 0.47 m/s, the body had rolled 0.020 rad in the transition's last 0.2 s and the rear
    wheel, at its clamp, could not bring it back: it touched an outrigger at 20.47 s. Handed over
    at 0.2 m/s it rides on (peak roll of the ride to 21.5 s: 0.053 rad). The fifteenth session's
    widening clamp and held steer save the late handover too, so both rides here are without them."""
    seed = ride_seed("aggressive", 10)
    later = ("clamp_widen", "crab_holds_steer")
    without = run_ride("aggressive", seed, 21.5, keep_trace="never", control=default_without("early_handover", "turned_start", *later))
    assert without["first_contact_t"] == pytest.approx(20.47, abs=0.05)
    with_it = run_ride("aggressive", seed, 21.5, keep_trace="never", control=default_without("turned_start", *later))
    assert with_it["contact_free"] and not with_it["capsized"]
