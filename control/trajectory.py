"""Toe trajectories of the point of action P_a (paper Sec. III-B, Fig. toe_tra).

Coordinates are sagittal, relative to the shoulder (forelimbs) or hip
(hindlimbs): x forward, z up, metres. A cycle is one limb phase period of
2 pi; phase 0 is touch-down. Stance covers the first `duty_factor` of the
cycle: P_a moves backward over the stroke w_traj at the ground clearance depth.
The stance fraction follows from the stroke (`stance_fraction`), so that the toe
moves back at the ground speed and stands still on the ground (ours: the paper
gives pi/w_traj but not the stance fraction).
Swing brings it forward on a sine-wave arc; interpolation points warp the
swing's time (hind: peak early, the higher initial elevation of heel-first
walkers) and shape the forelimb's sole pitch theta_yd for a toe-first contact.
Phases are floats or arrays over N robots (control/arrays.py).
"""

from __future__ import annotations

import math
import typing

from control.arrays import namespace
from control.config import TrajectoryConfig

TWO_PI = 2.0 * math.pi


class ToeTarget(typing.NamedTuple):
    """Desired P_a position (x_m, z_m) relative to the limb root, sole pitch (rad), stance flag."""

    x_m: float
    z_m: float
    pitch_rad: float
    stance: bool


def cycle_fraction(theta_rad):
    """Phase to the fraction of the cycle in [0, 1)."""
    return (theta_rad % TWO_PI) / TWO_PI


def stance_fraction(stroke_m: float, pi_over_w_traj_per_m: float) -> float:
    """Fraction of the cycle in stance for a toe that keeps still on the ground.

    Eq. (theta_CPG): the phase advances (pi/w_traj) V_ox, a cycle per 2 pi / (pi/w_traj)
    metres of ground. A stance of that fraction of the cycle covers stroke_m of ground,
    which the toe sweeps back relative to the trunk: slip zero.
    """
    return stroke_m * pi_over_w_traj_per_m / TWO_PI


def in_stance(theta_rad, duty_factor: float):
    return cycle_fraction(theta_rad) < duty_factor


def _hind_time_warp(sigma, peak_fraction: float):
    """Interpolation points (0,0), (peak_fraction, 0.5), (1,1): piecewise-linear warp."""
    return namespace(sigma).interp(sigma, (0.0, peak_fraction, 1.0), (0.0, 0.5, 1.0))


# Forelimb sole-pitch interpolation points over the swing (fraction, pitch / touchdown pitch).
_FORE_PITCH_SIGMA = (0.0, 0.15, 0.6, 0.85, 1.0)


def toe_target(theta_rad, depth_m, fore: bool, config: TrajectoryConfig, duty_factor: float) -> ToeTarget:
    """Desired P_a for a limb at phase theta (of one robot, or of each robot in a batch).

    Args:
        theta_rad: the limb's phase theta_j.
        depth_m: distance from the limb root down to the stance line (l_gnd_j), > 0.
        fore: forelimb (position + sole pitch) or hindlimb (position only).
        duty_factor: the limb's stance fraction (stance_fraction).
    """
    c = config
    xp = namespace(theta_rad)
    w = c.w_traj_fore_m if fore else c.w_traj_hind_m
    xc = c.x_center_fore_m if fore else c.x_center_hind_m
    s = cycle_fraction(theta_rad)
    beta = duty_factor
    stance = s < beta
    # Stance: P_a sweeps back over the stroke at the clearance depth; the fore sole lands toe-down.
    sigma = s / beta
    x_stance = xc + w / 2.0 - w * sigma
    pitch_stance = c.sole_pitch_touchdown_rad * xp.maximum(0.0, 1.0 - sigma / 0.15) if fore else 0.0 * sigma
    if not xp.any(xp.logical_not(stance)):  # every robot in stance: the swing is not needed
        return ToeTarget(x_stance, -depth_m + 0.0 * sigma, pitch_stance, stance)
    sigma = xp.maximum(0.0, (s - beta) / (1.0 - beta))
    # Forward travel: a cycloid (zero velocity at both ends) plus a cubic whose end slopes give the
    # toe swing_end_speed_fraction of its stance velocity at lift-off and touch-down, so that the
    # limb's momentum does not jump there (ours; the price is a short overshoot past the stroke).
    m = -c.swing_end_speed_fraction * (1.0 - beta) / beta
    x = xc - w / 2.0 + w * (sigma - xp.sin(TWO_PI * sigma) / TWO_PI + m * sigma * (1.0 - sigma) * (1.0 - 2.0 * sigma))
    if fore:
        height = c.swing_height_fore_m * xp.sin(math.pi * sigma)
        pitch_points = (
            0.0,
            c.sole_pitch_liftoff_rad,
            0.0,
            c.sole_pitch_touchdown_rad,
            c.sole_pitch_touchdown_rad,
        )
        pitch = xp.interp(sigma, _FORE_PITCH_SIGMA, pitch_points)
    else:
        height = c.swing_height_hind_m * xp.sin(math.pi * _hind_time_warp(sigma, c.hind_swing_peak_fraction))
        pitch = 0.0 * sigma
    return ToeTarget(xp.where(stance, x_stance, x), xp.where(stance, -depth_m, -depth_m + height),
                     xp.where(stance, pitch_stance, pitch), stance)
