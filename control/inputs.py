"""Rider and wireless-controller inputs (paper Sec. II, Fig. mecha_des).

The rider's hands act on the grip bar: strain gauges measure the steering
torque (normalised to [-1, 1] of its full scale) and a position sensor
measures pull (+, drive) or push (-, brake), also normalised to [-1, 1].
Without a rider, a wireless controller sends P1yd, a throttle and a steer. Each value is a float
for one robot or an array over a batch (control/arrays.py).
"""

from __future__ import annotations

from typing import NamedTuple

from control.arrays import namespace
from control.config import DriveConfig


def front_steer_from_grip(steer_torque_norm, config: DriveConfig):
    """delta_f (rad) from the grip bar's steering torque, within the front wheel's range.

    Positive torque (turning the bar to the left) steers the front wheel left.
    """
    delta = config.front_steer_gain_rad * steer_torque_norm
    return namespace(delta).clip(delta, -config.front_steer_max_rad, config.front_steer_max_rad)


def rider_drive_torque(grip_pull_norm, v_ox_mps, config: DriveConfig):
    """Rear drive torque (N m) from the grip-bar position sensor.

    Pulling (> 0) drives with up to tau_rider_max; pushing (< 0) brakes with up
    to tau_brake_max against the direction of travel, fading to zero as the
    robot stops (so a held brake never drives it backward). A grip at rest
    (|pull| < 0.05) gives the motor's coasting drag, -coast_drag x V_ox, so a
    released grip slows the robot down gently, as a motorcycle's engine does.
    """
    xp = namespace(grip_pull_norm, v_ox_mps)
    brake = grip_pull_norm * config.tau_brake_max_nm * xp.tanh(v_ox_mps / 0.1)
    drive = xp.where(grip_pull_norm >= 0.0, grip_pull_norm * config.tau_rider_max_nm, brake)
    return xp.where(abs(grip_pull_norm) < 0.05, -config.coast_drag_nm_per_mps * v_ox_mps, drive)


def remote_drive_torque(throttle, v_ox_mps, config: DriveConfig):
    """Wireless controller: throttle in [-1, 1] is a speed request (1.0 = remote_speed_max)."""
    v_target = namespace(throttle).maximum(0.0, throttle) * config.remote_speed_max_mps
    return config.remote_speed_gain_nm_per_mps * (v_target - v_ox_mps)


def speed_limited(tau_nm, v_ox_mps, v_limit_mps, config: DriveConfig):
    """The drive torque at most gain x (V_limit - V_ox): it fades as the limit nears and brakes past
    it (continuous, so a rider at full throttle at the limit gets a steady torque, not a chatter
    between the full pull and the cut), then clipped to the motor's limit."""
    xp = namespace(tau_nm, v_ox_mps, v_limit_mps)
    tau_nm = xp.minimum(tau_nm, config.speed_limit_gain_nm_per_mps * (v_limit_mps - v_ox_mps))
    return xp.clip(tau_nm, -config.tau_drive_max_nm, config.tau_drive_max_nm)


def desired_p1y(rider_present, remote_enabled, remote_p1yd_m, config: DriveConfig):
    """P1yd: 0 with a rider (the rider shifts weight instead), the remote's value without one."""
    xp = namespace(rider_present, remote_enabled, remote_p1yd_m)
    lean = xp.clip(remote_p1yd_m, -config.p1yd_max_m, config.p1yd_max_m)
    return xp.where(rider_present | xp.logical_not(remote_enabled), 0.0, lean)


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
    xp = namespace(grip_pull, v_ox_mps, rider_present, remote.enabled)
    use_remote = xp.logical_not(rider_present) & remote.enabled
    # Each source's torque only where some robot uses it (for one robot: the one it uses).
    tau = 0.0 * v_ox_mps
    if xp.any(rider_present):
        tau = xp.where(rider_present, rider_drive_torque(grip_pull, v_ox_mps, config), tau)
    if xp.any(use_remote):
        tau = xp.where(use_remote, remote_drive_torque(remote.throttle, v_ox_mps, config), tau)
    wants = xp.where(use_remote, remote.throttle > throttle_start, rider_present & (grip_pull > throttle_start))
    steer = xp.where(use_remote, remote.steer, xp.where(rider_present, grip_steer, 0.0))
    return Demand(use_remote, tau, wants, steer, desired_p1y(rider_present, use_remote, remote.p1yd_m, config))
