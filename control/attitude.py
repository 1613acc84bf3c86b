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
more than a few percent: a jolt is not gravity.
"""

from __future__ import annotations

import dataclasses
import math

from control.rotations import euler_rates

G_MPS2 = 9.81


def gravity_angles(f_body) -> tuple[float, float]:
    """Roll and pitch (ZYX) of a body whose accelerometer reads specific force f = -g (at rest)."""
    fx, fy, fz = f_body
    return math.atan2(fy, fz), math.atan2(-fx, math.hypot(fy, fz))


@dataclasses.dataclass
class ComplementaryFilter:
    """Roll and pitch estimate, rad. `tau_s`: the accelerometer's blend time constant."""

    tau_s: float = 1.0
    imu_height_m: float = 0.0  # above the wheels' contact line: the IMU swings with the roll
    compensate_turns: bool = True  # False: the naive tilt (for comparison)
    levelling_s: float = 1.0  # the blend starts fast and reaches tau_s after this (a boot-time levelling)
    rate_filter_hz: float = 20.0  # low-pass of the roll acceleration taken from the gyro
    roll_rad: float | None = None
    pitch_rad: float = 0.0
    t_s: float = 0.0
    p_prev: float | None = None
    p_dot: float = 0.0
    v_oy_prev: float | None = None
    v_oy_dot: float = 0.0
    # It starts only after the accelerometer has read gravity alone this long (|f| within 2 % of g,
    # the IMU's own motion removed): a start while the robot drops onto an outrigger read 0.57 rad
    # from the impact. Not a still gyro: a ride may begin moving at its first tick.
    still_s: float = 0.1
    _still_for_s: float = 0.0
    # The accelerometer is trusted in full while |f| is within this share of g, not at all past
    # twice it: a jolt (a wheel over a cable ramp) is no gravity, and tilted the estimate 0.05 rad.
    trust_band: float = 0.05

    def reset(self) -> None:
        self.roll_rad, self.p_prev, self.p_dot, self.t_s = None, None, 0.0, 0.0
        self.v_oy_prev, self.v_oy_dot = None, 0.0
        self._still_for_s = 0.0

    @property
    def levelled(self) -> bool:
        """Started and past the boot-time levelling: from here the estimate is to be used."""
        return self.roll_rad is not None and self.t_s >= self.levelling_s

    def step(self, gyro_rps, accel_mps2, v_ox_mps: float, v_ox_dot_mps2: float, dt_s: float,
             v_oy_mps: float = 0.0) -> tuple[float, float]:
        """One sample. v_oy_mps: the body's lateral velocity from the steering (the robot crabs when
        the rear wheel steers: V_oy = (L_f/L) V_ry + (L_r/L) V_ox delta_f, control/closed_loop.py)."""
        p, q, r = gyro_rps
        fx, fy, fz = accel_mps2
        if dt_s > 0:
            a = 1.0 - math.exp(-2.0 * math.pi * self.rate_filter_hz * dt_s)
            if self.p_prev is not None:
                self.p_dot += a * ((p - self.p_prev) / dt_s - self.p_dot)
            if self.v_oy_prev is not None:
                self.v_oy_dot += a * ((v_oy_mps - self.v_oy_prev) / dt_s - self.v_oy_dot)
        self.p_prev, self.v_oy_prev = p, v_oy_mps
        if self.compensate_turns:
            # f = a_kin - g: remove the IMU's own acceleration, known from the wheel speed and the gyro:
            # the turn (V_ox_dot, r V_ox, -q V_ox) and the swing about the contact line (0, -p_dot h, -p^2 h).
            # With v = (V_ox, V_oy, 0): a = v_dot + omega x v.
            h, vy = self.imu_height_m, v_oy_mps
            fx -= v_ox_dot_mps2 - r * vy
            fy -= self.v_oy_dot + r * v_ox_mps - self.p_dot * h
            fz -= -q * v_ox_mps + p * vy - p * p * h
        roll_g, pitch_g = gravity_angles((fx, fy, fz))
        if self.roll_rad is None:
            # Start from the accelerometer once it has read gravity alone for still_s.
            still = abs(math.sqrt(fx * fx + fy * fy + fz * fz) - G_MPS2) < 0.02 * G_MPS2
            self._still_for_s = self._still_for_s + dt_s if still else 0.0
            if self._still_for_s < self.still_s:
                return 0.0, 0.0
            self.roll_rad, self.pitch_rad = roll_g, pitch_g
            return self.roll_rad, self.pitch_rad
        roll_rate, _ = euler_rates(self.roll_rad, self.pitch_rad, (p, q, r))
        pitch_rate = q * math.cos(self.roll_rad) - r * math.sin(self.roll_rad)
        self.t_s += dt_s
        tau = min(self.tau_s, 0.02 + self.tau_s * self.t_s / self.levelling_s)
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        trust = min(1.0, max(0.0, 2.0 - abs(norm - G_MPS2) / (self.trust_band * G_MPS2)))
        k = trust * min(1.0, dt_s / tau)
        self.roll_rad += roll_rate * dt_s + k * (roll_g - self.roll_rad)
        self.pitch_rad += pitch_rate * dt_s + k * (pitch_g - self.pitch_rad)
        return self.roll_rad, self.pitch_rad
