"""The running model with the front steer's terms, and its closed loop (analysis; ours).

The paper leaves delta_f out of Eq. (state_eq_run) (its
footnote) and lets the disturbance observer of Eq. (V_by_DOB) absorb it.
Kinematics of the two steered wheels put it back: the yaw rate is
r = (V_ox delta_f - V_ry) / L, the support under the CoG moves at
V_oy = (L_f/L) V_ry + (L_r/L) V_ox delta_f, and in the heading frame the
pendulum sees the support's acceleration plus the centripetal V_ox r, so with
W = P1y_dot + (L_f/L) V_ry (the paper's V_by as the controller computes it)

    P1y_dot = W - (L_f/L) V_ry
    W_dot   = omega^2 P1y + (V_ox/L) V_ry - (V_ox^2/L) delta_f - (L_r/L) V_ox delta_f_dot + d

which is Eq. (state_eq_run) plus the delta_f terms and a disturbance d
(rider lean: omega^2 times the lean's shift of the mass; slope; limbs).
Closed with Eq. (u_run), the steady state is (det = -omega lambda1 lambda2,
independent of V_ox; c = K_V L_f/L + K_ry):

    P1y  = [(V_ox/L)(K_P P1yd + K_V V_byd) - c ((V_ox^2/L) delta_f - d)] / det
    V_ry = [K_P ((V_ox^2/L) delta_f - d) - omega^2 (K_P P1yd + K_V V_byd)] / det

With the VEF as the paper's footnote reads it, the observer takes
-(V_ox^2/L) delta_f for a disturbance and the VEF turns it into
V_byd = d_hat / K_VEF, which multiplies the front steer's effect ~3.5x at
2 m/s (18 rad/s of yaw rate per rad of delta_f): the capsizes of issue 15.

What the controller takes from it: delta_f is fed forward into the observer's model (both of its
terms, Controller._locomotion, protected controller), so the VEF adapts the desired state to the
rider's weight shift and to real disturbances, not to the rider's own steering; the steady state
to delta_f is then the base loop's, VEF on or off. The governor (control/governor.py) predicts
with the same model, the VEF's V_byd taken as a reference.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from control.locomotion import running_gains


class SteadyState(typing.NamedTuple):
    """Steady-state response of the locomotion loop (per unit of each input, or totals)."""

    p1y_m: float
    v_ry_mps: float
    yaw_rate_rps: float


def steady_state(
    omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float, lambda1: float, lambda2: float,
    delta_f_rad: float = 0.0, d_mps2: float = 0.0, v_byd_mps: float = 0.0, p1yd_m: float = 0.0,
) -> SteadyState:
    """The closed loop's steady state for constant inputs, Eqs. (state_eq_run), (u_run), (K_P) with delta_f.

    Args:
        delta_f_rad: front steer. d_mps2: disturbance acceleration on V_by (Eq. (V_by_DOB)'s d).
        v_byd_mps: desired V_by from the VEF. p1yd_m: desired P1y.
    """
    k = running_gains(omega_rps, v_ox_mps, l_m, l_f_m, lambda1, lambda2)
    c = k.k_v * l_f_m / l_m + k.k_ry
    det = -omega_rps * lambda1 * lambda2
    reg = k.k_p * p1yd_m + k.k_v * v_byd_mps  # what Eq. (u_run) is regulated to
    drive = (v_ox_mps**2 / l_m) * delta_f_rad - d_mps2  # what the steer and d ask of the pendulum
    p1y = ((v_ox_mps / l_m) * reg - c * drive) / det
    v_ry = (k.k_p * drive - omega_rps**2 * reg) / det
    return SteadyState(p1y, v_ry, (v_ox_mps * delta_f_rad - v_ry) / l_m)


def closed_loop(omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float, lambda1: float, lambda2: float,
                k_dob_per_s: float, k_vef_per_s: float, vef: bool, delta_f_feedforward: bool,
                steer_servo_s: float = 0.03) -> tuple[np.ndarray, np.ndarray]:
    """The linear closed loop for the analysis (docs/envelope.md), as A, B with x_dot = A x + B w.

    x = [P1y, W, V_ry, delta_f, d_hat, V_byd]: Eq. (state_eq_run) with the delta_f terms of the
    module docstring, Eq. (u_run) with the gains of Eq. (K_P), a first-order front steering
    servo (delta_f follows its command with `steer_servo_s`), the observer of Eq. (V_by_DOB)
    (d_hat, with delta_f fed into its model or not) and the VEF (V_byd_dot = d_hat - K_VEF V_byd).
    w = [delta_f command, d]. Without the VEF, d_hat and V_byd are decoupled stable states.
    """
    k = running_gains(omega_rps, v_ox_mps, l_m, l_f_m, lambda1, lambda2)
    v, l, lr = v_ox_mps, l_m, l_m - l_f_m
    a, b = np.zeros((6, 6)), np.zeros((6, 2))
    a[0, 1], a[0, 2] = 1.0, -l_f_m / l
    a[3, 3], b[3, 0] = -1.0 / steer_servo_s, 1.0 / steer_servo_s
    # W_dot = omega^2 P1y + (V/L) V_ry - (V^2/L) delta_f - (L_r/L) V delta_f_dot + d
    w_row = np.zeros(6)
    w_row[0], w_row[2], w_row[3] = omega_rps**2, v / l, -(v**2) / l
    w_row -= (lr / l) * v * a[3]
    w_b = -(lr / l) * v * b[3] + np.array([0.0, 1.0])
    a[1], b[1] = w_row, w_b
    a[2, 0], a[2, 1], a[2, 2] = k.k_p, k.k_v, k.k_ry  # u = V_ry_dot, Eq. (u_run) ...
    if vef:
        a[2, 5] = -k.k_v  # ... regulated to V_byd
        # d_hat_dot = K_DOB (W_dot - model_dot - d_hat), model_dot = omega^2 P1y + (V/L) V_ry (+ delta_f terms)
        resid, resid_b = w_row.copy(), w_b.copy()
        resid[0] -= omega_rps**2
        resid[2] -= v / l
        if delta_f_feedforward:
            resid[3] += v**2 / l
            resid += (lr / l) * v * a[3]
            resid_b += (lr / l) * v * b[3]
        a[4], b[4] = k_dob_per_s * resid, k_dob_per_s * resid_b
        a[4, 4] -= k_dob_per_s
        a[5, 4], a[5, 5] = 1.0, -k_vef_per_s
    else:
        a[4, 4] = a[5, 5] = -1.0
    return a, b


def steady_gains(a: np.ndarray, b: np.ndarray, v_ox_mps: float, l_m: float, l_eq_m: float) -> dict:
    """Steady-state yaw rate, roll and delta_r per unit delta_f command and per unit d (from closed_loop)."""
    xs = -np.linalg.solve(a, b)
    out = {}
    for j, name in enumerate(("delta_f", "d")):
        p1y, v_ry, df = xs[0, j], xs[2, j], xs[3, j]
        out[name] = {"yaw_rate": (v_ox_mps * df - v_ry) / l_m, "roll": -p1y / l_eq_m,
                     "delta_r": v_ry / max(v_ox_mps, 1e-9)}
    return out


def unit_responses(omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float, lambda1: float, lambda2: float):
    """steady_state()'s (P1y, V_ry) per unit P1yd, V_byd, delta_f and d, as four 2-vectors (one gain evaluation)."""
    k = running_gains(omega_rps, v_ox_mps, l_m, l_f_m, lambda1, lambda2)
    c = k.k_v * l_f_m / l_m + k.k_ry
    det = -omega_rps * lambda1 * lambda2
    vl, v2l, w2 = v_ox_mps / l_m, v_ox_mps**2 / l_m, omega_rps**2
    return (np.array([vl * k.k_p, -w2 * k.k_p]) / det, np.array([vl * k.k_v, -w2 * k.k_v]) / det,
            np.array([-c * v2l, k.k_p * v2l]) / det, np.array([c, -k.k_p]) / det)


def delta_f_model_dot(v_ox_mps, l_m: float, l_f_m: float, delta_f_rad, delta_f_rate_rps):
    """The front steer's part of V_by_dot, m/s^2: -(V_ox^2/L) delta_f - (L_r/L) V_ox delta_f_dot.

    Added to Eq. (V_by_DOB)'s V_by_model_dot (our feedforward; see the module docstring).
    """
    return -(v_ox_mps * v_ox_mps / l_m) * delta_f_rad - ((l_m - l_f_m) / l_m) * v_ox_mps * delta_f_rate_rps
