"""Ours (the mode machine's, control/mode.py): until the rear wheel has turned, a start is not committed. A start leaves standstill with the rear wheel sideways
(delta_r = +-pi/2). A lean thrown as the throttle opens asks the support to accelerate toward the
side the wheel does not point to, and the transition's vectoring swings the wheel through
delta_r = 0, where a torque moves the contact only forward: the body falls freely for a few tenths
of a second, and the locomotion law took over a body already thrown out of the turn it then had to
hold at the rear steer's clamp."""

from __future__ import annotations

import dataclasses

import pytest

from control.config import ControlConfig
from control.mode import DIRECTIONS, FEET, HALF_PI, LEAN, LOCOMOTION, ModeMachine, NO_WAIT, SPIN, STANDSTILL, START, STOP, TRANSITION
from twin.campaign.profiles import speed_holder_throttle
from twin.scenarios.library import SpeedRider
from twin.scenarios.recorder import Recorder
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

TURNED = ControlConfig()  # the default: with the early handover too, as the campaigns rode it
EARLY = dataclasses.replace(TURNED, mode=dataclasses.replace(TURNED.mode, start_waits_until_turned=False))
# The abort at the start wait's own bounds: the counter-case of start_abort_margin.
AT_1X = dataclasses.replace(TURNED, mode=dataclasses.replace(TURNED.mode, start_abort_margin=1.0))


def _starting(c) -> ModeMachine:
    m = ModeMachine(c)
    assert m.update(True, 0.0, HALF_PI) == TRANSITION and m.direction == START
    return m


@pytest.mark.parametrize("upright,still", [(False, True), (True, False)])
def test_a_start_whose_body_stops_being_upright_or_still_before_the_wheel_has_turned_goes_back_to_standstill(upright, still):
    c = TURNED.mode
    m = _starting(c)
    m.update(True, 0.05, 1.0, upright=upright, still=still, settled=False)
    assert m.mode == TRANSITION and m.direction == STOP
    assert m.update(True, 0.0, HALF_PI, upright=upright, still=still) == STANDSTILL
    assert m.start_wait == (LEAN if not upright else SPIN)  # ... and waits there, saying why


def test_a_start_whose_body_leaves_the_waits_bounds_but_stays_within_the_aborts_wider_ones_goes_on():
    c = TURNED.mode
    assert c.start_abort_margin > 1.0
    m = _starting(c)
    m.update(True, 0.05, 1.0, upright=False, still=False, settled=True)
    assert m.mode == TRANSITION and m.direction == START


def _start_directions(tw: Twin, rider, until_s: float) -> tuple[list[str], float]:
    """Step `tw` 10 ms at a time, `rider(state)` setting the inputs, until locomotion or `until_s`:
    the directions its start took on the way, and when it ended."""
    st = tw.state()
    directions = []
    while st["mode"] != LOCOMOTION and st["t"] < until_s:
        rider(st)
        st = tw.step(0.01)
        if st["mode"] == "transition" and DIRECTIONS[tw.controller.modes.direction] not in directions[-1:]:
            directions.append(DIRECTIONS[tw.controller.modes.direction])
    return directions, st["t"]


def _full_throttle_start(control: ControlConfig) -> tuple[list[str], float]:
    """Full throttle from 0.2 s after a reset (seed 0): once the attitude estimator has started (it
    starts 0.1 s after a reset; a start asked before it has goes back once, twin/README.md)."""
    tw = Twin(seed=0, control=control)
    tw.reset()
    tw.step(0.2)
    return _start_directions(tw, lambda st: tw.set_rider(throttle=speed_holder_throttle(1.5, st["v_ox_mps"], 0.5)), 2.0)


def test_a_plain_full_throttle_start_is_not_sent_back_by_its_own_motion():
    """A plain start goes on to locomotion without going back, as fast as without the turned start."""
    directions, t_loco = _full_throttle_start(TURNED)
    assert directions == ["start"]
    assert t_loco == pytest.approx(_full_throttle_start(EARLY)[1], abs=0.005)


def _cant_start(control: ControlConfig) -> tuple[list[str], str]:
    """Stand 4 s on the 2 deg cant, then ask for 1.5 m/s: the directions the start takes, and the
    mode at locomotion or 4 s later."""
    tw = Twin(rider=True, seed=0, terrain="cross_slope", terrain_angle_rad=0.035, control=control)
    rider = SpeedRider(tw)
    Recorder(tw).run(4.0, rider)
    rider.v_target = 1.5
    directions, _ = _start_directions(tw, rider, 8.0)
    return directions, tw.state()["mode"]


def test_on_the_cant_a_start_goes_at_once_where_the_waits_own_bounds_sent_it_back():
    """On the 2 deg cant the standing robot leans on the road and turns slowly. With the abort at
    the wait's own bounds its start went back twice and went only 2.2 s
    later, while the robot turned on (1.0 rad instead of 0.5 at 1.5 m/s; the cant run then
    crossed the slope 57 deg off its fall line). At twice them, it goes at once."""
    assert _cant_start(TURNED) == (["start"], "locomotion")
    assert _cant_start(AT_1X)[0][:3] == ["start", "stop", "start"]


def test_once_the_wheel_has_turned_the_start_goes_on_whatever_the_body_does():
    c = TURNED.mode
    m = _starting(c)
    m.update(True, 0.1, c.locomotion_on_steer_rad - 0.01, upright=False, still=False)
    assert m.mode == TRANSITION and m.direction == START
    assert m.update(True, c.locomotion_on_speed_mps, 0.5, upright=False, still=False) == LOCOMOTION




