"""Accepted ranges of every input, in one place (Python API, Zenoh and REST share them)."""

LEAN_RANGE_RAD = (-0.3, 0.3)  # the rider_lean joint's range
UNIT_RANGE = (-1.0, 1.0)  # throttle and steer, normalised
P1YD_RANGE_M = (-0.08, 0.08)  # |P1y| of 0.083 m puts an outrigger on the ground
PUSH_FORCE_MAX_N = 2000.0  # per component: a strong shove
PUSH_DURATION_RANGE_S = (0.001, 1.0)
STEP_DURATION_MAX_S = 600.0
COMMAND_MAX_BYTES = 4096  # a Zenoh command larger than this is rejected unread
WATCHDOG_S = 0.5  # the dead-man watchdog's default (wall seconds; python -m twin --watchdog-s)
