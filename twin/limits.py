"""Accepted ranges of every input, and the one rule for a number, in one place (Python API, Zenoh and REST share them)."""

import math


def finite_number(value) -> float:
    """A real number as a float: not a bool, not a string, finite, of sensible size; else ValueError."""
    if isinstance(value, (bool, str, bytes)) or not hasattr(value, "__float__"):
        raise ValueError(f"must be a number, got {type(value).__name__}")
    try:
        v = float(value)  # a 400-digit integer overflows here
    except (OverflowError, TypeError, ValueError):
        raise ValueError("must be a number of sensible size") from None
    if not math.isfinite(v):
        raise ValueError(f"must be finite, got {v}")
    return v


LEAN_RANGE_RAD = (-0.3, 0.3)  # the rider_lean joint's range
UNIT_RANGE = (-1.0, 1.0)  # throttle and steer, normalised
P1YD_RANGE_M = (-0.08, 0.08)  # |P1y| of 0.083 m puts an outrigger on the ground
PUSH_FORCE_MAX_N = 2000.0  # per component: a strong shove
PUSH_DURATION_RANGE_S = (0.001, 1.0)
STEP_DURATION_MAX_S = 600.0
COMMAND_MAX_BYTES = 4096  # a Zenoh command larger than this is rejected unread
import control.watchdog as _watchdog  # noqa: E402

WATCHDOG_S = _watchdog.WATCHDOG_S  # the dead-man's default (python -m twin --watchdog-s)
