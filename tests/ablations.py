"""Controller configurations for ablation tests: the fifth session's controller, with chosen
additions of the sixth session turned back on (control/README.md, "Additions for riders")."""

from __future__ import annotations

import dataclasses
import math

from control.config import BalanceConfig, ControlConfig, EnvelopeConfig, ModeConfig


def controller_without(clamp_drive: bool = True, yaw_wait: bool = True, roll_brake: bool = True) -> ControlConfig:
    """The default controller with the named additions taken out (True = taken out)."""
    balance, envelope, mode = BalanceConfig(), EnvelopeConfig(), ModeConfig()
    if clamp_drive:
        balance = dataclasses.replace(balance, clamp_drive=False)
    if yaw_wait:
        mode = dataclasses.replace(mode, start_yaw_rate_max_rps=math.inf)
    if roll_brake:
        envelope = dataclasses.replace(envelope, roll_brake_above_mps=math.inf)
    return ControlConfig(balance=balance, envelope=envelope, mode=mode)
