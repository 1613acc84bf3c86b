"""Rider and wireless-controller inputs (paper Sec. II, Fig. mecha_des).

The rider's hands act on the grip bar: strain gauges measure the steering
torque (normalised to [-1, 1] of its full scale) and a position sensor
measures pull (+, drive) or push (-, brake), also normalised to [-1, 1].
Without a rider, a wireless controller sends P1yd, a throttle and a steer.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from control.config import DriveConfig


def front_steer_from_grip(steer_torque_norm: float, config: DriveConfig) -> float:
    """delta_f (rad) from the grip bar's steering torque, within the front wheel's range.

    Positive torque (turning the bar to the left) steers the front wheel left.
    """
    delta = config.front_steer_gain_rad * steer_torque_norm
    return max(-config.front_steer_max_rad, min(config.front_steer_max_rad, delta))


def rider_drive_torque(grip_pull_norm: float, v_ox_mps: float, config: DriveConfig) -> float:
    """Rear drive torque (N m) from the grip-bar position sensor.

    Pulling (> 0) drives with up to tau_rider_max; pushing (< 0) brakes with up
    to tau_brake_max against the direction of travel, fading to zero as the
    robot stops (so a held brake never drives it backward). A grip at rest
    (|pull| < 0.05) gives the motor's coasting drag, -coast_drag x V_ox, so a
    released grip slows the robot down gently, as a motorcycle's engine does.
    """
    if abs(grip_pull_norm) < 0.05:
        return -config.coast_drag_nm_per_mps * v_ox_mps
    if grip_pull_norm >= 0.0:
        return grip_pull_norm * config.tau_rider_max_nm
    fade = math.tanh(v_ox_mps / 0.1)
    return grip_pull_norm * config.tau_brake_max_nm * fade


def remote_drive_torque(throttle: float, v_ox_mps: float, config: DriveConfig) -> float:
    """Wireless controller: throttle in [-1, 1] is a speed request (1.0 = remote_speed_max)."""
    v_target = max(0.0, throttle) * config.remote_speed_max_mps
    return config.remote_speed_gain_nm_per_mps * (v_target - v_ox_mps)


def speed_limited(tau_nm: float, v_ox_mps: float, v_limit_mps: float, config: DriveConfig) -> float:
    """The drive torque at most gain x (V_limit - V_ox): it fades as the limit nears and brakes past
    it (continuous, so a rider at full throttle at the limit gets a steady torque, not a chatter
    between the full pull and the cut), then clipped to the motor's limit."""
    tau_nm = min(tau_nm, config.speed_limit_gain_nm_per_mps * (v_limit_mps - v_ox_mps))
    return max(-config.tau_drive_max_nm, min(config.tau_drive_max_nm, tau_nm))


def desired_p1y(rider_present: bool, remote_enabled: bool, remote_p1yd_m: float, config: DriveConfig) -> float:
    """P1yd: 0 with a rider (the rider shifts weight instead), the remote's value without one."""
    if rider_present or not remote_enabled:
        return 0.0
    return max(-config.p1yd_max_m, min(config.p1yd_max_m, remote_p1yd_m))


class Demand(NamedTuple):
    """Stage 2 of a control tick: what the person at the controls asks for."""

    use_remote: bool
    tau_demand_nm: float
    wants_motion: bool
    steer: float
    p1yd_request_m: float


def arbitrate(grip_pull: float, grip_steer: float, remote, rider_present: bool, v_ox_mps: float,
              config: DriveConfig, throttle_start: float) -> Demand:
    """The rider's hands, or the wireless controller when riderless and enabled, or nobody (paper Sec. II)."""
    use_remote = (not rider_present) and remote.enabled
    if use_remote:
        tau = remote_drive_torque(remote.throttle, v_ox_mps, config)
        wants, steer = remote.throttle > throttle_start, remote.steer
    elif rider_present:
        tau = rider_drive_torque(grip_pull, v_ox_mps, config)
        wants, steer = grip_pull > throttle_start, grip_steer
    else:
        tau, wants, steer = 0.0, False, 0.0
    return Demand(use_remote, tau, wants, steer, desired_p1y(rider_present, use_remote, remote.p1yd_m, config))
