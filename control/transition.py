"""Rear-contact acceleration vectoring: the law active while delta_r travels.

Our design for the paper's transition between standstill (delta_r = +-pi/2,
balance by the drive torque, Eq. (tau_drive)) and locomotion (delta_r near 0,
balance by the steering rate, Eq. (u_run)); the paper's Fig. control_mode is
missing. Both laws act on one thing, the rear contact's velocity
V_r = v_w (cos delta_r, sin delta_r) with v_w = R_r omega_r. Wanting a
forward acceleration a_x (rider's drive or a brake) and a lateral one a_y (the
standstill DCM law, scaled by L/L_f from the support under the CoG to the rear
contact), the polar coordinates of V_r must move as

    v_w_dot     =  cos(delta_r) a_x + sin(delta_r) a_y       -> torque  m R_r v_w_dot
    delta_r_dot = (-sin(delta_r) a_x + cos(delta_r) a_y) / v_w -> steering rate

At delta_r = +-pi/2 with a_x = 0 this is the standstill law exactly; near
delta_r = 0 it is the steering-rate law without the omega_r_dot term. In
between, the wheel turns toward the direction it must push, so starting and
stopping never trade balance for speed. |v_w| is floored at a small forward
speed, and a weak pull toward the mode's goal angle guarantees progress when
both accelerations vanish.
"""

from __future__ import annotations

import math


def vectoring(
    a_x_mps2: float,
    a_y_mps2: float,
    wheel_speed_mps: float,
    delta_r_rad: float,
    goal_rad: float,
    goal_gain_per_s: float,
    min_speed_mps: float,
    rate_limit_rps: float,
) -> tuple[float, float]:
    """Return (v_w_dot in m/s^2, delta_r_dot in rad/s) for the wanted contact accelerations."""
    s, c = math.sin(delta_r_rad), math.cos(delta_r_rad)
    v_w_dot = c * a_x_mps2 + s * a_y_mps2
    v = wheel_speed_mps
    if abs(v) < min_speed_mps:
        # Nearly still: take the forward direction. (Keeping the sign of a small backward
        # creep would turn the wheel the wrong way and lock the start at delta_r = pi/2.)
        v = min_speed_mps
    rate = (-s * a_x_mps2 + c * a_y_mps2) / v + goal_gain_per_s * (goal_rad - delta_r_rad)
    return v_w_dot, max(-rate_limit_rps, min(rate_limit_rps, rate))
