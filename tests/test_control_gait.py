"""CPG, Table II gaits, phase lag, neck, fore-aft perturbation (paper Sec. III)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control import fore_aft, neck
from control.config import FORELIMBS, LIMBS, GaitConfig, TrajectoryConfig
from control.trajectory import stance_fraction
from control.cpg import GALLOP, GAITS, PHASE_OFFSETS_RAD, STOP, TROT, Cpg, GaitSelector, cpg_phase_rate, desired_phases, gait_for_speed, lag_step

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

DT = 1.0 / 200.0
HALF = {j: 0.5 for j in LIMBS}  # a 50 % stance, for the sign tests
_TC = TrajectoryConfig()
DUTY = {  # the controller's stance fractions
    j: stance_fraction(_TC.w_traj_fore_m if j in FORELIMBS else _TC.w_traj_hind_m, GaitConfig().pi_over_w_traj_per_m) for j in LIMBS
}


def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def test_cpg_phase_rate_is_pi_over_w_traj_times_v_ox():
    assert cpg_phase_rate(1.2) == pytest.approx(3.5 * 1.2)
    cpg = Cpg(GaitConfig())
    for _ in range(400):
        cpg.step(1.0, DT)
    assert cpg.theta_cpg_rad == pytest.approx(3.5 * 1.0 * 400 * DT)


def test_table_ii_offsets_and_thresholds():
    assert PHASE_OFFSETS_RAD["trot"] == {"LF": 0.0, "RF": math.pi, "LH": math.pi, "RH": 0.0}
    assert PHASE_OFFSETS_RAD["gallop"] == {"LF": math.pi, "RF": math.pi, "LH": 0.0, "RH": 0.0}
    assert set(PHASE_OFFSETS_RAD["stop"].values()) == {0.0}
    assert GAITS[STOP] == "stop" and GAITS[TROT] == "trot" and GAITS[GALLOP] == "gallop"
    assert gait_for_speed(0.049) == STOP and gait_for_speed(0.05) == TROT
    assert gait_for_speed(1.5) == TROT and gait_for_speed(1.5001) == GALLOP
    assert desired_phases(1.0, TROT)["RF"] == pytest.approx(1.0 + math.pi)


def test_gait_selector_without_hysteresis_is_table_ii():
    sel = GaitSelector(GaitConfig(hysteresis_mps=0.0, gait_dwell_s=0.0))
    for v in np.linspace(0, 2.2, 200):
        assert sel.update(v) == gait_for_speed(v)


@pytest.mark.parametrize("threshold", [0.05, 1.5])
def test_gait_does_not_chatter_when_v_ox_dwells_at_a_threshold_with_noise(threshold):
    rng = np.random.default_rng(1)
    sel = GaitSelector(GaitConfig())
    # Approach from below, then dwell at the threshold with 1 cm/s noise for 20 s.
    for v in np.linspace(0.0, threshold, 100):
        sel.update(v, DT)
    changes, last = 0, sel.gait
    for _ in range(4000):
        g = sel.update(threshold + rng.normal(0.0, 0.01), DT)
        changes += g != last
        last = g
    assert changes <= 1


def _run(cpg, v, seconds):
    for _ in range(int(seconds / DT)):
        cpg.step(v, DT)


@pytest.mark.parametrize("v_ox", [0.5, 1.0, 1.4])
def test_trot_phases_show_diagonal_pairs_half_a_cycle_apart(v_ox):
    cpg = Cpg(GaitConfig())
    _run(cpg, v_ox, 40.0)
    assert cpg.gait == TROT
    th = cpg.theta_rad
    assert _wrap(th["LF"] - th["RH"]) == pytest.approx(0.0, abs=1e-3)
    assert _wrap(th["RF"] - th["LH"]) == pytest.approx(0.0, abs=1e-3)
    assert abs(_wrap(th["RF"] - th["LF"])) == pytest.approx(math.pi, abs=1e-3)


@pytest.mark.parametrize("v_ox", [1.8, 2.0, 2.2])
def test_gallop_phases_pair_fore_and_hind_half_a_cycle_apart(v_ox):
    cpg = Cpg(GaitConfig())
    _run(cpg, v_ox, 40.0)
    assert cpg.gait == GALLOP
    th = cpg.theta_rad
    assert _wrap(th["LF"] - th["RF"]) == pytest.approx(0.0, abs=1e-3)
    assert _wrap(th["LH"] - th["RH"]) == pytest.approx(0.0, abs=1e-3)
    assert abs(_wrap(th["LF"] - th["LH"])) == pytest.approx(math.pi, abs=1e-3)


def test_steady_lag_is_pi_over_w_times_v_over_abs_k_theta():
    cpg = Cpg(GaitConfig())
    _run(cpg, 1.0, 40.0)
    for j in LIMBS:
        lag = cpg.theta_d_rad[j] - cpg.theta_rad[j]
        assert lag == pytest.approx(3.5 * 1.0 / 0.5, rel=5e-3)  # zero-order-hold discretisation


def test_a_gait_switch_never_makes_a_limb_phase_jump():
    cpg = Cpg(GaitConfig())
    speeds = np.concatenate([np.linspace(0.0, 2.2, 4000), np.linspace(2.2, 0.0, 4000)])
    prev = {j: 0.0 for j in LIMBS}
    worst, switches = 0.0, 0
    last_gait = cpg.gait
    for v in speeds:
        before = dict(cpg.theta_rad)
        cpg.step(v, DT)
        for j in LIMBS:
            assert abs(cpg.theta_rad[j] - before[j]) < 0.1  # continuous
            worst = max(worst, abs(cpg.phase_rate_rps[j] - prev[j]))
            prev[j] = cpg.phase_rate_rps[j]
        switches += cpg.gait != last_gait
        last_gait = cpg.gait
    assert switches >= 4  # stop->trot->gallop->trot->stop
    assert worst <= 0.5 * math.pi + 1e-6  # |K_theta| pi


def test_limbs_keep_stepping_after_a_stop_then_converge():
    """The paper's air stepping: the lag makes the limbs converge after V_ox returns to zero."""
    cpg = Cpg(GaitConfig())
    _run(cpg, 1.0, 20.0)
    _run(cpg, 0.0, 1.0)
    assert cpg.phase_rate_rps["LF"] > 1.0  # still stepping one second after the stop
    _run(cpg, 0.0, 30.0)
    assert abs(cpg.phase_rate_rps["LF"]) < 1e-3
    assert cpg.gait == STOP


def test_lag_step_is_the_exact_first_order_lag():
    theta = lag_step(0.0, 1.0, -0.5, 2.0)
    assert theta == pytest.approx(1.0 - math.exp(-1.0))


def test_neck_pitch_is_minus_g_neck_sin_theta_cpg():
    assert neck.neck_pitch(math.pi / 2) == pytest.approx(-0.035)
    assert neck.neck_pitch(0.3, 0.05) == pytest.approx(-0.05 * math.sin(0.3))
    assert neck.neck_yaw(10.0) == pytest.approx(0.4)
    assert neck.neck_yaw(0.5) == pytest.approx(0.175)


def test_fore_aft_decelerates_early_and_accelerates_late_in_stance():
    one = {"LF": 0.25 * math.pi, "RF": 1.5 * math.pi, "LH": 1.5 * math.pi, "RH": 1.5 * math.pi}
    assert fore_aft.body_acceleration(one, 0.3, HALF) < 0  # LF early stance, others in swing
    one["LF"] = 0.75 * math.pi
    assert fore_aft.body_acceleration(one, 0.3, HALF) > 0
    assert fore_aft.stance_acceleration(1.2 * math.pi, 0.3, 0.5) == 0.0  # swing


@pytest.mark.parametrize("v_ox", [1.0, 2.0])
def test_fore_aft_net_impulse_over_a_gait_cycle_is_zero(v_ox):
    cpg = Cpg(GaitConfig())
    _run(cpg, v_ox, 40.0)
    period = 2 * math.pi / (3.5 * v_ox)
    dt = 1e-4
    impulse, magnitude = 0.0, 0.0
    for _ in range(int(round(period / dt))):
        cpg.step(v_ox, dt)
        a = fore_aft.body_acceleration(cpg.theta_rad, 0.25, DUTY)
        impulse += a * dt
        magnitude += abs(a) * dt
    assert magnitude > 0.05
    assert abs(impulse) <= 0.01 * magnitude
