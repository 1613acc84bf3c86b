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

LIMB_AND_NECK_JOINTS = (
    "lf_shoulder", "lf_elbow", "lf_foot", "rf_shoulder", "rf_elbow", "rf_foot",
    "lh_hip", "lh_knee", "rh_hip", "rh_knee", "neck_yaw", "neck_pitch",
)


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """Noise (1 sigma), bias and latency of each sensor channel.

    Defaults: a good MEMS IMU (0.0005 rad attitude noise, 0.002 rad/s gyro
    noise), 14-bit motor encoders (0.0004 rad), a wheel speed from encoder
    differences (0.01 rad/s), grip-bar sensors at 1 % of full scale, and 2 ms
    of latency on every channel (a 500 Hz bus). Bias defaults to zero.
    """

    imu_roll_noise_rad: float = 0.0005
    imu_roll_bias_rad: float = 0.0
    gyro_noise_rps: float = 0.002
    gyro_bias_rps: float = 0.0
    encoder_noise_rad: float = 0.0004
    wheel_speed_noise_rps: float = 0.01
    grip_noise: float = 0.01
    latency_steps: int = 2

    @staticmethod
    def ideal() -> "SensorConfig":
        return SensorConfig(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


class SensorLayer:
    def __init__(self, model: mujoco.MjModel, config: SensorConfig, seed: int) -> None:
        self.model = model
        self.config = config
        self.rng = np.random.default_rng(seed)
        self._adr = {}
        for name in ["imu_quat", "imu_gyro", "front_steer_pos", "rear_steer_pos", "rear_wheel_vel"] + [
            f"{j}_pos" for j in LIMB_AND_NECK_JOINTS
        ]:
            s = model.sensor(name)
            self._adr[name] = (int(s.adr[0]), int(s.dim[0]))
        self._queue: collections.deque = collections.deque(maxlen=config.latency_steps + 1)

    def reset(self) -> None:
        self._queue.clear()

    def _read(self, data: mujoco.MjData, name: str) -> np.ndarray:
        adr, dim = self._adr[name]
        return data.sensordata[adr:adr + dim].copy()

    def measure(self, data: mujoco.MjData, grip_steer: float, grip_pull: float) -> Sensors:
        """Sample now; return the sample of `latency_steps` ago (the oldest while filling)."""
        c, rng = self.config, self.rng
        quat = self._read(data, "imu_quat")
        droll = c.imu_roll_bias_rad + (rng.normal(0.0, c.imu_roll_noise_rad) if c.imu_roll_noise_rad else 0.0)
        if droll:
            quat = _quat_mul(quat, np.array([math.cos(droll / 2), math.sin(droll / 2), 0.0, 0.0]))
        gyro = self._read(data, "imu_gyro") + c.gyro_bias_rps
        if c.gyro_noise_rps:
            gyro = gyro + rng.normal(0.0, c.gyro_noise_rps, 3)
        enc = c.encoder_noise_rad
        noise = (lambda: rng.normal(0.0, enc)) if enc else (lambda: 0.0)
        joints = {j: float(self._read(data, f"{j}_pos")[0]) + noise() for j in LIMB_AND_NECK_JOINTS}
        wheel = float(self._read(data, "rear_wheel_vel")[0])
        if c.wheel_speed_noise_rps:
            wheel += rng.normal(0.0, c.wheel_speed_noise_rps)
        gn = (lambda: rng.normal(0.0, c.grip_noise)) if c.grip_noise else (lambda: 0.0)
        sample = Sensors(
            imu_quat_wxyz=quat,
            imu_gyro_rps=gyro,
            front_steer_rad=float(self._read(data, "front_steer_pos")[0]) + noise(),
            rear_steer_rad=float(self._read(data, "rear_steer_pos")[0]) + noise(),
            rear_wheel_rps=wheel,
            joint_pos_rad=joints,
            grip_steer=max(-1.0, min(1.0, grip_steer + gn())) if grip_steer or c.grip_noise else 0.0,
            grip_pull=max(-1.0, min(1.0, grip_pull + gn())) if grip_pull or c.grip_noise else 0.0,
        )
        self._queue.append(sample)
        return self._queue[0]
