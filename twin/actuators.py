"""Actuators that limit like motors (issue 12, item 3): steering speed, the drive's torque-speed
curve, the servos' bandwidth. A plant option, `Twin(actuator_limits=ActuatorLimits())`.

MuJoCo's actuators in koraidon.xml already limit torque (forcerange) and the position servos
follow with the lag their gains and the limb's inertia give. What they do not have is what a
motor datasheet would add, applied here to the commands the plant receives, in the plant (the
controller is not told; its own rate limits are in control/config.py):

- steering motors: a maximum speed. The commanded angle moves toward the command at most this
  fast (a servo drive's speed limit);
- the rear drive motor: constant torque up to its base speed, then constant power
  (tau <= P / |omega|), both ways (motoring and braking);
- limb and neck servos: a first-order bandwidth on the position target (a servo drive's
  velocity loop): the joint target follows the command with time constant 1 / (2 pi f_c).

Every number, with its reason, is in twin/model/README.md ("Actuator limits").
On by default (`Twin`, the service, the campaign); `Twin(actuator_limits=None)` and
`twin-campaign run --no-actuator-limits` give MuJoCo's ideal motors for comparison.
"""

from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class ActuatorLimits:
    rear_steer_speed_max_rps: float = 8.0  # the controller asks at most 6 rad/s (BalanceConfig.steer_rate_max_rps)
    front_steer_speed_max_rps: float = 4.0
    drive_torque_max_nm: float = 200.0  # = the actuator's ctrlrange (koraidon.xml)
    drive_power_max_w: float = 2000.0  # base speed 10 rad/s (1.5 m/s at the 0.15 m wheel)
    servo_bandwidth_hz: float = 8.0  # limb and neck position targets

    def drive_torque_limit_nm(self, omega_rps: float) -> float:
        """Constant torque to the base speed P/T, constant power above it."""
        return min(self.drive_torque_max_nm, self.drive_power_max_w / max(abs(omega_rps), 1e-9))


class LimitedActuators:
    """The limits' state in the plant: the commanded steer angles and the filtered servo targets."""

    def __init__(self, limits: ActuatorLimits) -> None:
        self.limits = limits
        self.front = self.rear = None
        self.targets: dict | None = None

    def reset(self) -> None:
        self.front = self.rear = None
        self.targets = None

    def steer(self, front_cmd: float, rear_cmd: float, dt_s: float) -> tuple[float, float]:
        c = self.limits
        self.front = front_cmd if self.front is None else _toward(self.front, front_cmd, c.front_steer_speed_max_rps * dt_s)
        self.rear = rear_cmd if self.rear is None else _toward(self.rear, rear_cmd, c.rear_steer_speed_max_rps * dt_s)
        return self.front, self.rear

    def drive(self, tau_cmd_nm: float, omega_rps: float) -> float:
        lim = self.limits.drive_torque_limit_nm(omega_rps)
        return max(-lim, min(lim, tau_cmd_nm))

    def servos(self, targets: dict, dt_s: float) -> dict:
        if self.targets is None:
            self.targets = dict(targets)
            return self.targets
        a = 1.0 - math.exp(-2.0 * math.pi * self.limits.servo_bandwidth_hz * dt_s)
        self.targets = {k: self.targets.get(k, v) + a * (v - self.targets.get(k, v)) for k, v in targets.items()}
        return self.targets


def _toward(x: float, goal: float, step: float) -> float:
    return goal if abs(goal - x) <= step else x + math.copysign(step, goal - x)
