"""Attitude from the gyro and the accelerometer: a complementary filter that stays right in turns (ours, issue 12).

The paper's robot has an IMU (Fig. mecha_des) and does not say how its posture is estimated. We
chose a complementary filter over a Mahony filter or an EKF: the controller needs roll and pitch
only (yaw never enters a balance law), the gyro is good over seconds and the accelerometer over
tens of seconds, and one time constant says how they are blended; an EKF would add a model we
would have to tune and defend for no gain in the two angles.

    predict:  roll, pitch += Euler rates (ZYX kinematics of the gyro's body rates) * dt
    correct:  roll, pitch += trust * (angles of the gravity direction - roll, pitch) * dt / tau

The accelerometer measures specific force f = a - g in the body frame. A naive tilt takes f for
-g and is fooled by every acceleration of the IMU: in a steady turn at 1.5 m/s and 0.3 rad/s the
centripetal 0.45 m/s^2 tilts it by 0.046 rad, more than half the outriggers' 0.088. We subtract
the IMU's kinematic acceleration from what the controller knows without the simulator,
a = (V_ox_dot, omega_z V_ox, -omega_y V_ox) (forward speed V_ox from the rear wheel, Eq. (V_ry)'s
family; body rates from the gyro), and blend only what is left, which is gravity plus the
transients the time constant averages away. `trust` falls to 0 while |f| departs from g by
more than a few percent: a jolt is not gravity. Readings are one robot's vectors (floats) or a
batch's with a leading robot axis (arrays; control/arrays.py).
"""

from __future__ import annotations

import dataclasses
import math

from control.arrays import columns, namespace
from control.rotations import euler_rates

G_MPS2 = 9.81


def gravity_angles(f_body) -> tuple:
    """Roll and pitch (ZYX) of a body whose accelerometer reads specific force f = -g (at rest)."""
    fx, fy, fz = f_body
    xp = namespace(fx, fy, fz)
    return xp.arctan2(fy, fz), xp.arctan2(-fx, xp.sqrt(fy * fy + fz * fz))


@dataclasses.dataclass
class ComplementaryFilter:
    """Roll and pitch estimate, rad. `tau_s`: the accelerometer's blend time constant.

    roll_rad is None until the filter has started (a lone robot); over a batch, `started` says which
    robots have, and roll_rad is 0 for the others."""

    tau_s: float = 1.0
    imu_height_m: float = 0.0  # above the wheels' contact line: the IMU swings with the roll
    compensate_turns: bool = True  # False: the naive tilt (for comparison)
    levelling_s: float = 1.0  # the blend starts fast and reaches tau_s after this (a boot-time levelling)
    rate_filter_hz: float = 20.0  # low-pass of the roll acceleration taken from the gyro
    # It starts only after the accelerometer has read gravity alone this long (|f| within 2 % of g,
    # the IMU's own motion removed): a start while the robot drops onto an outrigger read 0.57 rad
    # from the impact. Not a still gyro: a ride may begin moving at its first tick.
    still_s: float = 0.1
    # The accelerometer is trusted in full while |f| is within this share of g, not at all past
    # twice it: a jolt (a wheel over a cable ramp) is no gravity, and tilted the estimate 0.05 rad.
    trust_band: float = 0.05

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.started = False
        self._roll, self.pitch_rad, self.t_s = 0.0, 0.0, 0.0
        self.p_prev, self.p_dot = None, 0.0
        self.v_oy_prev, self.v_oy_dot = None, 0.0
        self._still_for_s = 0.0

    @property
    def roll_rad(self):
        return None if self.started is False else self._roll

    @property
    def levelled(self):
        """Started and past the boot-time levelling: from here the estimate is to be used."""
        return self.started & (self.t_s >= self.levelling_s)

    def step(self, gyro_rps, accel_mps2, v_ox_mps, v_ox_dot_mps2, dt_s: float, v_oy_mps=0.0) -> tuple:
        """One sample. v_oy_mps: the body's lateral velocity from the steering (the robot crabs when
        the rear wheel steers: V_oy = (L_f/L) V_ry + (L_r/L) V_ox delta_f, control/closed_loop.py)."""
        p, q, r = columns(gyro_rps)
        fx, fy, fz = columns(accel_mps2)
        xp = namespace(p)
        if dt_s > 0:
            a = 1.0 - math.exp(-2.0 * math.pi * self.rate_filter_hz * dt_s)
            if self.p_prev is not None:
                self.p_dot = self.p_dot + a * ((p - self.p_prev) / dt_s - self.p_dot)
            if self.v_oy_prev is not None:
                self.v_oy_dot = self.v_oy_dot + a * ((v_oy_mps - self.v_oy_prev) / dt_s - self.v_oy_dot)
        self.p_prev, self.v_oy_prev = p, v_oy_mps
        if self.compensate_turns:
            # f = a_kin - g: remove the IMU's own acceleration, known from the wheel speed and the gyro:
            # the turn (V_ox_dot, r V_ox, -q V_ox) and the swing about the contact line (0, -p_dot h, -p^2 h).
            # With v = (V_ox, V_oy, 0): a = v_dot + omega x v.
            h, vy = self.imu_height_m, v_oy_mps
            fx = fx - (v_ox_dot_mps2 - r * vy)
            fy = fy - (self.v_oy_dot + r * v_ox_mps - self.p_dot * h)
            fz = fz - (-q * v_ox_mps + p * vy - p * p * h)
        roll_g, pitch_g = gravity_angles((fx, fy, fz))
        norm = xp.sqrt(fx * fx + fy * fy + fz * fz)
        was = self.started
        if not xp.all(was):
            # Start from the accelerometer once it has read gravity alone for still_s.
            still = abs(norm - G_MPS2) < 0.02 * G_MPS2
            self._still_for_s = xp.where(was, self._still_for_s, xp.where(still, self._still_for_s + dt_s, 0.0))
            starting = xp.logical_not(was) & (self._still_for_s >= self.still_s)
        else:
            starting = False
        roll, pitch = self._roll, self.pitch_rad
        roll_rate, _ = euler_rates(roll, pitch, (p, q, r))
        pitch_rate = q * xp.cos(roll) - r * xp.sin(roll)
        t_s = self.t_s + dt_s
        tau = xp.minimum(self.tau_s, 0.02 + self.tau_s * t_s / self.levelling_s)
        trust = xp.clip(2.0 - abs(norm - G_MPS2) / (self.trust_band * G_MPS2), 0.0, 1.0)
        k = trust * xp.minimum(1.0, dt_s / tau)
        self._roll = xp.where(was, roll + roll_rate * dt_s + k * (roll_g - roll), xp.where(starting, roll_g, 0.0))
        self.pitch_rad = xp.where(was, pitch + pitch_rate * dt_s + k * (pitch_g - pitch), xp.where(starting, pitch_g, 0.0))
        self.t_s = xp.where(was, t_s, self.t_s)
        self.started = was | starting
        return self._roll, self.pitch_rad
