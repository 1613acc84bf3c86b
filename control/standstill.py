"""Standstill balance: the E2PMD-LIP with DCM feedback (paper Sec. IV-A).

Sign conventions (docs/MODEL.md): y is to the left; P1y is the
lateral displacement of the E2PMD-LIP point mass from the support line,
P1y = -l_eq sin(phi_b) for MuJoCo's roll phi_b about +x. u is the lateral
acceleration of the support under the mass (+y). States and inputs are floats for one robot or
arrays over a batch (control/arrays.py).
"""

from __future__ import annotations

import numpy as np

from control.arrays import namespace


def p1y_from_roll(roll_rad, roll_rate_rps, l_eq_m: float) -> tuple:
    """(P1y, P1y_dot) of the E2PMD-LIP from the IMU's roll and roll rate, m and m/s."""
    xp = namespace(roll_rad)
    return -l_eq_m * xp.sin(roll_rad), -l_eq_m * xp.cos(roll_rad) * roll_rate_rps


def standstill_state_matrices(omega_rps: float) -> tuple[np.ndarray, np.ndarray]:
    """A, B of Eq. (state_eq): d/dt [P1y, P1y_dot] = A x + B u."""
    return np.array([[0.0, 1.0], [omega_rps**2, 0.0]]), np.array([[0.0], [-1.0]])


def k_xi_for_dcm_pole(omega_rps: float, dcm_pole: float) -> float:
    """K_xi placing the DCM xi = P1y + P1y_dot/omega at pole omega - K_xi/omega."""
    return omega_rps * (omega_rps - dcm_pole)


def dcm_input(p1y_m, p1y_dot_mps, p1yd_m, k_xi: float, omega_rps: float, p1yd_dot_mps=0.0):
    """u = K_xi (P1y - P1yd) + (K_xi/omega)(P1y_dot - P1yd_dot), m/s^2. Paper Eq. (u_DCM)."""
    return k_xi * (p1y_m - p1yd_m) + (k_xi / omega_rps) * (p1y_dot_mps - p1yd_dot_mps)


def lateral_torque_per_accel(m_lateral_rear_kg: float, r_r_m: float, l_m: float, l_f_m: float) -> float:
    """N m of rear-wheel torque per m/s^2 of support acceleration u.

    Paper Eq. (tau_drive) writes m h u = tau_drive, a roll moment. A wheel turns
    torque into force through its radius, and at standstill the body turns
    about the front contact: the rear contact, L/L_f as far from it as the
    support under the CoG, must accelerate at (L/L_f) u, and the lateral force
    that does so is m_y,rear (L/L_f) u with m_y,rear = I_z,front / L^2 (+ the
    wheel's spin inertia / R_r^2) the effective mass at the rear contact:

        tau = m_y,rear R_r (L / L_f) u.

    Measured against the plant (tests/test_standstill_torque.py): the support
    under the CoG accelerates at 1.1 u with this torque, at 8.3 u with the
    literal m h u of the paper (paper_torque_per_accel), whose DCM loop then
    runs at several times its designed gain.
    """
    return m_lateral_rear_kg * r_r_m * l_m / l_f_m


def paper_torque_per_accel(m_kg: float, h_m: float) -> float:
    """N m per m/s^2 read literally from Eq. (tau_drive): tau_drive = m h u.

    Kept to compare against (tests/test_standstill_torque.py, control/README.md);
    the controller uses lateral_torque_per_accel, the one the plant supports.
    """
    return m_kg * h_m


def standstill_drive_torque(u_mps2, delta_r_rad, torque_per_accel: float):
    """tau_drive = (m_y,rear R_r L / L_f) u sin(delta_r), N m. Paper Eq. (tau_drive) and the one after it.

    sin(delta_r) = +-1 at delta_r = +-pi/2 sets the sign; a positive torque rolls
    the wheel forward along its heading, i.e. toward +y at delta_r = +pi/2.
    """
    return torque_per_accel * u_mps2 * namespace(delta_r_rad).sin(delta_r_rad)


def p1yd_feedforward(p1yd_m, omega_rps: float):
    """u_ff = omega^2 P1yd, m/s^2: the support acceleration that holds the mass at P1yd.

    Our addition to Eq. (u_DCM) (the protected controller): in
    Eq. (state_eq), P1y = P1yd is an equilibrium only if u = omega^2 P1yd.
    """
    return omega_rps**2 * p1yd_m


def support_feedback(v_support_mps, x_support_m, k_v_per_s: float, k_x_per_s2: float):
    """u_s = K_s V_s + K_i X_s, m/s^2: our addition to Eq. (u_DCM) that brings the support to rest where it stood.

    Eq. (u_DCM) regulates P1y relative to the support but leaves the support's own velocity
    V_s free (a pole at 0): after a stop the rear wheel kept rolling sideways at
    delta_r = +-pi/2 and the robot spun about its front contact (0.24 rad/s in MuJoCo), which
    spoiled the next start; and a rider leaning at standstill (a CoM shift e) made it spin up
    for good. With the support's velocity V_s and its displacement X_s = integral of V_s fed
    back, the body settles at P1y = -e (the whole CoM over the support) with the wheel at rest.
    K_s = 0.7/s, K_i = 0.19/s^2 with the DCM pole at -3 and omega = 3: poles -3, -0.74 +- 0.39j,
    -0.81 (tests/test_control_balance_laws.py). The signs are a balancing robot's: to stop a
    support moving +y, it first lets the mass lean to -y.
    """
    return k_v_per_s * v_support_mps + k_x_per_s2 * x_support_m


def standing_turn_support_velocity(yaw_rate_rps, l_f_m: float):
    """V_s,ref = -r L_f, m/s: the support's sideways speed that turns the robot in place at yaw rate r (ours).

    At standstill the front wheel stands straight and the rear one sideways, so the robot can only
    turn about its front contact; the support under the CoG, L_f from it, then moves at -r L_f
    (+y is left, + r turns left, the rear swings right). In that rigid turn P1y stays 0: the CoG's
    own acceleration r^2 L_f points along the body, not across it, so Eq. (u_DCM) needs no lean
    and the support feedback only has to track this speed instead of rest.
    """
    return -yaw_rate_rps * l_f_m


def spin_share(yaw_rate_rps, p1yd_m, v_ry_mps, spin_max_rps: float):
    """How much of a standstill lean request gives way to the spin it drives, 0..1 (ours).

    In Eq. (state_eq) P1y = P1yd != 0 is held only by a support that keeps accelerating,
    u = omega^2 P1yd (p1yd_feedforward; Eq. (u_DCM) alone settles at about 2 P1yd, with more).
    At standstill the support is the rear contact driving sideways, so a lean request held one
    way pirouettes the robot about its front contact ever faster: a remote's 0.057 m held for 8 s
    spun it to 2.8 rad/s and it fell. 0 below half of spin_max, 1 at it; 0 whenever the request
    brakes the spin rather than drives it (P1yd V_ry <= 0). spin_max 0 turns it off.
    """
    xp = namespace(yaw_rate_rps, p1yd_m, v_ry_mps)
    if spin_max_rps <= 0.0:
        return 0.0 * p1yd_m
    return xp.where(p1yd_m * v_ry_mps <= 0.0, 0.0, xp.clip(2.0 * abs(yaw_rate_rps) / spin_max_rps - 1.0, 0.0, 1.0))
