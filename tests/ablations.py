"""Controller configurations for ablation tests: the fifth session's controller, with chosen
additions of the sixth to eighteenth sessions turned back on (control/README.md, "Additions for riders")."""

from __future__ import annotations

import dataclasses
import math

from control.config import BalanceConfig, ControlConfig, EnvelopeConfig, ModeConfig


def controller_without(clamp_drive: bool = True, yaw_wait: bool = True, roll_brake: bool = True,
                       spin_limit: bool = True, steer_rate: bool = True, lean_room: bool = True,
                       still_start: bool = True, restart_wait: bool = True,
                       ground_speed: bool = True, lean_memory: bool = True, clamp_crab: bool = True,
                       early_handover: bool = True, turned_start: bool = True,
                       lean_prior: bool = True, crab_holds_steer: bool = True, clamp_widen: bool = True,
                       slow_p1yd: bool = True, tight_budget: bool = True,
                       rear_room: bool = True) -> ControlConfig:
    """The default controller with the named additions taken out (True = taken out).

    spin_limit and steer_rate are the seventh session's (a standstill lean request gives way to the
    spin it drives; the front steer slows with speed); lean_room and still_start the eighth's (a
    held lean may use 0.35 of the roll budget at the speed limit, not 0.8; a start waits for the
    spin to fall below 0.2 rad/s, not the sixth session's 0.4). With everything taken out this is
    the fifth session's controller. restart_wait is the ninth's (a start from inside a transition,
    a stop asked to go again or a stall, waits as a start from standstill does). ground_speed is
    the tenth's (the mode machine reads the rear wheel's speed slew-limited to what a wheel on the
    ground can do). lean_memory and clamp_crab are the eleventh's (the speed limit remembers the
    largest lean held; the front wheel crabs with the rear at its clamp). early_handover and
    turned_start are the twelfth's, the default since the thirteenth (the locomotion law takes a
    start over from 0.2 m/s with the wheel up to its clamp, not from 0.4; until the wheel has
    turned, a start goes back to a stop when the body leaves twice the wait's bounds). lean_prior is
    the fourteenth's (the lean memory begins each ride at the told-of rider's full lean);
    crab_holds_steer and clamp_widen the fifteenth's (while the crab acts the rider's steer away from
    it is held at 0; held at the clamp at a crawl, the rear steer's clamp widens to 1.1 rad);
    slow_p1yd the sixteenth's (the remote's P1yd moves at 0.05 m/s in locomotion, not 0.25);
    tight_budget the seventeenth's (the roll budget is 0.62 of the outriggers, not 0.68); rear_room
    the eighteenth's (the governor holds the steady rear steer to 0.5 rad, not 0.6). A ride pinned
    before an addition takes that addition out too: it is the ride as it was found (SINCE_16, SINCE_17)."""
    balance, envelope, mode = BalanceConfig(), EnvelopeConfig(), ModeConfig()
    if lean_room:
        envelope = dataclasses.replace(envelope, held_disturbance_share=0.8)
    if still_start:
        mode = dataclasses.replace(mode, start_yaw_rate_max_rps=0.4)
    if restart_wait:
        mode = dataclasses.replace(mode, restart_waits=False)
    if ground_speed:
        mode = dataclasses.replace(mode, ground_wheel_accel_margin=0.0)
    if lean_memory:
        envelope = dataclasses.replace(envelope, lean_memory_share=0.0)
    if lean_prior:
        envelope = dataclasses.replace(envelope, lean_memory_prior_share=0.0)
    if clamp_crab:
        balance = dataclasses.replace(balance, clamp_crab=False)
    if crab_holds_steer:
        balance = dataclasses.replace(balance, clamp_crab_holds_steer=False)
    if clamp_widen:
        balance = dataclasses.replace(balance, clamp_widen_max_rad=0.0)
    if slow_p1yd:
        envelope = dataclasses.replace(envelope, p1yd_rate_max_mps=0.25)
    if tight_budget:
        envelope = dataclasses.replace(envelope, roll_budget_fraction=0.68)
    if rear_room:
        envelope = dataclasses.replace(envelope, rear_steer_ss_max_rad=0.6)
    if early_handover:
        mode = dataclasses.replace(mode, locomotion_on_fast_speed_mps=0.4)
    if turned_start:
        mode = dataclasses.replace(mode, start_waits_until_turned=False)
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


ADDITIONS = ("clamp_drive", "yaw_wait", "roll_brake", "spin_limit", "steer_rate", "lean_room", "still_start",
             "restart_wait", "ground_speed", "lean_memory", "clamp_crab", "early_handover", "turned_start", "lean_prior",
             "crab_holds_steer", "clamp_widen", "slow_p1yd", "tight_budget", "rear_room")
SINCE_17 = ("rear_room",)  # the eighteenth session's: rides pinned before it take it out
SINCE_16 = ("tight_budget",) + SINCE_17  # the seventeenth session's and later


def default_without(*names: str) -> ControlConfig:
    """The default controller with only the named additions taken out (controller_without's names)."""
    unknown = set(names) - set(ADDITIONS)
    if unknown:
        raise ValueError(f"unknown additions {sorted(unknown)}; known: {ADDITIONS}")
    return controller_without(**{a: a in names for a in ADDITIONS})
