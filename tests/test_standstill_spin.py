"""A lean request held at standstill gives way to the spin it drives (ours, issue 15;
control/README.md, "Additions for riders"). At standstill P1y = P1yd != 0 is held only by a
support that keeps accelerating, so the remote's lean held one way pirouetted the robot ever
faster until it fell; from half of BalanceConfig.standstill_spin_max_rps the request gives way."""

from __future__ import annotations

import numpy as np
import pytest

from ablations import controller_without
from control import standstill
from control.config import BalanceConfig
from twin.campaign.ride import ride_seed, run_ride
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
    lim = BalanceConfig().standstill_spin_max_rps
    peak_r, mode, p1yd_applied = _hold_remote_lean(p1yd_m, 20.0)
    assert mode == "standstill"
    assert peak_r <= 1.1 * lim, f"spun to {peak_r:.2f} rad/s"
    assert 0.0 < p1yd_applied * np.sign(p1yd_m) < abs(p1yd_m)  # the lean is partly kept, never reversed


def test_without_the_limit_the_same_lean_spins_the_robot_up_until_it_falls():
    peak_r, mode, _ = _hold_remote_lean(0.06, 20.0, control=controller_without(clamp_drive=False, yaw_wait=False,
                                                                                roll_brake=False))
    assert peak_r > 2.0 * BalanceConfig().standstill_spin_max_rps and mode == "fallen"


# Riderless campaign rides of the sixth session that fell without touching an outrigger: the remote
# held a lean at standstill and the robot pirouetted up (ride 36: 2.8 rad/s, then over at 16.2 s).
SPIN_RIDES = [(8, 52.71), (36, 16.17)]


@pytest.mark.parametrize("index,fallen_s", SPIN_RIDES)
def test_riderless_rides_that_spun_up_at_standstill_stay_up_with_the_spin_limit(index, fallen_s):
    seed, seconds = ride_seed("riderless", index), fallen_s + 1.0
    without = run_ride("riderless", seed, seconds, keep_trace="never", control=controller_without(
        clamp_drive=False, yaw_wait=False, roll_brake=False))
    assert without["capsized"] and without["fallen_t"] == pytest.approx(fallen_s, abs=0.01)
    with_it = run_ride("riderless", seed, seconds, keep_trace="never")
    assert not with_it["capsized"]
