"""A rear wheel lifted on an outrigger is no speed over ground (the mode machine's, control/mode.py).

Lifted on an outrigger, the rear wheel's speed swings by +-1.4 m/s with a period of about 18 ms;
a mode machine reading it flips between locomotion and a stop every few control ticks. The mode
machine reads the wheel's speed slew-limited to what a wheel on the ground can do.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from control.config import ControlConfig, ModeConfig
from control.controller import Controller, RemoteCommand, Sensors
from control.estimation import ground_wheel_speed
from control.mode import LOCOMOTION, TRANSITION
from twin.twin import nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)
DT_S = 0.002  # the balance rate, 500 Hz


def test_a_grounded_wheels_speed_passes_the_slew_limit_unchanged():
    accel = 20.0  # rad/s^2 limit; the wheel speeds up at 15 rad/s^2
    w, prev = [15.0 * DT_S * k for k in range(200)], None
    for x in w:
        prev = ground_wheel_speed(prev, x, DT_S, accel)
    assert prev == pytest.approx(w[-1])


def test_a_lifted_wheels_swing_is_held_near_its_mean():
    """+-1.4 m/s at an 18 ms period (the campaign's swing) about a mean of 0.2 m/s: the slew limit
    a_max (14.3 m/s^2) leaves a triangle of about +-a_max T/4 = +-0.06 m/s, wandering by as much."""
    limit = Controller(G, ControlConfig()).ground_accel_max_rps2
    mean, swing = 0.2 / G.r_r_m, 1.4 / G.r_r_m
    prev, seen = mean, []
    for k in range(500):
        prev = ground_wheel_speed(prev, mean + swing * math.sin(2 * math.pi * k * DT_S / 0.018), DT_S, limit)
        seen.append(prev)
    assert max(abs(x - mean) for x in seen) * G.r_r_m < 0.15  # within 0.15 m/s of the mean, not 1.4


def test_the_slew_limit_is_twice_the_fastest_a_grounded_wheel_can_change_its_speed():
    c = Controller(G, ControlConfig())
    grounded = c.config.drive.tau_drive_max_nm / (G.m_lateral_rear_kg * G.r_r_m**2)  # tau_max / (m_y R_r^2)
    assert c.ground_accel_max_rps2 == pytest.approx(c.config.mode.ground_wheel_accel_margin * grounded)
    assert c.config.mode.ground_wheel_accel_margin == 2.0


def _sensors(roll: float, delta_r: float, wheel_rps: float, pull: float) -> Sensors:
    q = np.array([math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0])
    return Sensors(q, np.zeros(3), 0.0, delta_r, wheel_rps, {}, 0.0, pull)


@pytest.mark.parametrize("margin,most_changes", [(0.0, None), (2.0, 2)], ids=["raw_speed", "ground_speed"])
def test_a_lifted_rear_wheel_does_not_flip_the_mode_every_tick(margin, most_changes):
    """On an outrigger (roll 0.16 rad, as in ride aggressive 39 at 26.5 s), full throttle, the rear
    wheel at -0.6 rad swinging +-1.4 m/s about 0.2 m/s: with the raw speed the mode changes every
    few ticks; read as a wheel on the ground could turn, it changes at most twice in a second."""
    c = Controller(G, ControlConfig(mode=dataclasses.replace(ModeConfig(), ground_wheel_accel_margin=margin)))
    c.modes.mode = LOCOMOTION
    changes, last = 0, c.mode
    for k in range(500):
        wheel = (0.2 + 1.4 * math.sin(2 * math.pi * k * DT_S / 0.018)) / G.r_r_m
        c.step(_sensors(0.16, -0.6, wheel, 1.0), RemoteCommand(), DT_S)
        changes += c.mode != last
        last = c.mode
    assert c.modes.mode in (LOCOMOTION, TRANSITION)
    if most_changes is None:
        assert changes > 50  # the chatter of a mode machine on the raw speed
    else:
        assert changes <= most_changes


