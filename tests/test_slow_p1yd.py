"""The remote's P1yd moves slowly in locomotion (ours, sixteenth session; control/README.md,
"Additions for riders"; EnvelopeConfig.p1yd_rate_max_mps). A P1yd step asks the steering law of
Eq. (u_run) to steer away from the new lean before it can reach it; with the turn the remote's
steer asks for at 0.7-1 m/s, the rear steer swung across and the roll overshot to the
outriggers (all five riderless contacts of the fifteenth campaign)."""

from __future__ import annotations

import pytest

from ablations import SINCE_16, default_without
from control.config import ControlConfig, EnvelopeConfig
from control.controller import Controller
from control.envelope import Envelope
from twin.campaign.ride import ride_seed, run_ride
from twin.twin import nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(False, 70.0)  # riderless: the mass is not used
C = ControlConfig()
DT_S = 0.002


def _envelope() -> Envelope:
    """The envelope as the controller builds it from the defaults (one construction path)."""
    return Controller(G, C, rider_present=False).envelope


def test_in_locomotion_a_p1yd_step_is_followed_at_the_rate_limit():
    rate = EnvelopeConfig().p1yd_rate_max_mps
    assert rate == pytest.approx(0.05)
    # Inside the governor's bound at 0.5 m/s (0.0146 m; 0.018 m with 0.6 rad of steady rear steer
    # until the eighteenth session, when this was 0.015): only the rate acts.
    env, target = _envelope(), 0.012
    seen = []
    for _ in range(int(0.6 / DT_S)):
        _, p1yd, _ = env.step(0.5, 0.0, target, None, 0.0, DT_S)
        seen.append(p1yd)
    assert seen[int(0.2 / DT_S) - 1] == pytest.approx(rate * 0.2, rel=1e-6)  # 0.01 m after 0.2 s
    assert seen[-1] == pytest.approx(target)  # there after 0.24 s
    assert all(b - a <= rate * DT_S + 1e-12 for a, b in zip(seen, seen[1:]))


def test_at_standstill_a_p1yd_step_is_taken_at_once():
    env = _envelope()
    _, p1yd = env.step_standstill(0.02, DT_S)
    assert p1yd == pytest.approx(0.02)


def test_a_p1yd_step_in_a_full_steer_turn_rides_on_with_the_slow_p1yd():
    """Riderless #21 of the fifteenth campaign: at 0.95 m/s in a full-steer turn the remote's P1yd
    steps from -0.01 to +0.05 m with more throttle; the rear steer runs from -0.59 to -0.82 rad and
    the robot touches an outrigger at 8.45 s with the fifteenth session's 0.25 m/s."""
    seed = ride_seed("riderless", 21)
    without = run_ride("riderless", seed, 12.0, keep_trace="never", control=default_without("slow_p1yd", *SINCE_16))
    assert without["first_contact_t"] == pytest.approx(8.45, abs=0.05)
    with_it = run_ride("riderless", seed, 12.0, keep_trace="never")
    assert with_it["contact_free"] and not with_it["capsized"]
