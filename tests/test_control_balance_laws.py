"""Balance laws of paper Sec. IV against their equations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control import locomotion, standstill
from control.vef import VirtualExternalForce, v_by_model_dot

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

OMEGA, L, LF, RR = 3.0028, 1.6, 0.9895, 0.15
POLE_PAIRS = [(-4.0, -5.0), (-2.0, -3.0), (-6.0, -6.5), (-3.0 + 1.0j, -3.0 - 1.0j)]


@pytest.mark.parametrize("poles", POLE_PAIRS)
@pytest.mark.parametrize("v_ox", np.linspace(0.0, 2.2, 12))
def test_running_closed_loop_has_poles_lambda1_lambda2_minus_omega(poles, v_ox):
    l1, l2 = poles
    gains = locomotion.running_gains(OMEGA, v_ox, L, LF, l1, l2)
    for g in (gains.k_p, gains.k_v, gains.k_ry):
        assert abs(g.imag) < 1e-12 if isinstance(g, complex) else True
    a, b = locomotion.running_state_matrices(OMEGA, v_ox, L, LF)
    k = np.real(np.array([[gains.k_p, gains.k_v, gains.k_ry]]))
    eig = np.sort_complex(np.linalg.eigvals(a + b @ k))
    expected = np.sort_complex(np.array([l1, l2, -OMEGA], dtype=complex))
    assert np.max(np.abs(eig - expected)) < 1e-9


def test_running_gains_follow_eq_k_p_by_hand():
    g = locomotion.running_gains(3.0, 1.0, 1.6, 1.0, -4.0, -5.0)
    assert g.k_p == pytest.approx(1.6 * 3.0 * 7.0 * 8.0 / (3.0 - 1.0))
    assert g.k_v == pytest.approx(g.k_p / 3.0)
    assert g.k_ry == pytest.approx(-4.0 - 5.0 - 3.0)


def test_running_gains_refuse_the_pole_zero_cancellation():
    with pytest.raises(ValueError, match="pole-zero"):
        locomotion.running_gains(OMEGA, LF * OMEGA, L, LF, -4.0, -5.0)


def test_standstill_closed_loop_has_the_poles_the_dcm_law_predicts():
    for dcm_pole in (-1.0, -3.0, -6.0):
        k_xi = standstill.k_xi_for_dcm_pole(OMEGA, dcm_pole)
        a, b = standstill.standstill_state_matrices(OMEGA)
        k = np.array([[k_xi, k_xi / OMEGA]])  # u = K x, Eq. (u_DCM) with P1yd = 0
        eig = np.sort(np.linalg.eigvals(a + b @ k).real)
        assert eig == pytest.approx(sorted([-OMEGA, OMEGA - k_xi / OMEGA]), abs=1e-9)
        assert OMEGA - k_xi / OMEGA == pytest.approx(dcm_pole)


def test_dcm_input_and_drive_torque_by_hand():
    u = standstill.dcm_input(0.01, -0.02, 0.004, k_xi=18.0, omega_rps=3.0)
    assert u == pytest.approx(18.0 * 0.006 + 6.0 * -0.02)
    per = standstill.lateral_torque_per_accel(373.0, 0.15, 1.6, 0.99)
    assert per == pytest.approx(373.0 * 0.15 * 1.6 / 0.99)
    assert standstill.standstill_drive_torque(1.0, math.pi / 2, per) == pytest.approx(per)
    assert standstill.standstill_drive_torque(1.0, -math.pi / 2, per) == pytest.approx(-per)


def test_p1y_sign_a_positive_roll_moves_the_mass_to_minus_y():
    p1y, p1y_dot = standstill.p1y_from_roll(0.05, 0.1, 1.0)
    assert p1y == pytest.approx(-math.sin(0.05))
    assert p1y_dot == pytest.approx(-math.cos(0.05) * 0.1)


def test_v_ry_and_v_by_by_hand():
    assert locomotion.v_ry(0.15, 10.0, 0.1) == pytest.approx(1.5 * math.sin(0.1))
    assert locomotion.v_by(0.2, 0.5, 1.6, 1.0) == pytest.approx(0.2 + 0.5 / 1.6)


def test_running_input_by_hand():
    g = locomotion.RunningGains(k_p=100.0, k_v=30.0, k_ry=-12.0)
    u = locomotion.running_input(g, p1y_m=0.01, p1yd_m=0.002, v_by_mps=0.05, v_byd_mps=0.01, v_ry_mps=0.02)
    assert u == pytest.approx(100 * 0.008 + 30 * 0.04 - 12 * 0.02)


def test_steering_rate_by_hand_and_guarded():
    rate = locomotion.steering_rate(0.5, 0.15, 10.0, 2.0, 0.1, 0.1, 100.0)
    expected = (0.5 - 0.15 * 2.0 * math.sin(0.1)) / (0.15 * 10.0 * math.cos(0.1))
    assert rate == pytest.approx(expected)
    for omega_r, delta in ((0.0, 0.0), (1e-9, 0.0), (10.0, math.pi / 2), (-3.0, -math.pi / 2)):
        r = locomotion.steering_rate(1.0, 0.15, omega_r, 0.0, delta, 0.15, 4.0)
        assert math.isfinite(r) and abs(r) <= 4.0


def _vef_closed_loop(v_ox, k_dob, k_vef, l1=-4.0, l2=-5.0):
    """Linear closed loop [P1y, V_by, V_ry, z, V_byd] of Eqs. (state_eq_run), (u_run), (V_by_DOB)."""
    g = locomotion.running_gains(OMEGA, v_ox, L, LF, l1, l2)
    a = np.zeros((5, 5))
    a[0] = [0, 1, -LF / L, 0, 0]
    a[1] = [OMEGA**2, 0, v_ox / L, 0, 0]
    a[2] = [g.k_p, g.k_v, g.k_ry, 0, -g.k_v]
    a[3] = [k_dob * OMEGA**2, k_dob**2, k_dob * v_ox / L, -k_dob, 0]  # z = V_by_DOB + K_DOB V_by
    a[4] = [0, k_dob, 0, -1, -k_vef]  # V_byd_dot = d_hat - K_VEF V_byd, d_hat = K_DOB V_by - z
    return a


@pytest.mark.parametrize("v_ox", [0.3, 1.0, 2.0, 2.2])
def test_vef_keeps_the_designed_poles_and_adds_minus_k_dob_and_minus_k_vef(v_ox):
    eig = np.sort_complex(np.linalg.eigvals(_vef_closed_loop(v_ox, 5.0, 1.0)))
    expected = np.sort_complex(np.array([-4.0, -5.0, -OMEGA, -5.0, -1.0], dtype=complex))
    assert np.max(np.abs(eig - expected)) < 1e-5  # a double pole at -5: eig is only ~sqrt(eps) accurate


def test_vef_minimal_order_observer_matches_eq_v_by_dob_with_differentiation():
    """Feed a known V_by(t) and model term; compare with Eq. (V_by_DOB) integrated with V_by_dot."""
    dt, k = 1e-4, 5.0
    vef = VirtualExternalForce(k_dob_per_s=k, k_vef_per_s=1.0)
    vef.reset(0.0)
    dob = 0.0
    for i in range(20000):
        t = i * dt
        v_by = 0.1 * math.sin(2.0 * t)
        v_by_dot = 0.2 * math.cos(2.0 * t)
        model_dot = v_by_model_dot(OMEGA, 0.01 * math.cos(t), 0.0, 1.0, L, 0.02)
        vef.step(v_by, model_dot, dt)
        dob += (-k * dob - k * (v_by_dot - model_dot)) * dt
    assert vef.v_by_dob_mps2 == pytest.approx(dob, abs=2e-3)


def test_vef_desired_velocity_settles_at_disturbance_over_k_vef():
    """A constant unmodelled acceleration d: V_byd -> d / K_VEF (the desired state adapts)."""
    dt, d = 1e-3, 0.2
    vef = VirtualExternalForce(k_dob_per_s=5.0, k_vef_per_s=1.0)
    vef.reset(0.0)
    v_by = 0.0
    for _ in range(20000):
        v_by += d * dt  # V_by_dot = model (0) + d
        vef.step(v_by, 0.0, dt)
    assert -vef.v_by_dob_mps2 == pytest.approx(d, rel=1e-2)
    assert vef.v_byd_mps == pytest.approx(d / 1.0, rel=1e-2)


@pytest.mark.parametrize("feedforward", [True, False])
def test_p1y_settles_at_p1yd_with_feedforward_and_at_k_xi_ratio_without(feedforward):
    """Integrate Eq. (state_eq) under Eq. (u_DCM), with and without u_ff = omega^2 P1yd."""
    k_xi = standstill.k_xi_for_dcm_pole(OMEGA, -3.0)
    p, v, dt, p1yd = 0.0, 0.0, 1e-4, 0.03
    for _ in range(100000):
        u = standstill.dcm_input(p, v, p1yd, k_xi, OMEGA)
        if feedforward:
            u += standstill.p1yd_feedforward(p1yd, OMEGA)
        acc = OMEGA**2 * p - u
        v += acc * dt
        p += v * dt
    expected = p1yd if feedforward else k_xi / (k_xi - OMEGA**2) * p1yd
    assert p == pytest.approx(expected, rel=1e-4)



def test_standstill_support_feedback_keeps_the_dcm_pole_and_stabilises_the_support():
    """Eq. (state_eq) + V_s_dot = u + X_s_dot = V_s under u = u_DCM + K_s V_s + K_i X_s (ours)."""
    from control.config import BalanceConfig
    from control.standstill import k_xi_for_dcm_pole

    b = BalanceConfig()
    w = 3.0
    kx = k_xi_for_dcm_pole(w, b.standstill_dcm_pole)
    row = np.array([kx, kx / w, b.standstill_support_velocity_gain_per_s, b.standstill_support_position_gain_per_s2])
    a = np.zeros((4, 4))
    a[0, 1] = 1.0
    a[1] = np.array([w * w, 0.0, 0.0, 0.0]) - row  # P1y_dd = omega^2 P1y - u
    a[2] = row  # V_s_dot = u
    a[3, 2] = 1.0  # X_s_dot = V_s
    ev = np.linalg.eigvals(a)
    assert ev.real.max() < -0.7
    assert np.min(np.abs(ev - b.standstill_dcm_pole)) < 1e-6
    assert min(-e.real / abs(e) for e in ev) > 0.7  # well damped


def test_the_drive_may_ask_only_what_the_rear_steer_rate_can_cancel():
    """Issue 12, item 3: the steering motor's rate limit bounds the locomotion law's drive."""
    rate, share, floor = 6.0, 0.5, 0.15
    assert locomotion.feasible_forward_accel(1.0, 0.0, rate, share, floor) == math.inf  # straight: no limit
    a = locomotion.feasible_forward_accel(0.5, 0.9, rate, share, floor)
    # The drive's push on V_ry, R omega_dot sin(delta_r), then takes exactly `share` of the rate limit.
    r_r, omega = 0.15, 0.5 / 0.15
    used = (r_r * (a / r_r) * math.sin(0.9)) / (r_r * omega * math.cos(0.9))
    assert used == pytest.approx(share * rate)
    assert locomotion.feasible_forward_accel(0.5, 0.3, rate, share, floor) > 3 * a  # nearly straight: far more
