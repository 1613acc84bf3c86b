"""The roll budget is 0.62 of the outriggers (ours, seventeenth session; control/README.md,
"Additions for riders"; EnvelopeConfig.roll_budget_fraction). It was 0.68 (0.060 rad). The
aggressive rider's contacts were touches of full leans released or flipped from a roll held at
the budget; the tighter budget leaves more room for that transient, and its held share (0.35) is
unchanged, so a plain turn is not slowed."""

from __future__ import annotations

import pytest

from ablations import SINCE_17, default_without
from control.config import ControlConfig
from twin.campaign.profiles import speed_holder_throttle
from twin.campaign.ride import ride_seed, run_ride
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def test_the_budget_is_0_62_of_the_outrigger_angle():
    tw = Twin(seed=0)
    budget = tw.controller.envelope.roll_budget_rad
    assert ControlConfig().envelope.roll_budget_fraction == pytest.approx(0.62)
    assert budget == pytest.approx(0.62 * tw.controller.geometry.outrigger_rad)
    assert 0.054 < budget < 0.056  # 0.62 x 0.088 rad
    assert tw.state()["envelope"]["roll_budget_rad"] == pytest.approx(budget)  # published as it acts


@pytest.mark.parametrize("rider_kg", [45.0, 110.0])
def test_a_plain_full_steer_turn_at_1_5_mps_keeps_its_speed(rider_kg):
    """The sixteenth session's tighter held share slowed a 45 kg rider's plain turn to 1.13 m/s;
    the budget alone does not (measured 1.47 and 1.48 m/s)."""
    tw = Twin(seed=1, rider_mass_kg=rider_kg)
    st = tw.reset()
    v_min = 9.0
    for k in range(1600):
        tw.set_rider(throttle=speed_holder_throttle(1.5, st["v_ox_mps"], 0.5), steer=0.0 if k < 800 else 1.0)
        st = tw.step(0.01)
        if k >= 900:
            v_min = min(v_min, st["v_ox_mps"])
            assert "speed" not in st["envelope"]["limited"]
    assert v_min > 1.4
    assert st["outrigger_events"] == 0 and abs(st["yaw_rate_rps"]) > 0.2


def test_a_full_lean_at_speed_touches_with_the_old_budget_and_rides_free_with_the_new():
    """Aggressive #88 (51 kg) of the fifteenth campaign touched at 10.82 s with a full lean at
    1.68 m/s (peak 0.094 rad); with 0.62 it rides the minute contact-free."""
    seed = ride_seed("aggressive", 88)
    without = run_ride("aggressive", seed, 12.0, keep_trace="never", control=default_without("tight_budget", *SINCE_17))
    assert without["first_contact_t"] == pytest.approx(10.82, abs=0.05)
    with_it = run_ride("aggressive", seed, 60.0, keep_trace="never")
    assert with_it["contact_free"] and not with_it["capsized"]
