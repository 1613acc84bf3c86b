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
from control.rotations import quat_mul

LIMB_AND_NECK_JOINTS = (
    "lf_shoulder", "lf_elbow", "lf_foot", "rf_shoulder", "rf_elbow", "rf_foot",
    "lh_hip", "lh_knee", "rh_hip", "rh_knee", "neck_yaw", "neck_pitch",
)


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

    @staticmethod
    def ideal() -> "SensorConfig":
        return SensorConfig(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0)


class SensorLayer:
    def __init__(self, model: mujoco.MjModel, config: SensorConfig, seed: int) -> None:
        self.model = model
        self.config = config
        self.rng = np.random.default_rng(seed)
        adr = lambda name: int(model.sensor(name).adr[0])  # noqa: E731
        self._quat = adr("imu_quat")
        self._gyro = adr("imu_gyro")
        self._front = adr("front_steer_pos")
        self._rear = adr("rear_steer_pos")
        self._wheel = adr("rear_wheel_vel")
        self._joints = [(j, adr(f"{j}_pos")) for j in LIMB_AND_NECK_JOINTS]
        self._queue: collections.deque = collections.deque(maxlen=config.latency_steps + 1)

    def reset(self) -> None:
        self._queue.clear()

    def measure(self, data: mujoco.MjData, grip_steer: float, grip_pull: float) -> Sensors:
        """Sample now; return the sample of `latency_steps` calls ago (the oldest while filling)."""
        c = self.config
        sd = data.sensordata
        # One draw per sample for every channel: [roll, gyro x3, encoders x14, wheel, grip x2].
        n = self.rng.standard_normal(21)
        q = self._quat
        quat = np.array(sd[q:q + 4])
        droll = c.imu_roll_bias_rad + c.imu_roll_noise_rad * n[0]
        if droll:
            quat = quat_mul(quat, np.array([math.cos(droll / 2), math.sin(droll / 2), 0.0, 0.0]))
        g = self._gyro
        gyro = np.array(sd[g:g + 3]) + c.gyro_bias_rps + c.gyro_noise_rps * n[1:4]
        enc = c.encoder_noise_rad
        joints = {name: float(sd[a]) + enc * float(n[6 + i]) for i, (name, a) in enumerate(self._joints)}
        sample = Sensors(
            imu_quat_wxyz=quat,
            imu_gyro_rps=gyro,
            front_steer_rad=float(sd[self._front]) + enc * float(n[4]),
            rear_steer_rad=float(sd[self._rear]) + enc * float(n[5]),
            rear_wheel_rps=float(sd[self._wheel]) + c.wheel_speed_noise_rps * float(n[18]),
            joint_pos_rad=joints,
            grip_steer=max(-1.0, min(1.0, grip_steer + c.grip_noise * float(n[19]))),
            grip_pull=max(-1.0, min(1.0, grip_pull + c.grip_noise * float(n[20]))),
        )
        self._queue.append(sample)
        return self._queue[0]
