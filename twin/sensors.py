"""The sensor layer: what the controller may see, with noise, bias and latency.

The controller never reads MuJoCo's state: it gets a `control.controller.Sensors`
built here from MuJoCo's *sensor* outputs (IMU quaternion and gyro, motor
angles, the rear wheel's speed; see koraidon.xml) and from the grip bar
(the rider's hands), each with configurable Gaussian noise, a constant bias,
and a latency in physics steps. Same seed, same noise.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import mujoco
import numpy as np

from control.controller import Sensors
from control.limbs import JOINTS
from control.rotations import quat_mul
from twin.terrain import gravity_tilt_quat

LIMB_AND_NECK_JOINTS = JOINTS  # the limbs' joints root to foot in LIMBS order, then the neck


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """Noise (1 sigma), bias and latency of each sensor channel.

    Defaults: a good MEMS IMU (0.0005 rad attitude noise, 0.002 rad/s gyro
    noise), 14-bit motor encoders (0.0004 rad), a wheel speed from encoder
    differences (0.01 rad/s), grip-bar sensors at 1 % of full scale, and one
    control period of latency on every channel (2 ms at 500 Hz). Bias defaults to zero.
    """

    imu_roll_noise_rad: float = 0.0005
    imu_roll_bias_rad: float = 0.0
    gyro_noise_rps: float = 0.002
    gyro_bias_rps: float = 0.0
    encoder_noise_rad: float = 0.0004
    wheel_speed_noise_rps: float = 0.01
    grip_noise: float = 0.01
    latency_steps: int = 1  # in control ticks
    accel_noise_mps2: float = 0.02  # a MEMS accelerometer's noise at 500 Hz
    accel_bias_mps2: float = 0.0  # on every axis

    @staticmethod
    def ideal() -> "SensorConfig":
        return SensorConfig(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0)


class SensorLayer:
    def __init__(self, model: mujoco.MjModel, config: SensorConfig, seed: int) -> None:
        self.model = model
        self.config = config
        self.rng = np.random.default_rng(seed)
        adr = lambda name: int(model.sensor(name).adr[0])  # noqa: E731
        self._quat = adr("imu_quat")
        self._gyro = adr("imu_gyro")
        self._accel = adr("imu_accel")
        # The accelerometer draws from its own stream, so adding it left every other channel's noise as it was.
        self.accel_rng = np.random.default_rng([seed, 11])
        self._front = adr("front_steer_pos")
        self._rear = adr("rear_steer_pos")
        self._wheel = adr("rear_wheel_vel")
        self._joint_adr = np.array([adr(f"{j}_pos") for j in LIMB_AND_NECK_JOINTS])
        self._queue: collections.deque = collections.deque(maxlen=config.latency_steps + 1)
        # The IMU's attitude estimate is relative to gravity, not to the road (twin/terrain.py).
        tilt = gravity_tilt_quat(model.opt.gravity)
        self._tilt = None if tilt == (1.0, 0.0, 0.0, 0.0) else tilt

    def measure(self, data: mujoco.MjData, grip_steer: float, grip_pull: float) -> Sensors:
        """Sample now; return the sample of `latency_steps` calls ago (the oldest while filling)."""
        c = self.config
        sd = data.sensordata
        # One draw per sample for every channel: [roll, gyro x3, encoders x14, wheel, grip x2].
        n = self.rng.standard_normal(21)
        q = self._quat
        w, x, y, z = sd[q:q + 4].tolist()
        if self._tilt is not None:
            w, x, y, z = quat_mul(self._tilt, (w, x, y, z)).tolist()
        droll = c.imu_roll_bias_rad + c.imu_roll_noise_rad * float(n[0])
        if droll:  # the attitude error as a small rotation about the body x axis: q * (cos, sin, 0, 0)
            ch, sh = math.cos(droll / 2), math.sin(droll / 2)
            w, x, y, z = w * ch - x * sh, x * ch + w * sh, y * ch + z * sh, z * ch - y * sh
        quat = (w, x, y, z)
        g = self._gyro
        gyro = (sd[g:g + 3] + c.gyro_bias_rps + c.gyro_noise_rps * n[1:4]).tolist()
        enc = c.encoder_noise_rad
        joints = dict(zip(LIMB_AND_NECK_JOINTS, (sd[self._joint_adr] + enc * n[6:18]).tolist()))
        sample = Sensors(
            imu_quat_wxyz=quat,
            imu_gyro_rps=gyro,
            front_steer_rad=float(sd[self._front]) + enc * float(n[4]),
            rear_steer_rad=float(sd[self._rear]) + enc * float(n[5]),
            rear_wheel_rps=float(sd[self._wheel]) + c.wheel_speed_noise_rps * float(n[18]),
            joint_pos_rad=joints,
            grip_steer=max(-1.0, min(1.0, grip_steer + c.grip_noise * float(n[19]))),
            grip_pull=max(-1.0, min(1.0, grip_pull + c.grip_noise * float(n[20]))),
            imu_accel_mps2=tuple((sd[self._accel:self._accel + 3] + c.accel_bias_mps2
                                  + c.accel_noise_mps2 * self.accel_rng.standard_normal(3)).tolist()),
        )
        self._queue.append(sample)
        return self._queue[0]
