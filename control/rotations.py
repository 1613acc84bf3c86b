"""Quaternion helpers (w, x, y, z), pure floats: shared by the sensor layer, the controller and the viewer."""

from __future__ import annotations

import math

import numpy as np


def quat_mul(a, b) -> np.ndarray:
    """Hamilton product a * b of two (w, x, y, z) quaternions."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def roll_pitch_yaw(q_wxyz: np.ndarray) -> tuple[float, float, float]:
    """ZYX Euler angles (roll about x, pitch about y, yaw about z) of a unit quaternion."""
    w, x, y, z = q_wxyz
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def euler_rates(roll: float, pitch: float, gyro_body: np.ndarray) -> tuple[float, float]:
    """Roll rate and yaw rate (rad/s) from body rates (ZYX Euler kinematics)."""
    p, q, r = gyro_body
    cp = max(math.cos(pitch), 1e-3)
    roll_rate = p + (q * math.sin(roll) + r * math.cos(roll)) * math.tan(pitch)
    yaw_rate = (q * math.sin(roll) + r * math.cos(roll)) / cp
    return roll_rate, yaw_rate
