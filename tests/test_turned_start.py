"""Opt-in (twelfth session, issue 15; control/README.md, "Additions for riders"): until the rear
wheel has turned, a start is not committed. A start leaves standstill with the rear wheel sideways
(delta_r = +-pi/2). A lean thrown as the throttle opens asks the support to accelerate toward the
side the wheel does not point to, and the transition's vectoring swings the wheel through
delta_r = 0, where a torque moves the contact only forward: the body falls freely for a few tenths
of a second, and the locomotion law took over a body already thrown out of the turn it then had to
hold at the rear steer's clamp."""

from __future__ import annotations

import pytest

from ablations import with_opt_in
from control.config import ControlConfig
from control.mode import HALF_PI, LOCOMOTION, STANDSTILL, TRANSITION, ModeMachine
from twin.campaign.ride import ride_seed, run_ride

# With the early handover too, as the twelfth session's campaign rode it.
TURNED = with_opt_in("early_handover", "turned_start")
EARLY = with_opt_in("early_handover")


def _starting(c) -> ModeMachine:
    m = ModeMachine(c)
    assert m.update(True, 0.0, HALF_PI) == TRANSITION and m.direction == "start"
    return m


@pytest.mark.parametrize("upright,still", [(False, True), (True, False)])
def test_a_start_whose_body_stops_being_upright_or_still_before_the_wheel_has_turned_goes_back_to_standstill(upright, still):
    c = TURNED.mode
    m = _starting(c)
    m.update(True, 0.05, 1.0, upright=upright, still=still)
    assert m.mode == TRANSITION and m.direction == "stop"
    assert m.update(True, 0.0, HALF_PI, upright=upright, still=still) == STANDSTILL
    assert m.start_wait == ("lean" if not upright else "spin")  # ... and waits there, saying why


def test_once_the_wheel_has_turned_the_start_goes_on_whatever_the_body_does():
    c = TURNED.mode
    m = _starting(c)
    m.update(True, 0.1, c.locomotion_on_steer_rad - 0.01, upright=False, still=False)
    assert m.mode == TRANSITION and m.direction == "start"
    assert m.update(True, c.locomotion_on_speed_mps, 0.5, upright=False, still=False) == LOCOMOTION


def test_without_it_a_start_swings_on_with_the_body_thrown():
    m = _starting(ControlConfig().mode)  # the default
    m.update(True, 0.05, 1.0, upright=False, still=False)
    assert m.mode == TRANSITION and m.direction == "start"


def test_a_lean_thrown_as_the_throttle_opens_does_not_throw_the_start_onto_an_outrigger():
    """Ride aggressive #6 (105 kg): full throttle held, a full lean and full steer thrown 0.4 s
    before the start wait let the start go as the body swung through upright. The rear wheel swung
    from +pi/2 through 0 to -0.9 rad in 0.45 s while the roll grew 0.002 -> 0.045 rad; the
    locomotion law got it at 0.4 m/s at its clamp and the robot touched an outrigger at 7.58 s.
    With the start sent back to wait, it rides off the outriggers."""
    seed = ride_seed("aggressive", 6)
    without = run_ride("aggressive", seed, 9.0, keep_trace="never", control=EARLY)
    assert without["first_contact_t"] == pytest.approx(7.58, abs=0.05)
    with_it = run_ride("aggressive", seed, 9.0, keep_trace="never", control=TURNED)
    assert with_it["contact_free"] and not with_it["capsized"]
