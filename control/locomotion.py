"""Locomotion balance by rear-wheel steering (paper Sec. IV-B).

State x = [P1y, V_by, V_ry] of Eq. (state_eq_run), input V_ry_dot; gains of
Eq. (K_P) place the closed-loop poles at lambda1, lambda2 and -omega. Speeds, angles and inputs
are floats for one robot or arrays over a batch (control/arrays.py).
"""

from __future__ import annotations

import math
import typing

import numpy as np

from control.arrays import namespace


def running_state_matrices(omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float) -> tuple[np.ndarray, np.ndarray]:
    """A, B of Eq. (state_eq_run)."""
    a = np.array(
        [
            [0.0, 1.0, -l_f_m / l_m],
            [omega_rps**2, 0.0, v_ox_mps / l_m],
            [0.0, 0.0, 0.0],
        ]
    )
    return a, np.array([[0.0], [0.0], [1.0]])


def v_ox(r_r_m: float, omega_r_rps, delta_r_rad):
    """V_ox = R_r omega_r cos(delta_r), m/s: the forward speed from the rear wheel (with Eq. (V_ry))."""
    return r_r_m * omega_r_rps * namespace(delta_r_rad).cos(delta_r_rad)


def v_ox_dot(r_r_m: float, omega_r_rps, omega_r_dot_rps2, delta_r_rad, delta_r_dot_rps):
    """dV_ox/dt = R_r (omega_r_dot cos(delta_r) - omega_r sin(delta_r) delta_r_dot), m/s^2: the time
    derivative of v_ox (with Eq. (V_ry)). The steer's term is as large as the wheel's while the rear steer swings (a
    start, a hard turn): 0.3 m/s^2 at 0.6 m/s, 0.5 rad and 1 rad/s."""
    xp = namespace(delta_r_rad, omega_r_rps)
    return r_r_m * (omega_r_dot_rps2 * xp.cos(delta_r_rad) - omega_r_rps * xp.sin(delta_r_rad) * delta_r_dot_rps)


def v_ry(r_r_m: float, omega_r_rps, delta_r_rad):
    """V_ry = R_r omega_r sin(delta_r), m/s. Paper Eq. (V_ry)."""
    return r_r_m * omega_r_rps * namespace(delta_r_rad).sin(delta_r_rad)


def v_by(p1y_dot_mps, v_ry_mps, l_m: float, l_f_m: float):
    """V_by = P1y_dot + (L_f/L) V_ry, m/s. Paper Eq. (V_by)."""
    return p1y_dot_mps + (l_f_m / l_m) * v_ry_mps


class RunningGains(typing.NamedTuple):
    """K_P, K_V, K_ry of Eq. (K_P) (a NamedTuple: built at every control tick)."""

    k_p: float
    k_v: float
    k_ry: float


def running_gains(omega_rps: float, v_ox_mps, l_m: float, l_f_m: float, lambda1: float, lambda2: float) -> RunningGains:
    """K_P, K_V = K_P/omega, K_ry = lambda1 + lambda2 - omega. Paper Eq. (K_P).

    Raises:
        ValueError: at the pole-zero cancellation V_ox = L_f omega, where K_P is infinite.
    """
    den = l_f_m * omega_rps - v_ox_mps
    if namespace(den).any(abs(den) < 1e-9):
        raise ValueError("V_ox = L_f omega: Eq. (K_P) is singular (pole-zero cancellation)")
    k_p = l_m * omega_rps * (omega_rps - lambda1) * (omega_rps - lambda2) / den
    return RunningGains(k_p=k_p, k_v=k_p / omega_rps, k_ry=lambda1 + lambda2 - omega_rps)


def running_input(gains: RunningGains, p1y_m, p1yd_m, v_by_mps, v_byd_mps, v_ry_mps):
    """u = V_ry_dot = K_P (P1y - P1yd) + K_V (V_by - V_byd) + K_ry V_ry, m/s^2. Paper Eq. (u_run)."""
    return gains.k_p * (p1y_m - p1yd_m) + gains.k_v * (v_by_mps - v_byd_mps) + gains.k_ry * v_ry_mps


def feasible_forward_accel(v_ox_mps, delta_r_rad, rate_limit_rps: float, share: float, min_rolling_speed_mps: float):
    """|a_x| the drive may ask for while the steering-rate law keeps V_ry, m/s^2 (ours).

    In the equation after V_ry_dot, R_r omega_r_dot sin(delta_r) is the part of V_ry_dot the
    drive makes; the steer cancels it at a rate (R_r omega_r_dot sin delta_r)/(R_r omega_r cos delta_r).
    Allowing it `share` of the steering motor's rate limit gives
    a_x <= share x rate_limit x V cot|delta_r|: no limit with the wheel near straight, a gentle
    one just after a start with the rear wheel still turned (full throttle there had the drive's
    sideways push saturate the steer and roll the robot onto an outrigger).
    """
    xp = namespace(delta_r_rad, v_ox_mps)
    s = abs(xp.sin(delta_r_rad))
    rolling = xp.maximum(abs(v_ox_mps) * abs(xp.cos(delta_r_rad)), min_rolling_speed_mps)
    straight = s < 1e-9
    return xp.where(straight, math.inf, share * rate_limit_rps * rolling / xp.where(straight, 1.0, s))


def clamp_drive_torque(u_mps2, delta_r_rad, m_y_r_kgm: float, lateral_authority_min: float):
    """The wheel torque that makes V_ry_dot = u with the rear steer held at its clamp, N m (ours).

    With delta_r_dot = 0 the equation after V_ry_dot leaves V_ry_dot = R_r omega_r_dot sin(delta_r):
    the drive is then the only way to the u of Eq. (u_run), as in the transition's vectoring
    (control/transition.py), whose lateral share this is: tau = m_y R_r u / sin(delta_r), with
    |sin delta_r| floored at `lateral_authority_min`.
    """
    xp = namespace(delta_r_rad, u_mps2)
    s = xp.sin(delta_r_rad)
    s = xp.copysign(xp.maximum(abs(s), lateral_authority_min), xp.where(s != 0.0, s, 1.0))
    return m_y_r_kgm * u_mps2 / s


def steering_rate(
    u_mps2,
    r_r_m: float,
    omega_r_rps,
    omega_r_dot_rps2,
    delta_r_rad,
    min_rolling_speed_mps: float,
    rate_limit_rps: float,
):
    """delta_r_dot = (u - R_r omega_r_dot sin delta_r) / (R_r omega_r cos delta_r), rad/s.

    Paper, the equation after V_ry_dot. Guarded: the rolling speed
    R_r omega_r cos(delta_r) is kept at least `min_rolling_speed_mps` in
    magnitude (sign kept), so neither omega_r -> 0 nor cos(delta_r) -> 0 divides
    by zero; the result is clipped to the steering motor's rate limit.
    """
    xp = namespace(delta_r_rad, omega_r_rps)
    rolling = r_r_m * omega_r_rps * xp.cos(delta_r_rad)
    rolling = xp.where(abs(rolling) < min_rolling_speed_mps,
                       xp.copysign(min_rolling_speed_mps, xp.where(rolling != 0.0, rolling, 1.0)), rolling)
    rate = (u_mps2 - r_r_m * omega_r_dot_rps2 * xp.sin(delta_r_rad)) / rolling
    return xp.clip(rate, -rate_limit_rps, rate_limit_rps)
