"""The dead-man's handle (control/watchdog.py), on its own: a silent source expires once after
timeout_s of wall time, a rider's robot is then braked until it stops, a new command ends it."""

from __future__ import annotations

import pytest

from control.watchdog import BRAKE_GRIP, DeadMan

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def test_a_silent_source_expires_once_after_the_timeout_and_a_neutral_command_never_does():
    w = DeadMan(0.5)
    w.heard("rider", True, 10.0)
    w.heard("remote", False, 10.0)
    assert w.expired(10.4, rider_present=True) == []
    assert w.expired(10.6, rider_present=True) == ["rider"]
    assert w.expired(11.6, rider_present=True) == []  # reported once


def test_an_expired_rider_is_braked_until_stopped_and_a_new_command_takes_over():
    w = DeadMan(0.5)
    w.heard("rider", True, 0.0)
    w.expired(1.0, rider_present=True)
    assert w.rider_grip(1.2, rider_present=True) == BRAKE_GRIP
    assert w.rider_grip(0.01, rider_present=True) == 0.0  # stopped: released, and done
    assert w.rider_grip(1.2, rider_present=True) is None
    w.heard("rider", True, 2.0)
    w.expired(3.0, rider_present=True)
    w.heard("rider", True, 3.1)  # the rider is back in charge
    assert w.rider_grip(1.2, rider_present=True) is None


def test_the_riderless_robot_is_never_braked_through_the_grip():
    w = DeadMan(0.5)
    w.heard("remote", True, 0.0)
    assert w.expired(1.0, rider_present=False) == ["remote"]
    assert w.rider_grip(1.0, rider_present=False) is None
