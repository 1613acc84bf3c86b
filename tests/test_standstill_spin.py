"""A lean request held at standstill gives way to the spin it drives (ours, kept in the protected
controller: docs/governor.md). At standstill P1y = P1yd != 0 is held only by a support that keeps
accelerating, so the remote's lean held one way pirouettes the robot ever faster until it falls;
from half of GovernorConfig.standstill_spin_max_rps the request gives way."""

from __future__ import annotations

import numpy as np
import pytest

import dataclasses
import math

from control import standstill
from control.config import ControlConfig, GovernorConfig
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def test_the_spin_share_is_zero_below_half_the_limit_and_whole_at_it():
    lim = 1.2
    driving = dict(p1yd_m=0.05, v_ry_mps=1.0)  # the request pushes the support the way it spins
    shares = [standstill.spin_share(r, spin_max_rps=lim, **driving) for r in (0.0, 0.3, 0.6, 0.9, 1.2, 2.0, -0.9, -2.0)]
    assert shares[:3] == [0.0, 0.0, 0.0]
    assert shares[3] == pytest.approx(0.5) and shares[6] == pytest.approx(0.5)
    assert shares[4:6] == [1.0, 1.0] and shares[7] == 1.0
    assert standstill.spin_share(5.0, spin_max_rps=0.0, **driving) == 0.0  # 0 turns the addition off


def test_a_lean_request_that_brakes_the_spin_is_left_alone():
    assert standstill.spin_share(2.0, p1yd_m=0.05, v_ry_mps=-1.0, spin_max_rps=1.2) == 0.0
    assert standstill.spin_share(2.0, p1yd_m=0.0, v_ry_mps=1.0, spin_max_rps=1.2) == 0.0


def _hold_remote_lean(p1yd_m: float, seconds: float, control=None) -> tuple[float, str, float]:
    tw = Twin(rider=False, seed=3, control=control)
    tw.set_remote(enabled=True)
    tw.step(1.0)
    tw.set_remote(p1yd_m=p1yd_m, enabled=True)
    peak_r, mode, p1yd_last = 0.0, "", 0.0
    for _ in range(int(seconds / 0.1)):
        st = tw.step(0.1)
        peak_r, mode = max(peak_r, abs(st["yaw_rate_rps"])), st["mode"]
        p1yd_last = tw.controller.t["p1yd_m"]
    return peak_r, mode, p1yd_last


@pytest.mark.parametrize("p1yd_m", [0.06, -0.06])
def test_a_remote_lean_held_at_standstill_spins_the_robot_no_faster_than_the_limit(p1yd_m):
    lim = GovernorConfig().standstill_spin_max_rps
    peak_r, mode, p1yd_applied = _hold_remote_lean(p1yd_m, 20.0)
    assert mode == "standstill"
    assert peak_r <= 1.1 * lim, f"spun to {peak_r:.2f} rad/s"
    assert 0.0 < p1yd_applied * np.sign(p1yd_m) < abs(p1yd_m)  # the lean is partly kept, never reversed


def test_without_the_limit_the_same_lean_spins_the_robot_up_until_it_falls():
    without = ControlConfig(governor=dataclasses.replace(GovernorConfig(), standstill_spin_max_rps=math.inf))
    peak_r, mode, _ = _hold_remote_lean(0.06, 20.0, control=without)
    # It falls, spinning well past the limit (at 1.8x it; the lean is held to the static roll bound, 0.052 m).
    assert mode == "fallen" and peak_r > 1.5 * GovernorConfig().standstill_spin_max_rps
