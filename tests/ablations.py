"""Controller configurations for ablation tests: the fifth session's controller, with chosen
additions of the sixth and seventh sessions turned back on (control/README.md, "Additions for riders")."""

from __future__ import annotations

import dataclasses
import math

from control.config import BalanceConfig, ControlConfig, EnvelopeConfig, ModeConfig


def controller_without(clamp_drive: bool = True, yaw_wait: bool = True, roll_brake: bool = True,
                       spin_limit: bool = True, steer_rate: bool = True) -> ControlConfig:
    """The default controller with the named additions taken out (True = taken out).

    spin_limit and steer_rate are the seventh session's (a standstill lean request gives way to the
    spin it drives; the front steer slows with speed); with everything taken out this is the fifth
    session's controller."""
    balance, envelope, mode = BalanceConfig(), EnvelopeConfig(), ModeConfig()
    if spin_limit:
        balance = dataclasses.replace(balance, standstill_spin_max_rps=0.0)
    if steer_rate:
        envelope = dataclasses.replace(envelope, steer_rate_accel_max_mps2=math.inf)
    if clamp_drive:
        balance = dataclasses.replace(balance, clamp_drive=False)
    if yaw_wait:
        mode = dataclasses.replace(mode, start_yaw_rate_max_rps=math.inf)
    if roll_brake:
        envelope = dataclasses.replace(envelope, roll_brake_above_mps=math.inf)
    return ControlConfig(balance=balance, envelope=envelope, mode=mode)
