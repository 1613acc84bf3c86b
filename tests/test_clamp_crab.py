"""The front wheel crabs while the rear steer is at its clamp (eleventh session, issue 15;
control/README.md, "Additions for riders"). At the 0.9 rad clamp the turned rear wheel moves the
support sideways at a fixed V_ox sin(delta_r), and the yaw it brings, r = -V_ry / L, pushes the body
outward: the crawl at the clamp was a third of the aggressive rider's first contacts. The front
wheel turned the same way moves the support further and takes yaw out."""

from __future__ import annotations

import pytest

from ablations import SINCE_16, default_without
from control.config import ControlConfig
from control.controller import Controller
from twin.campaign.ride import ride_seed, run_ride
from twin.twin import nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)
DT_S = 0.002


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_at_the_clamp_the_front_wheel_turns_toward_the_rear_wheels_side_at_the_servo_rate_and_back(side):
    c = ControlConfig()
    ctl = Controller(G, c)
    ctl.rear_steer_target_rad = side * c.balance.locomotion_steer_max_rad
    ctl.at_clamp = True
    rider_steer = -side * 0.05  # the rider steers the other way
    for _ in range(50):  # 0.1 s
        delta_f = ctl._clamp_crab(rider_steer, DT_S)
    assert ctl.crab_rad == pytest.approx(side * c.envelope.delta_f_rate_max_rps * 0.1)
    assert delta_f == pytest.approx(rider_steer + ctl.crab_rad)
    assert "steer" in ctl.envelope.status.limited
    for _ in range(2000):  # long at the clamp: the crab takes the wheel's range, added to the rider's steer
        delta_f = ctl._clamp_crab(rider_steer, DT_S)
    assert ctl.crab_rad == pytest.approx(side * c.drive.front_steer_max_rad)
    assert delta_f == pytest.approx(rider_steer + ctl.crab_rad)
    assert ctl._clamp_crab(side * 0.1, DT_S) == pytest.approx(side * c.drive.front_steer_max_rad)  # within the range
    ctl.at_clamp = False  # off the clamp: back at the same rate, to the rider's steer
    for _ in range(50):
        ctl._clamp_crab(rider_steer, DT_S)
    assert ctl.crab_rad == pytest.approx(side * (c.drive.front_steer_max_rad - c.envelope.delta_f_rate_max_rps * 0.1))
    for _ in range(1000):
        delta_f = ctl._clamp_crab(rider_steer, DT_S)
    assert ctl.crab_rad == 0.0 and delta_f == pytest.approx(rider_steer)


def test_without_the_crab_the_front_wheel_keeps_the_riders_steer_at_the_clamp():
    ctl = Controller(G, default_without("clamp_crab"))
    ctl.rear_steer_target_rad, ctl.at_clamp = 0.9, True
    assert ctl._clamp_crab(-0.05, DT_S) == -0.05


def test_a_crawl_at_the_clamp_after_a_brake_in_a_turn_stays_off_the_outriggers_with_the_crab():
    """Ride aggressive #4 (101 kg): braking from 0.9 m/s with the steer thrown the other way put the
    rear wheel at its clamp at 0.5 m/s; without the crab it sat there 1.5 s, the rider's steer took
    the front wheel to 0.28 rad the other way, and it rolled onto an outrigger at 7.17 s. The
    fifteenth session's widening clamp saves this ride too, so both rides here are without it."""
    seed = ride_seed("aggressive", 4)
    without = run_ride("aggressive", seed, 9.0, keep_trace="never", control=default_without("clamp_crab", "clamp_widen", *SINCE_16))
    assert without["first_contact_t"] == pytest.approx(7.17, abs=0.05)
    with_it = run_ride("aggressive", seed, 9.0, keep_trace="never", control=default_without("clamp_widen", *SINCE_16))
    assert with_it["contact_free"] and not with_it["capsized"]
