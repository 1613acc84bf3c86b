"""The front steer slows with speed (ours, issue 15; control/envelope.py, docstring item 3).

The front steer's rate term (L_r/L) V_ox delta_f_dot pushes the pendulum like a lean for as long
as the steer moves; a full steer reversal at the servo's 0.6 rad/s peaked past the roll budget at
0.9-1.2 m/s. EnvelopeConfig.steer_rate_accel_max_mps2 holds that push to half a full lean's."""

from __future__ import annotations

import pytest

from ablations import controller_without
from control.config import ControlConfig
from twin.campaign.profiles import speed_holder_throttle
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def test_the_steer_rate_is_the_servos_at_a_crawl_and_holds_the_push_at_speed():
    tw = Twin(seed=0)
    env, g, cfg = tw.controller.envelope, tw.geometry, ControlConfig().envelope
    assert env.delta_f_rate_limit_rps(0.1) == cfg.delta_f_rate_max_rps
    for v in (0.5, 0.9, 1.5, 2.2):
        push = (g.l_m - g.l_f_m) / g.l_m * v * env.delta_f_rate_limit_rps(v)
        assert push == pytest.approx(cfg.steer_rate_accel_max_mps2)
    tw.close()


def _reversal_peak_roll(v_mps: float, rider: bool, control=None) -> float:
    """Full steer one way for 4 s at v, then full steer the other way: the peak |phi_b| after it."""
    tw = Twin(rider=rider, seed=1, control=control)
    st, peak = tw.reset(), 0.0
    for k in range(1600):
        t = k * 0.01
        steer = 0.0 if t < 6.0 else (-1.0 if t < 10.0 else 1.0)
        if rider:
            tw.set_rider(throttle=speed_holder_throttle(v_mps, st["v_ox_mps"], 0.3), steer=steer)
        else:
            tw.set_remote(throttle=v_mps / tw.control_config.drive.remote_speed_max_mps, steer=steer, enabled=True)
        st = tw.step(0.01)
        if t >= 9.9:
            peak = max(peak, abs(st["roll_rad"]))
    budget = tw.controller.envelope.roll_budget_rad
    tw.close()
    return peak / budget


@pytest.mark.parametrize("v_mps,rider", [(0.9, False), (1.2, True)])
def test_a_full_steer_reversal_stays_inside_the_roll_budget(v_mps, rider):
    assert _reversal_peak_roll(v_mps, rider) < 1.0
    # With the servo's rate at every speed (the sixth session's controller) the same reversal overshoots.
    assert _reversal_peak_roll(v_mps, rider, control=controller_without(
        clamp_drive=False, yaw_wait=False, roll_brake=False, spin_limit=False)) > 1.0
