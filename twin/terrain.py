"""Inclined roads by tilting gravity: the cant the paper names, and slopes (issue 12, item 4).

The paper's motivation for its base model: "even slight inclinations of the road surface
triggered rear-wheel steering to maintain balance, resulting in continuous rear steering input
and difficulty in maintaining straight-line motion." We reproduce a road tilted by an angle by
tilting gravity in the road's frame, which is the same physics (the world frame of the model is
the road's): the keyframes, the floor and the cable ramp stay as they are.

- `cross_slope` (a cant): the road rises toward +y (left) by `angle`: gravity gains a component
  toward -y, g_road = g (0, -sin a, -cos a). Default 0.035 rad (2 deg).
- `slope`: the road rises toward +x (ahead) by `angle` (uphill for a positive angle, downhill for
  a negative one): g_road = g (-sin a, 0, -cos a). Default 0.05 rad.

What the controller sees is what a real IMU's attitude estimate gives: the attitude relative to
gravity, not to the road (twin/sensors.py rotates MuJoCo's road-frame orientation by
`gravity_tilt_quat`). The outriggers touch the road, so the state's `roll_rad` stays road-relative.
"""

from __future__ import annotations

import math

import numpy as np

G_MPS2 = 9.81
INCLINED = ("cross_slope", "slope")
DEFAULT_ANGLE_RAD = {"cross_slope": 0.035, "slope": 0.05}
ANGLE_MAX_RAD = 0.15  # 8.6 deg: well past anything the paper's robot would ride


def gravity(terrain: str, angle_rad: float) -> np.ndarray:
    """Gravity in the road's frame, m/s^2."""
    if terrain == "cross_slope":
        return G_MPS2 * np.array([0.0, -math.sin(angle_rad), -math.cos(angle_rad)])
    if terrain == "slope":
        return G_MPS2 * np.array([-math.sin(angle_rad), 0.0, -math.cos(angle_rad)])
    return np.array([0.0, 0.0, -G_MPS2])


def gravity_tilt_quat(gravity_mps2) -> tuple[float, float, float, float]:
    """The rotation (w, x, y, z) from the road's frame to a gravity-aligned one (gravity along -z).

    Composed on the left of a road-frame attitude it gives the attitude an IMU's estimator reports.
    """
    g = np.asarray(gravity_mps2, dtype=float)
    down = g / np.linalg.norm(g)
    target = np.array([0.0, 0.0, -1.0])
    axis = np.cross(down, target)
    s, c = float(np.linalg.norm(axis)), float(np.dot(down, target))
    if s < 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    half = 0.5 * math.atan2(s, c)
    ax = axis / s * math.sin(half)
    return (math.cos(half), float(ax[0]), float(ax[1]), float(ax[2]))
