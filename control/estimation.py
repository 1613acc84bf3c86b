"""Stage 1 of a control tick: what the controller knows, from its sensors only.

The IMU's attitude and rates, the rear wheel's steer and speed, and from them the paper's
quantities: P1y and its rate (E2PMD-LIP reading, Eq. (state_eq)), V_ox, V_ry (Eq. (V_ry)) and
V_by (Eq. (V_by)). Pure: no state, no simulator.
"""

from __future__ import annotations

from typing import NamedTuple

from control import locomotion, standstill
from control.arrays import namespace
from control.rotations import euler_rates, roll_pitch_yaw


class Estimate(NamedTuple):
    roll_rad: float
    pitch_rad: float
    roll_rate_rps: float
    yaw_rate_rps: float
    p1y_m: float
    p1y_dot_mps: float
    delta_r_rad: float
    omega_r_rps: float
    v_ox_mps: float  # R_r omega_r cos(delta_r): the controller's V_ox
    v_ry_mps: float
    v_by_mps: float


def estimate(s, geometry, attitude: tuple[float, float] | None = None) -> Estimate:
    """Eqs. (state_eq), (V_ry), (V_by) from a Sensors reading and the nominal RobotGeometry.

    attitude: (roll, pitch) from the attitude estimator (control/attitude.py) instead of the IMU's
    own quaternion (ControlConfig.attitude_source)."""
    g = geometry
    roll, pitch = attitude if attitude is not None else roll_pitch_yaw(s.imu_quat_wxyz)[:2]
    roll_rate, yaw_rate = euler_rates(roll, pitch, s.imu_gyro_rps)
    p1y, p1y_dot = standstill.p1y_from_roll(roll, roll_rate, g.l_eq_m)
    delta_r, omega_r = s.rear_steer_rad, s.rear_wheel_rps
    v_ox = locomotion.v_ox(g.r_r_m, omega_r, delta_r)
    v_ry = locomotion.v_ry(g.r_r_m, omega_r, delta_r)
    v_by = locomotion.v_by(p1y_dot, v_ry, g.l_m, g.l_f_m)
    return Estimate(roll, pitch, roll_rate, yaw_rate, p1y, p1y_dot, delta_r, omega_r, v_ox, v_ry, v_by)


def ground_wheel_speed(prev_rps, omega_r_rps, dt_s: float, accel_max_rps2: float):
    """omega_r as a wheel on the ground could have it: slew-limited to accel_max_rps2 (ours).

    On the ground the rear wheel carries the robot, and the drive cannot change its speed faster
    than tau_max / (m R_r). Lifted on an outrigger it carries nothing: its speed swings by
    +-1.4 m/s within 10 ms (campaign), and a mode machine reading it flipped between locomotion
    and a stop at every control tick. A slew limit passes a grounded wheel's speed unchanged and
    leaves a lifted wheel's swings at their mean. accel_max_rps2 <= 0: no limit.
    """
    if prev_rps is None or accel_max_rps2 <= 0.0:
        return omega_r_rps
    step = accel_max_rps2 * dt_s
    return prev_rps + namespace(omega_r_rps).clip(omega_r_rps - prev_rps, -step, step)
