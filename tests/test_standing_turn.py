"""The standing turn (ours, control/standstill.py): at standstill the protected controller turns the
robot in place with the grip's steer, about its front contact, and stops turning when the steer is
let go or a start is asked for."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from control import standstill
from control.config import ControlConfig
from twin import Twin

pytestmark = pytest.mark.sim


def test_the_support_moves_right_to_turn_left_at_its_distance_from_the_front_contact():
    assert standstill.standing_turn_support_velocity(0.3, 1.2) == pytest.approx(-0.36)
    assert standstill.standing_turn_support_velocity(-0.3, 1.2) == pytest.approx(0.36)
    assert standstill.standing_turn_support_velocity(0.0, 1.2) == 0.0


def _ride(tw: Twin, seconds: float, **rider) -> dict:
    tw.set_rider(**rider)
    out = {"t": [], "yaw": [], "roll": [], "mode": []}
    for _ in range(int(round(seconds / 0.01))):
        s = tw.step(0.01)
        out["t"].append(s["t"])
        out["yaw"].append(s["yaw_rate_rps"])
        out["roll"].append(s["roll_rad"])
        out["mode"].append(s["mode"])
    return {k: np.array(v) if k != "mode" else v for k, v in out.items()}


@pytest.mark.parametrize("steer", [1.0, -1.0])
def test_full_steer_at_standstill_turns_in_place_at_the_rate_asked_without_contact(steer):
    tw = Twin(rider=True, seed=0)
    _ride(tw, 2.0)
    r = _ride(tw, 12.0, steer=steer)
    rate = tw.control_config.balance.standing_turn_rate_rps
    late = r["yaw"][-600:]
    assert set(r["mode"]) == {"standstill"}
    assert np.sign(np.mean(late)) == steer  # + steer (left) turns left
    assert abs(np.mean(late)) == pytest.approx(rate, rel=0.15)
    assert np.max(np.abs(r["roll"])) < 0.03 and tw.outrigger_events == 0
    assert abs(tw.state()["v_ox_mps"]) < 0.05  # in place: the robot does not creep off


def test_letting_the_steer_go_stops_the_turn_and_a_start_waits_for_it_to_run_out():
    tw = Twin(rider=True, seed=1)
    _ride(tw, 2.0)
    _ride(tw, 6.0, steer=1.0)
    # Let go, the support feedback brings the rear wheel to rest at its own pace (its slowest
    # poles near -0.8/s): within 4 s the turn is down to a tenth.
    r = _ride(tw, 4.0)
    assert np.max(np.abs(r["yaw"][-20:])) < 0.1 * tw.control_config.balance.standing_turn_rate_rps
    _ride(tw, 4.0, steer=1.0)
    # A start asked for mid-turn: the turn runs out (at most 3.5 s, above), then the start (about 1 s).
    r = _ride(tw, 6.0, throttle=0.5, steer=1.0)
    assert "locomotion" in r["mode"] and r["mode"].index("locomotion") * 0.01 < 5.0, r["mode"][::50]
    first = r["mode"].index("transition")
    assert "standstill" not in r["mode"][first:]  # one start, not aborted and tried again
    assert tw.outrigger_events == 0


def test_without_the_standing_turn_the_steer_does_nothing_at_standstill():
    base = ControlConfig()
    off = dataclasses.replace(base, balance=dataclasses.replace(base.balance, standing_turn_rate_rps=0.0))
    tw = Twin(rider=True, seed=0, control=off)
    _ride(tw, 2.0)
    r = _ride(tw, 8.0, steer=1.0)
    assert np.max(np.abs(r["yaw"][-300:])) < 0.03


def test_the_paper_controller_has_no_standing_turn_and_ignores_it():
    tw = Twin(rider=True, seed=0, controller="paper")
    _ride(tw, 2.0)
    _ride(tw, 3.0, steer=1.0)
    assert tw.controller.standing_turn_rps == 0.0
