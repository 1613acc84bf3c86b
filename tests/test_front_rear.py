"""The opt-in locomotion law with both steered wheels (control/front_rear.py, ours): design checks and MuJoCo rides."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from control import front_rear
from control.config import ControlConfig, FrontRearConfig
from twin.campaign import InputTrace, replay, run_ride
from twin.campaign.profiles import speed_holder_throttle
from twin.twin import Twin, nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)
W2 = G.omega_rps**2
FULL_LEAN_D = 0.14  # m/s^2: what the observer measures for a full 0.3 rad lean in MuJoCo (docs/ROBUSTNESS.md)


def test_the_riccati_gains_solve_the_equation_and_stabilise_every_speed_of_the_grid():
    c = FrontRearConfig()
    table = front_rear.GainTable(G.omega_rps, G.l_m, G.l_f_m, c)
    assert table.closed_loop_max_re < 0.0  # every eigenvalue at every grid speed
    for v, k in zip(table.speeds, table.gains):  # the integral acts where the front has authority
        if v >= 1.0:
            a, b = front_rear.model(G.omega_rps, v, G.l_m, G.l_f_m)
            assert np.linalg.eigvals(a - b @ k).real.max() < -0.1, v
    for v in (0.3, 1.0, 2.2):
        a, b = front_rear.model(G.omega_rps, v, G.l_m, G.l_f_m)
        q, r = front_rear.weights(c, v)
        p = front_rear.care(a, b, q, r)
        assert np.linalg.eigvalsh(p).min() > 0  # the stabilising solution is positive definite
        residual = a.T @ p + p @ a - p @ b @ np.linalg.solve(r, b.T) @ p + q
        assert np.abs(residual).max() < 1e-6 * np.abs(q).max()


def test_the_rear_steer_alone_has_a_right_half_plane_zero_and_the_front_steer_does_not():
    for v in (0.5, 1.5, 2.2):
        a, b = front_rear.model(G.omega_rps, v, G.l_m, G.l_f_m)
        a3 = a[:4, :4]
        for col, sign in ((0, +1), (1, -1)):  # rear: zero at +V/L_f; front: zero at -V/L_r
            z = sign * v / (G.l_f_m if col == 0 else G.l_m - G.l_f_m)
            g = (np.linalg.solve(z * np.eye(4) - a3, b[:4, [col]]))[0, 0] if abs(z) > 1e-9 else None
            assert abs(g) < 1e-9  # P1y's transfer from that input vanishes there


@pytest.mark.parametrize("steer,d", [(1.0, 0.0), (-1.0, 0.0), (0.0, FULL_LEAN_D), (1.0, -FULL_LEAN_D), (0.3, 0.05)])
def test_the_lean_target_stays_in_the_budget_and_turns_into_a_lean_at_speed(steer, d):
    limit = 0.065
    fast = front_rear.lean_target(steer, None, limit, d, G.omega_rps, lean_accel_max_mps2=10.0)
    crawl = front_rear.lean_target(steer, None, limit, d, G.omega_rps, lean_accel_max_mps2=0.0, steer_accel_max_mps2=0.0)
    assert abs(fast) <= limit + 1e-12 and abs(crawl) <= limit + 1e-12
    assert fast == pytest.approx(max(-limit, min(limit, steer * limit)))  # at speed: the steer's lean, a lean turns
    assert crawl == pytest.approx(-d / W2)  # at a crawl and no room to turn: the body carries the lean


@pytest.mark.parametrize("v", [1.0, 2.0])
def test_full_steer_turns_the_robot_at_every_speed_without_contact(v):
    tw = Twin(seed=1, control=ControlConfig(locomotion_law="front_rear"))
    st, yaws, peak = tw.reset(), [], 0.0
    for k in range(int(14 / 0.01)):
        t = k * 0.01
        tw.set_rider(steer=1.0 if t > 6 else 0.0, throttle=speed_holder_throttle(v, st["v_ox_mps"], 0.5))
        st = tw.step(0.01)
        peak = max(peak, abs(st["roll_rad"])) if t > 6 else peak
        if t > 11:
            yaws.append(st["yaw_rate_rps"])
    kinematic = v * math.tan(FrontRearConfig().steer_turn_max_rad) / G.l_m  # the front wheel's turn at its steady share
    assert np.mean(yaws) > 0.8 * kinematic and st["outrigger_events"] == 0 and peak < 0.07


def test_braking_waits_for_the_body_to_stand_up():
    c = FrontRearConfig()
    assert front_rear.brake_share(c, 0.0) == 1.0
    assert front_rear.brake_share(c, 0.1) == pytest.approx(c.brake_share_min)
    shares = [front_rear.brake_share(c, r) for r in np.linspace(0.0, 0.1, 21)]
    assert shares == sorted(shares, reverse=True)


def _lean_ride(law: str, v: float, lean_from: float, lean_to: float, mass: float = 70.0):
    tw = Twin(seed=1, rider_mass_kg=mass, control=ControlConfig(locomotion_law=law))
    st = tw.reset()
    peak, yaw_after = 0.0, []
    for k in range(int(16 / 0.01)):
        t = k * 0.01
        lean = 0.0 if t <= 6 else (lean_from if t < 10 else lean_to)
        tw.set_rider(lean_rad=lean, throttle=speed_holder_throttle(v, st["v_ox_mps"], 0.5))
        st = tw.step(0.01)
        if t > 6:
            peak = max(peak, abs(st["roll_rad"]))
        if t > 14:
            yaw_after.append(st["yaw_rate_rps"])
    return peak, st, float(np.mean(yaw_after))


@pytest.mark.parametrize("v", [1.0, 2.0])
def test_a_full_lean_thrown_from_side_to_side_never_touches_an_outrigger(v):
    peak, st, _ = _lean_ride("front_rear", v, -0.3, 0.3)
    assert st["law"] == "front_rear" and st["mode"] == "locomotion"
    assert st["outrigger_events"] == 0 and peak < 0.06, peak  # the paper's law: contact at both speeds


def test_a_held_lean_at_speed_keeps_the_body_upright_and_turns_into_the_lean():
    peak, st, yaw = _lean_ride("front_rear", 2.0, 0.0, 0.3)
    assert peak < 0.03 and abs(st["roll_rad"]) < 0.006
    assert yaw > 0.02  # leaning to +y (left) turns left; the paper's law turns right and counter-rolls


def test_a_front_rear_ride_replays_exactly():
    rec = run_ride("aggressive", 11, 6.0, keep_trace="always", law="front_rear")
    trace = InputTrace.from_json(rec["trace"])
    assert trace.plant.law == "front_rear"
    first, second = replay(trace), replay(InputTrace.from_json(rec["trace"]))
    assert json.dumps(first, sort_keys=True) == json.dumps(second, sort_keys=True)
    assert first["law"] == "front_rear" and first["outrigger_events"] == rec["outrigger_events"]
    assert first["t"] == pytest.approx(rec["seconds"])


def test_an_unknown_law_is_refused():
    with pytest.raises(ValueError, match="locomotion_law"):
        Twin(control=ControlConfig(locomotion_law="bicycle"))
