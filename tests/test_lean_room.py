"""A held lean leaves room for its reversal (ours, issue 15; EnvelopeConfig.held_disturbance_share).

The speed allowance (Envelope.speed_allowance_mps) slows the robot until a held disturbance uses
only a share of the roll budget. The aggressive rider flips a full lean to the other side at
once: a step of twice the lean, at the speed the first lean allowed. With 0.8 of the budget for
the held lean that reversal at full throttle rolled the robot onto its outriggers; with 0.35 it
does not."""

from __future__ import annotations


import pytest

from ablations import SINCE_16, default_without
from twin.limits import LEAN_RANGE_RAD
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

FULL_LEAN_RAD = LEAN_RANGE_RAD[1]


def _full_throttle_lean_reversal(control=None) -> tuple[float, int, float]:
    """Full throttle for 12 s, then a full lean held 4 s and flipped to the other side for 4 s.
    Returns (peak |phi_b| after the first lean, outrigger contacts, V_ox at the end of the held lean)."""
    tw = Twin(seed=1, control=control)
    tw.reset()
    peak, v_held = 0.0, 0.0
    for k in range(2000):
        t = k * 0.01
        lean = 0.0 if t < 12.0 else (FULL_LEAN_RAD if t < 16.0 else -FULL_LEAN_RAD)
        tw.set_rider(throttle=1.0, steer=0.0, lean_rad=lean)
        st = tw.step(0.01)
        if t >= 12.0:
            peak = max(peak, abs(st["roll_rad"]))
        if abs(t - 15.99) < 1e-6:
            v_held = st["v_ox_mps"]
    events = st["outrigger_events"]
    tw.close()
    return peak, events, v_held


def test_a_full_lean_reversed_at_full_throttle_stays_off_the_outriggers():
    peak, events, v_held = _full_throttle_lean_reversal()
    assert events == 0 and peak < 0.088
    # The held lean was slowed to its allowance, well below top speed (2.2 m/s).
    assert v_held < 1.3


def test_with_the_held_lean_at_most_of_the_budget_the_reversal_reaches_the_outriggers():
    # Found with the eighth session's budget (0.68 of the outriggers): at the seventeenth's 0.62,
    # 0.8 of it no longer reaches them in this manoeuvre.
    wide = default_without("lean_room", *SINCE_16)  # held share 0.8 (the eighth session's), budget 0.68
    peak, events, v_held = _full_throttle_lean_reversal(wide)
    assert events > 0
    assert v_held > 1.5


@pytest.mark.parametrize("lean_share", (1 / 3, 2 / 3))
def test_a_partial_lean_keeps_more_speed(lean_share):
    """The allowance follows the held lean: a third of a full lean barely slows the robot."""
    tw = Twin(seed=0)
    env = tw.controller.envelope
    full = 0.096  # m/s^2: a full lean's d = omega^2 e (control/README.md)
    env.d_slow_mps2 = full
    v_full = env.speed_allowance_mps(2.2)
    env.d_slow_mps2 = lean_share * full
    assert env.speed_allowance_mps(2.2) > v_full + 0.4
    tw.close()
