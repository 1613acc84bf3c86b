"""The clamp drive (ours, kept in the protected controller: docs/governor.md).

At the rear steer's 0.9 rad clamp the steering law of Eq. (u_run) can turn the wheel no further,
so its V_ry_dot comes from the wheel's own acceleration, R_r omega_r_dot sin(delta_r)
(locomotion.clamp_drive_torque); above GovernorConfig.crawl_speed_mps only where it drives less
than the rider. The governor keeps the rear steer off the clamp on its model; a hard brake in a
full-steer turn with a lean, then going on at a crawl, reaches it in MuJoCo.
"""

from __future__ import annotations

import math

import pytest

from control import locomotion
from control.controller import Controller
from twin.campaign.profiles import speed_holder_throttle
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

M_Y_R_KGM = 28.0  # m_y,rear R_r of the robot, about 186 kg x 0.15 m


@pytest.mark.parametrize("delta_r", [0.9, -0.9, 0.6])
@pytest.mark.parametrize("u", [3.0, -3.0])
def test_the_clamp_torque_realises_the_laws_v_ry_dot_through_the_wheel(delta_r, u):
    tau = locomotion.clamp_drive_torque(u, delta_r, M_Y_R_KGM, lateral_authority_min=0.5)
    # The torque accelerates the contact along the wheel at tau / (m_y R_r); its sideways part is V_ry_dot.
    assert (tau / M_Y_R_KGM) * math.sin(delta_r) == pytest.approx(u)
    # Rolling forward with the wheel at +0.9 rad, more V_ry takes more speed, not a brake.
    assert (tau > 0) == (u * delta_r > 0)


def test_the_clamp_torque_keeps_its_lateral_authority_bounded_near_straight():
    tau = locomotion.clamp_drive_torque(1.0, 0.01, M_Y_R_KGM, lateral_authority_min=0.5)
    assert tau == pytest.approx(M_Y_R_KGM / 0.5)


def brake_in_a_turn_then_crawl(rider_kg: float, clamp_drive: bool, monkeypatch) -> dict:
    """1 m/s, then a full brake with full steer right and a lean for 1 s, then on at a crawl, steer held."""
    if not clamp_drive:
        lim = 200.0
        monkeypatch.setattr(Controller, "_with_clamp_drive", lambda self, tau, u, e, which=True: max(-lim, min(lim, tau)))
    tw = Twin(rider_mass_kg=rider_kg, seed=0)
    s = tw.step(0.01)
    peak, clamp_ticks = 0.0, 0
    for seconds, command in ((8.0, lambda s: (0.0, speed_holder_throttle(1.0, s["v_ox_mps"], 0.5), 0.0)),
                             (1.0, lambda s: (-0.15, -1.0, -1.0)), (4.0, lambda s: (-0.15, 0.3, -1.0))):
        for _ in range(int(seconds / 0.01)):
            lean, throttle, steer = command(s)
            tw.set_rider(lean_rad=lean, throttle=throttle, steer=steer)
            s = tw.step(0.01)
            peak = max(peak, abs(s["roll_rad"]))
            clamp_ticks += "rear_steer" in s["envelope"]["limited"]
    return {"peak": peak, "contacts": s["outrigger_events"], "mode": s["mode"], "clamp_ticks": clamp_ticks}


@pytest.mark.parametrize("rider_kg", [60.0, 105.0])
def test_a_brake_in_a_turn_into_a_crawl_at_the_clamp_stays_off_the_outriggers_with_the_clamp_drive(rider_kg, monkeypatch):
    with_it = brake_in_a_turn_then_crawl(rider_kg, True, monkeypatch)
    assert with_it["clamp_ticks"] > 0  # it reached the clamp, and the state said so
    assert with_it["contacts"] == 0 and with_it["peak"] < 0.06, with_it


def test_without_the_clamp_drive_the_same_ride_rolls_four_times_as_far_and_a_heavy_rider_touches(monkeypatch):
    with_it = {kg: brake_in_a_turn_then_crawl(kg, True, monkeypatch) for kg in (60.0, 105.0)}
    without = {kg: brake_in_a_turn_then_crawl(kg, False, monkeypatch) for kg in (60.0, 105.0)}
    for kg in (60.0, 105.0):
        assert without[kg]["peak"] > 3.0 * with_it[kg]["peak"], (kg, with_it[kg], without[kg])
    assert without[105.0]["contacts"] > 0 and without[105.0]["peak"] > 0.088, without[105.0]
