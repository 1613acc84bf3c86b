"""The controller's stages, each on its own (issue 13, item 4): estimate (sensors -> the paper's
quantities), arbitrate (who drives), the mode stage, the two balance laws, named telemetry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control.controller import Controller, LawOutput, RemoteCommand, Sensors, Telemetry
from control.config import ControlConfig, DriveConfig
from control.estimation import estimate
from control.inputs import arbitrate
from control.mode import HALF_PI, LOCOMOTION, STANDSTILL, TRANSITION
from twin.twin import nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)


def sensors(roll=0.0, roll_rate=0.0, delta_r=HALF_PI, wheel=0.0, pull=0.0, steer=0.0) -> Sensors:
    q = np.array([math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0])
    return Sensors(q, np.array([roll_rate, 0.0, 0.0]), 0.0, delta_r, wheel, {}, steer, pull)


def test_estimate_gives_the_papers_quantities_from_the_sensors():
    e = estimate(sensors(roll=0.02, roll_rate=0.1, delta_r=0.3, wheel=4.0), G)
    assert e.roll_rad == pytest.approx(0.02) and e.roll_rate_rps == pytest.approx(0.1)
    assert e.p1y_m == pytest.approx(-G.l_eq_m * math.sin(0.02))  # P1y = -l_eq sin(phi_b)
    assert e.v_ox_mps == pytest.approx(G.r_r_m * 4.0 * math.cos(0.3))
    assert e.v_ry_mps == pytest.approx(G.r_r_m * 4.0 * math.sin(0.3))  # Eq. (V_ry)
    assert e.v_by_mps == pytest.approx(e.p1y_dot_mps + (G.l_f_m / G.l_m) * e.v_ry_mps)  # Eq. (V_by)


@pytest.mark.parametrize("rider,enabled,want_source", [(True, False, "grip"), (True, True, "grip"),
                                                        (False, True, "remote"), (False, False, "nobody")])
def test_arbitrate_takes_the_rider_or_the_enabled_remote_or_nobody(rider, enabled, want_source):
    remote = RemoteCommand(p1yd_m=0.05, throttle=0.8, steer=-0.4, enabled=enabled)
    d = arbitrate(0.6, 0.3, remote, rider, 0.5, DriveConfig(), 0.05)
    if want_source == "grip":
        assert (d.use_remote, d.wants_motion, d.steer, d.p1yd_request_m) == (False, True, 0.3, 0.0)
        assert d.tau_demand_nm == pytest.approx(0.6 * DriveConfig().tau_rider_max_nm)
    elif want_source == "remote":
        assert (d.use_remote, d.wants_motion, d.steer, d.p1yd_request_m) == (True, True, -0.4, 0.05)
    else:
        assert (d.use_remote, d.tau_demand_nm, d.wants_motion, d.steer, d.p1yd_request_m) == (False, 0.0, False, 0.0, 0.0)


def test_the_mode_stage_starts_on_throttle_and_hands_over_to_locomotion_resetting_the_vef():
    c = Controller(G, ControlConfig())
    go = arbitrate(0.5, 0.0, RemoteCommand(), True, 0.0, c.config.drive, c.config.mode.throttle_start)
    assert c._mode(estimate(sensors(), G), go, False) == TRANSITION
    c.vef.v_byd_mps = 0.3
    rolling = estimate(sensors(delta_r=0.1, wheel=2.0), G)  # 0.6 m/s, wheel near straight
    assert c._mode(rolling, go, False) == LOCOMOTION
    assert c.vef.v_byd_mps == 0.0 and c.rear_steer_target_rad == pytest.approx(0.1)


def test_the_standstill_law_pushes_the_support_under_a_falling_mass():
    c = Controller(G, ControlConfig())
    idle = arbitrate(0.0, 0.0, RemoteCommand(), True, 0.0, c.config.drive, c.config.mode.throttle_start)
    left = c._standstill_or_transition(estimate(sensors(roll=-0.02), G), idle, STANDSTILL, 0.002)  # mass toward +y
    right = c._standstill_or_transition(estimate(sensors(roll=+0.02), G), idle, STANDSTILL, 0.002)
    assert isinstance(left, LawOutput) and left.u_mps2 > 0 > right.u_mps2  # Eq. (u_DCM) follows the mass
    assert left.tau_nm > 0 > right.tau_nm and left.delta_f_rad == 0.0


def test_the_locomotion_law_steers_within_its_clamp_and_names_its_telemetry():
    c = Controller(G, ControlConfig())
    c.modes.mode = LOCOMOTION
    e = estimate(sensors(roll=0.03, delta_r=0.0, wheel=5.0), G)
    d = arbitrate(0.3, 0.0, RemoteCommand(), True, e.v_ox_mps, c.config.drive, c.config.mode.throttle_start)
    c.vef.reset(e.v_by_mps)
    for _ in range(50):
        law = c._locomotion(e, d, 0.0, 0.002)
    assert all(math.isfinite(x) for x in law)
    assert abs(c.rear_steer_target_rad) <= c.config.balance.locomotion_steer_max_rad
    c.step(sensors(roll=0.03, delta_r=0.0, wheel=5.0, pull=0.3), RemoteCommand(), 0.002)
    assert tuple(c.t) == Telemetry._fields and c.t["delta_r_cmd_rad"] == c.rear_steer_target_rad
