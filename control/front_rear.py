"""Locomotion balance with both steered wheels (ours, issue 15): an LQR on Eq. (state_eq_run) plus the front steer.

Opt-in (`ControlConfig(locomotion_law="front_rear")`, `python -m twin --law front-rear`); the
default is the paper's rear-steer law of Eq. (u_run) with the VEF and our envelope governor.

Why. From the rear steer to P1y, Eq. (state_eq_run) has a right-half-plane zero at V_ox/L_f,
below its unstable pole omega while V_ox < L_f omega. By the parity interlacing property no
stable rear-steer controller can hold P1y at a set value against a constant disturbance:
under a held lean every such law settles with the body counter-rolled and the robot turning
away from the lean (docs/ROBUSTNESS.md: 0.066 rad at 2 m/s for a full lean with the paper's
gains). The front steer has its zero in the left half plane (-V_ox/L_r): with it, integral
action on P1y is possible, and the robot balances a lean as a bicycle does, upright and
turning into it.

The model (control/closed_loop.py's docstring, with the delta_f terms):

    P1y_dot     = W - (L_f/L) V_ry
    W_dot       = omega^2 P1y + (V_ox/L) V_ry - (V_ox^2/L) delta_f - (L_r/L) V_ox delta_f_dot + d
    V_ry_dot    = u_r            the paper's input (Eq. (u_run)), turned into a rear steer rate
                                 by its steering-rate equation (control/locomotion.steering_rate)
    delta_f_dot = u_f            the front steering motor's rate
    q_dot       = P1y - P1y*     integral action: P1y -> P1y* whatever d is

u = -K(V_ox) [P1y - P1y*, W, V_ry, delta_f, q]. K solves the continuous-time Riccati equation
(numpy, Hamiltonian method) on a grid of speeds and is interpolated; the weights move with speed
(FrontRearConfig): at a crawl the front wheel has no authority (V_ox^2/L) and the rear does the
balancing, so the front and the integral are weighted down and the rear's straightness up with
speed.

What the rider asks for is P1y*, the body's lean, with the observed disturbance d (the
observer of Eq. (V_by_DOB), the front steer in its model). In a steady turn
a = omega^2 P1y* + d; the turn must be one the front wheel holds within `turn_steer_max_rad` at
the speed the robot will have `stand_up_horizon_s` from now (braking in a leaned turn tightens
it), so at a crawl the body carries a lean (P1y* = -d/omega^2, counter-rolled) and at speed the
robot turns into it. Full steer asks for the roll budget. Braking is cut while the body leans
(stand up, then brake), as a motorcyclist does.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from control.config import FrontRearConfig

N_STATES = 5  # P1y - P1y*, W, V_ry, delta_f, q


def model(omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float) -> tuple[np.ndarray, np.ndarray]:
    """A, B of the module docstring (x = [P1y, W, V_ry, delta_f, q], u = [V_ry_dot, delta_f_dot])."""
    v, lr = v_ox_mps, l_m - l_f_m
    a, b = np.zeros((N_STATES, N_STATES)), np.zeros((N_STATES, 2))
    a[0, 1], a[0, 2] = 1.0, -l_f_m / l_m
    a[1, 0], a[1, 2], a[1, 3] = omega_rps**2, v / l_m, -(v**2) / l_m
    b[1, 1] = -(lr / l_m) * v
    b[2, 0] = 1.0
    b[3, 1] = 1.0
    a[4, 0] = 1.0
    return a, b


def care(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """P, the stabilising solution of A^T P + P A - P B R^-1 B^T P + Q = 0 (Hamiltonian method)."""
    n = a.shape[0]
    h = np.block([[a, -b @ np.linalg.solve(r, b.T)], [-q, -a.T]])
    ev, vec = np.linalg.eig(h)
    stable = np.argsort(ev.real)[:n]  # the Hamiltonian's eigenvalues pair up as +-lambda
    p = np.real(vec[n:, stable] @ np.linalg.inv(vec[:n, stable]))
    return 0.5 * (p + p.T)


def lqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """K = R^-1 B^T P: u = -K x minimises the integral of x^T Q x + u^T R u."""
    return np.linalg.solve(r, b.T @ care(a, b, q, r))


def weights(c: FrontRearConfig, v_ox_mps: float) -> tuple[np.ndarray, np.ndarray]:
    """Q, R at a speed: the integral and the front weighted down at a crawl, the rear's straightness up with speed."""
    f = min(1.0, v_ox_mps / c.full_authority_speed_mps) ** c.authority_exponent
    v_ry = 1.0 + (c.w_v_ry - 1.0) * min(1.0, v_ox_mps / c.rear_straight_speed_mps) ** 2
    q = np.diag([c.w_p1y, c.w_w, v_ry, c.w_delta_f, c.w_q * f])
    r = np.diag([c.r_u_r, c.r_u_f / max(f, 1e-3)])
    return q, r


class GainTable:
    """K(V_ox) on a grid of speeds, linearly interpolated (computed once, at construction)."""

    def __init__(self, omega_rps: float, l_m: float, l_f_m: float, c: FrontRearConfig) -> None:
        self.speeds = np.arange(c.grid_min_mps, c.grid_max_mps + 1e-9, c.grid_step_mps)
        self.gains = np.array([lqr(*model(omega_rps, v, l_m, l_f_m), *weights(c, v)) for v in self.speeds])
        self.closed_loop_max_re = max(
            float(np.linalg.eigvals(a - b @ k).real.max())
            for v, k in zip(self.speeds, self.gains) for a, b in [model(omega_rps, v, l_m, l_f_m)])

    def at(self, v_ox_mps: float) -> np.ndarray:
        v = min(max(v_ox_mps, self.speeds[0]), self.speeds[-1])
        step = self.speeds[1] - self.speeds[0]
        i = min(int((v - self.speeds[0]) / step), len(self.speeds) - 2)
        f = (v - self.speeds[i]) / step
        return (1.0 - f) * self.gains[i] + f * self.gains[i + 1]


@dataclasses.dataclass
class FrontRearBalance:
    """The law's own states: the commanded front steer and the roll-error integral."""

    table: GainTable
    front_steer_max_rad: float
    front_rate_max_rps: float
    q_max_ms: float  # anti-windup of the integral, m s
    delta_f_rad: float = 0.0
    delta_f_rate_rps: float = 0.0
    q_ms: float = 0.0

    def reset(self, delta_f_rad: float = 0.0) -> None:
        self.delta_f_rad, self.delta_f_rate_rps, self.q_ms = delta_f_rad, 0.0, 0.0

    def step(self, v_ox_mps: float, p1y_m: float, p1y_target_m: float, w_mps: float, v_ry_mps: float, dt_s: float,
             delta_f_target_rad: float = 0.0) -> float:
        """Advance the front steer and the integral; return u_r = V_ry_dot (m/s^2).

        The targets are an equilibrium of the model: the body at P1y*, the front wheel at the steady
        turn's kinematic angle delta_f*, the rear straight (V_ry* = W* = 0)."""
        k = self.table.at(v_ox_mps)
        err = p1y_m - p1y_target_m
        x = np.array([err, w_mps, v_ry_mps, self.delta_f_rad - delta_f_target_rad, self.q_ms])
        u_r, u_f = (-k @ x).tolist()
        rate = max(-self.front_rate_max_rps, min(self.front_rate_max_rps, u_f))
        new = max(-self.front_steer_max_rad, min(self.front_steer_max_rad, self.delta_f_rad + rate * dt_s))
        self.delta_f_rate_rps = (new - self.delta_f_rad) / dt_s if dt_s > 0 else 0.0
        self.delta_f_rad = new
        if not (abs(new) >= self.front_steer_max_rad - 1e-9 and err * self.q_ms > 0):  # no wind-up at the stop
            self.q_ms = max(-self.q_max_ms, min(self.q_max_ms, self.q_ms + err * dt_s))
        return u_r


def turn_accel_max(c: FrontRearConfig, v_soon_mps: float, l_m: float) -> tuple[float, float]:
    """(lean, steer): the steady turns the front wheel may hold for a lean and for the rider's steer.

    A lean is turned into only at speed (faded in over the turn ramp, within turn_steer_max_rad); the
    steer's turn is the front wheel's kinematic one within steer_turn_max_rad at every speed.
    """
    ramp = min(1.0, max(0.0, (v_soon_mps - c.turn_ramp_start_mps) / (c.turn_ramp_end_mps - c.turn_ramp_start_mps)))
    v2l = v_soon_mps**2 / l_m
    return v2l * math.tan(c.turn_steer_max_rad) * ramp, v2l * math.tan(c.steer_turn_max_rad)


def lean_target(steer_norm: float, p1yd_m: float | None, p1y_limit_m: float, d_mps2: float, omega_rps: float,
                lean_accel_max_mps2: float, steer_accel_max_mps2: float = math.inf) -> float:
    """P1y* from the grip (or remote) steer, the remote's P1yd and the observed disturbance d.

    The steady turn has a = omega^2 P1y* + d: the steer's and the remote P1yd's share (full steer:
    the roll budget's acceleration; together within steer_accel_max) plus the share of d the robot may turn into (within
    lean_accel_max); the rest of d the body carries. Then |P1y*| <= the budget.
    """
    w2 = omega_rps**2
    base = 0.0 if p1yd_m is None else p1yd_m
    steer = max(-1.0, min(1.0, steer_norm))
    a_steer = max(-steer_accel_max_mps2, min(steer_accel_max_mps2, w2 * (steer * p1y_limit_m + base)))
    a_lean = max(-lean_accel_max_mps2, min(lean_accel_max_mps2, d_mps2))
    return max(-p1y_limit_m, min(p1y_limit_m, (a_steer + a_lean - d_mps2) / w2))


def brake_share(c: FrontRearConfig, roll_rad: float) -> float:
    """The share of a brake request let through while the body leans: 1 upright, brake_share_min leaned."""
    x = (abs(roll_rad) - c.brake_lean_full_rad) / (c.brake_lean_min_rad - c.brake_lean_full_rad)
    return 1.0 - (1.0 - c.brake_share_min) * min(1.0, max(0.0, x))
