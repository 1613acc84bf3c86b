"""Neck motion (paper Sec. III-C)."""

from __future__ import annotations

from control.arrays import namespace


def neck_pitch(theta_cpg_rad, g_neck_rad: float = 0.035):
    """theta_neck_pitch = -G_neck sin(theta_CPG), rad. Paper Eq. (neck pitch).

    Uses theta_CPG itself, not a lagged limb phase: the neck leads the limbs
    by the lag of the limb phases (control/cpg.py).
    """
    return -g_neck_rad * namespace(theta_cpg_rad).sin(theta_cpg_rad)


def neck_yaw(yaw_rate_rps, gain_s: float = 0.35, limit_rad: float = 0.4):
    """Neck yaw, rad: the head looks into the turn, in proportion to the yaw rate.

    Our expressive choice (the paper has two neck DOF but gives a law only for
    pitch): a gyro-measured yaw rate of +1 rad/s (turning left) turns the head
    0.35 rad to the left, saturating at the neck's 0.4 rad.
    """
    return namespace(yaw_rate_rps).clip(gain_s * yaw_rate_rps, -limit_rad, limit_rad)
