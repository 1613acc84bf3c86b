"""Toe trajectories, ground clearance and LM inverse kinematics (paper Sec. III-B)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control.clearance import ground_clearance_depth
from control.config import GaitConfig, TrajectoryConfig
from control.ik import LevenbergMarquardtIK, forward_kinematics, jacobian
from control.trajectory import stance_fraction, toe_target
from twin.geometry import robot_geometry
from twin.model import load_model

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

GEOMETRY = robot_geometry(load_model())
CFG = TrajectoryConfig()
PI_OVER_W = GaitConfig().pi_over_w_traj_per_m
DUTY = {True: stance_fraction(CFG.w_traj_fore_m, PI_OVER_W), False: stance_fraction(CFG.w_traj_hind_m, PI_OVER_W)}
PHASES = np.linspace(0.0, 2 * math.pi, 400, endpoint=False)


def _depth(limb):
    return ground_clearance_depth(limb, GEOMETRY.l_h_m[limb], GEOMETRY.l_w_m, 0.0, CFG.l_clr_m)


def test_ground_clearance_equations_by_hand():
    phi = 0.05
    assert ground_clearance_depth("LF", 0.84, 0.27, phi) == pytest.approx(0.84 + 0.27 * math.tan(phi) - 0.05 * math.cos(phi))
    assert ground_clearance_depth("RF", 0.84, 0.27, phi) == pytest.approx(0.84 - 0.27 * math.tan(phi) - 0.05 * math.cos(phi))
    assert ground_clearance_depth("LH", 0.88, 0.25, phi) == pytest.approx(0.88 + 0.25 * math.tan(phi) - 0.05 * math.cos(phi))
    assert ground_clearance_depth("RH", 0.88, 0.25, -phi) == pytest.approx(0.88 + 0.25 * math.tan(phi) - 0.05 * math.cos(phi))


@pytest.mark.parametrize("fore", [True, False])
def test_stance_is_a_straight_line_at_the_clearance_over_the_stride(fore):
    w = CFG.w_traj_fore_m if fore else CFG.w_traj_hind_m
    pts = [toe_target(th, 0.8, fore, CFG, DUTY[fore]) for th in PHASES]
    stance = [p for p in pts if p.stance]
    assert len(stance) == pytest.approx(len(pts) * DUTY[fore], abs=1)
    assert all(p.z_m == pytest.approx(-0.8) for p in stance)
    xs = [p.x_m for p in stance]
    assert max(xs) - min(xs) == pytest.approx(w, rel=0.02)
    assert all(np.diff(xs) < 0)  # backward relative to the body
    swing = [p for p in pts if not p.stance]
    assert all(p.z_m >= -0.8 - 1e-12 for p in swing)


@pytest.mark.parametrize("fore", [True, False])
def test_stance_toe_sweeps_back_at_the_ground_speed_of_eq_theta_cpg(fore):
    """Issue 12, item 5: at d(theta)/dt = (pi/w_traj) V_ox the stance toe moves back at V_ox."""
    v_ox, dt = 1.7, 1e-4
    rate = PI_OVER_W * v_ox
    th = 2 * math.pi * 0.5 * DUTY[fore]  # mid-stance
    a, b = toe_target(th, 0.8, fore, CFG, DUTY[fore]), toe_target(th + rate * dt, 0.8, fore, CFG, DUTY[fore])
    assert a.stance and b.stance
    assert (a.x_m - b.x_m) / dt == pytest.approx(v_ox, rel=1e-6)


@pytest.mark.parametrize("limb", ["LF", "LH"])
def test_the_stance_stroke_is_within_the_legs_reach_at_the_stance_depth(limb):
    fore = limb == "LF"
    chain = GEOMETRY.forelimb if fore else GEOMETRY.hindlimb
    ik = LevenbergMarquardtIK(chain, track_pitch=fore)
    depth = _depth(limb) + GEOMETRY.l_w_m * math.tan(0.06)  # the deeper side at 0.06 rad of roll
    w, xc = (CFG.w_traj_fore_m, CFG.x_center_fore_m) if fore else (CFG.w_traj_hind_m, CFG.x_center_hind_m)
    for x in (xc - w / 2, xc + w / 2):
        q = ik.solve(0.5 * (ik.lower + ik.upper), (x, -depth), 0.0, iterations=300)
        p, _ = forward_kinematics(chain, q)
        assert np.hypot(p[0] - x, p[1] + depth) < 1e-3, (limb, x)


def test_hind_stride_is_longer_and_hind_swing_rises_earlier():
    assert CFG.w_traj_hind_m > CFG.w_traj_fore_m

    def peak_fraction(fore):
        d = DUTY[fore]
        sig = np.linspace(d, 1.0, 500, endpoint=False)
        z = [toe_target(2 * math.pi * s, 0.8, fore, CFG, d).z_m for s in sig]
        return (sig[int(np.argmax(z))] - d) / (1 - d)

    assert peak_fraction(False) < 0.4 < peak_fraction(True)


def test_forelimb_sole_pitches_toe_down_before_touchdown_for_toe_first_contact():
    before = toe_target(2 * math.pi * 0.99, 0.8, True, CFG, DUTY[True])
    assert before.pitch_rad == pytest.approx(CFG.sole_pitch_touchdown_rad)
    liftoff = toe_target(2 * math.pi * (DUTY[True] + (1 - DUTY[True]) * 0.15), 0.8, True, CFG, DUTY[True])
    assert liftoff.pitch_rad == pytest.approx(CFG.sole_pitch_liftoff_rad)
    mid_stance = toe_target(2 * math.pi * 0.5 * DUTY[True], 0.8, True, CFG, DUTY[True])
    assert mid_stance.pitch_rad == 0.0


@pytest.mark.parametrize("fore", [True, False])
def test_trajectory_is_continuous(fore):
    pts = [toe_target(th, 0.8, fore, CFG, DUTY[fore]) for th in np.linspace(0, 4 * math.pi, 4000)]
    xz = np.array([[p.x_m, p.z_m] for p in pts])
    assert np.max(np.linalg.norm(np.diff(xz, axis=0), axis=1)) < 0.01


def test_jacobian_matches_finite_differences():
    q = np.array([0.3, -0.7, 0.2])
    jac = jacobian(GEOMETRY.forelimb, q)
    eps = 1e-7
    for i in range(3):
        dq = np.zeros(3)
        dq[i] = eps
        p1, a1 = forward_kinematics(GEOMETRY.forelimb, q + dq)
        p0, a0 = forward_kinematics(GEOMETRY.forelimb, q - dq)
        assert jac[:2, i] == pytest.approx((p1 - p0) / (2 * eps), abs=1e-6)
        assert jac[2, i] == pytest.approx((a1 - a0) / (2 * eps))


@pytest.mark.parametrize("fore", [True, False])
def test_lm_step_is_sugiharas_formula(fore):
    chain = GEOMETRY.forelimb if fore else GEOMETRY.hindlimb
    ik = LevenbergMarquardtIK(chain, track_pitch=fore)
    rng = np.random.default_rng(5)
    for _ in range(50):
        q = rng.uniform(ik.lower, ik.upper)
        target, pitch = (rng.uniform(-0.5, 0.5), rng.uniform(-1.0, -0.3)), rng.uniform(-0.4, 0.4)
        e = ik.error(q, target, pitch)
        jac = jacobian(chain, q)[: ik.rows]
        w_e = ik.w_e
        energy = 0.5 * e @ w_e @ e
        n = len(q)
        expected = np.linalg.solve(jac.T @ w_e @ jac + (energy + ik.wbar_n) * np.eye(n), jac.T @ w_e @ e)
        assert ik.step(q, target, pitch) == pytest.approx(expected, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("limb", ["LF", "LH"])
def test_ik_tracks_every_point_of_the_toe_trajectory(limb):
    fore = limb == "LF"
    chain = GEOMETRY.forelimb if fore else GEOMETRY.hindlimb
    ik = LevenbergMarquardtIK(chain, track_pitch=fore)
    q = 0.5 * (ik.lower + ik.upper)
    depth = _depth(limb)
    q = ik.solve(q, (toe_target(0.0, depth, fore, CFG, DUTY[fore]).x_m, -depth), 0.0, iterations=100)
    worst_pos, worst_pitch = 0.0, 0.0
    for th in np.linspace(0, 4 * math.pi, 800):  # 200 Hz at ~1 m/s: warm-started like the controller
        tgt = toe_target(th, depth, fore, CFG, DUTY[fore])
        q = ik.solve(q, (tgt.x_m, tgt.z_m), tgt.pitch_rad, iterations=3)
        p, pitch = forward_kinematics(chain, q)
        worst_pos = max(worst_pos, float(np.hypot(p[0] - tgt.x_m, p[1] - tgt.z_m)))
        if fore:
            worst_pitch = max(worst_pitch, abs(pitch - tgt.pitch_rad))
    assert worst_pos < 1e-3
    assert worst_pitch < 0.01


@pytest.mark.parametrize("fore", [True, False])
def test_ik_outside_the_workspace_stays_finite_within_limits_and_nearest(fore):
    chain = GEOMETRY.forelimb if fore else GEOMETRY.hindlimb
    ik = LevenbergMarquardtIK(chain, track_pitch=fore)
    reach = sum(math.hypot(*link) for link in chain.links_m)
    for target in [(0.0, -3.0), (5.0, 5.0), (0.0, 0.0), (1e6, -1e6), (float("nan"), 0.0)]:
        q = ik.solve(0.5 * (ik.lower + ik.upper), target, 0.0, iterations=200)
        assert np.all(np.isfinite(q))
        assert np.all(q >= ik.lower - 1e-12) and np.all(q <= ik.upper + 1e-12)
    q = ik.solve(0.5 * (ik.lower + ik.upper), (0.0, -3.0), 0.0, iterations=200)
    p, _ = forward_kinematics(chain, q)
    assert np.hypot(*p) == pytest.approx(reach, rel=0.02)  # stretched toward it: the nearest pose
