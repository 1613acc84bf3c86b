"""Quaternion helpers (w, x, y, z): shared by the sensor layer, the controller and the viewer.

roll_pitch_yaw and euler_rates take one robot's vectors (floats out) or a batch's, with a leading
robot axis (arrays out; control/arrays.py)."""

from __future__ import annotations


import numpy as np

from control.arrays import columns, namespace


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
    w, x, y, z = columns(q_wxyz)
    xp = namespace(w)
    roll = xp.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = xp.arcsin(xp.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = xp.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def euler_rates(roll, pitch, gyro_body) -> tuple:
    """Roll rate and yaw rate (rad/s) from body rates (ZYX Euler kinematics)."""
    p, q, r = gyro_body if isinstance(gyro_body, (tuple, list)) else columns(gyro_body)
    xp = namespace(roll, pitch, p)
    cp = xp.maximum(xp.cos(pitch), 1e-3)
    turn = q * xp.sin(roll) + r * xp.cos(roll)
    return p + turn * xp.tan(pitch), turn / cp
