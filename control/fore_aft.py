"""Fore-aft perturbation from the limb phases (paper Sec. III-D, Figs. rocking, fore_aft).

Winter's anterior-posterior ground reaction force over a stance phase: a
braking (backward) force on the body early, a propulsive (forward) one late.
The limb's command (Fig. rocking, seen from the limb, whose base the body is)
is the opposite: one period of +sin over the stance. Summed over the limbs and
multiplied by -1 (Fig. fore_aft) the body decelerates in early stance and
accelerates in late stance. Each limb's command integrates to zero over its
stance, so the speed pulsates without drifting.
"""

from __future__ import annotations

from control.arrays import namespace
from control.config import LIMBS
from control.trajectory import cycle_fraction


def stance_acceleration(theta_rad, amplitude_mps2: float, duty_factor: float):
    """A limb's acceleration command over its stance (Fig. rocking), m/s^2.

    Positive in early stance, negative in late stance (the limb's view), zero in swing.
    """
    xp = namespace(theta_rad)
    s = cycle_fraction(theta_rad)
    return xp.where(s < duty_factor, amplitude_mps2 * xp.sin(2.0 * xp.pi * s / duty_factor), 0.0)


def body_acceleration(phases_rad: dict, amplitude_mps2: float, duty_by_limb: dict):
    """Sum over the four limbs, multiplied by -1 (Fig. fore_aft), m/s^2.

    The body is the base of the limb links, so it reproduces the opposite of
    the limbs' acceleration.
    """
    return -sum(stance_acceleration(phases_rad[j], amplitude_mps2, duty_by_limb[j]) for j in LIMBS)


def perturbation_torque(phases_rad: dict, amplitude_mps2: float, m_kg: float, r_r_m: float, duty_by_limb: dict):
    """Drive torque realising the body acceleration: tau = m a R_r, N m (added to the rider's)."""
    return m_kg * body_acceleration(phases_rad, amplitude_mps2, duty_by_limb) * r_r_m
