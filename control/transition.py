"""Rear-contact acceleration vectoring: the law active while delta_r travels.

Our design for the paper's transition between standstill (delta_r = +-pi/2,
balance by the drive torque, Eq. (tau_drive)) and locomotion (delta_r near 0,
balance by the steering rate, Eq. (u_run)); the paper's Fig. control_mode is
missing. Both laws act on one thing, the rear contact's velocity
V_r = v_w (cos delta_r, sin delta_r) with v_w = R_r omega_r. Wanting a
forward acceleration a_x (rider's drive or a brake) and a lateral one a_y (the
standstill DCM law, scaled by L/L_f from the support under the CoG to the rear
contact), the polar coordinates of V_r must move as

    v_w_dot     =  cos(delta_r) a_x + sin(delta_r) a_y       -> wheel torque
    delta_r_dot = (-sin(delta_r) a_x + cos(delta_r) a_y) / v_w -> steering rate

The torque gives each wanted acceleration its own effective mass (m_x forward, m_y sideways at
the rear contact, Table I), and (ours, issue 15) the lateral share is divided by sin(delta_r)
rather than multiplied, down to |sin delta_r| = s_min:

    tau = cos(delta_r) m_x R_r a_x + [s / max(s^2, s_min^2)] m_y R_r a_y,   s = sin(delta_r)

The wheel pushes along its heading, so a torque moves the contact sideways by only s tau: with
the plain projection s m_y R_r a_y the DCM law's gain falls as s^2 while delta_r travels, below
omega^2 (unstable) for |s| < 0.7 with these poles, and a stop that crawled to rest at
delta_r ~ 0.7 fell. Dividing keeps the full lateral authority; s_min bounds the forward side
effect near delta_r = 0, where the steering rate takes over.

At delta_r = +-pi/2 with a_x = 0 this is the standstill law exactly; near
delta_r = 0 it is the steering-rate law without the omega_r_dot term. In
between, the wheel turns toward the direction it must push, so starting and
stopping never trade balance for speed. |v_w| is floored at a small forward
speed, and a weak pull toward the mode's goal angle guarantees progress when
both accelerations vanish.
"""

from __future__ import annotations

from control.arrays import namespace


def vectoring(
    a_x_mps2,
    a_y_mps2,
    wheel_speed_mps,
    delta_r_rad,
    goal_rad,
    goal_gain_per_s: float,
    min_speed_mps: float,
    rate_limit_rps: float,
    m_x_r_kgm: float,
    m_y_r_kgm: float,
    lateral_authority_min: float,
) -> tuple:
    """Return (wheel torque in N m, delta_r_dot in rad/s) for the wanted contact accelerations
    (floats for one robot, arrays over a batch).

    m_x_r_kgm, m_y_r_kgm: effective forward and lateral masses times R_r (N m per m/s^2).
    lateral_authority_min: s_min of the module docstring.
    """
    xp = namespace(delta_r_rad, a_x_mps2, a_y_mps2, wheel_speed_mps)
    s, c = xp.sin(delta_r_rad), xp.cos(delta_r_rad)
    lateral = s / xp.maximum(s * s, lateral_authority_min * lateral_authority_min)
    torque = c * m_x_r_kgm * a_x_mps2 + lateral * m_y_r_kgm * a_y_mps2
    # Nearly still: take the forward direction. (Keeping the sign of a small backward
    # creep would turn the wheel the wrong way and lock the start at delta_r = pi/2.)
    v = xp.where(abs(wheel_speed_mps) < min_speed_mps, min_speed_mps, wheel_speed_mps)
    rate = (-s * a_x_mps2 + c * a_y_mps2) / v + goal_gain_per_s * (goal_rad - delta_r_rad)
    return torque, xp.clip(rate, -rate_limit_rps, rate_limit_rps)
