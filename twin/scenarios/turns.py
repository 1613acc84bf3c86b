"""`twin-scenario turns`: how tightly the robot turns, against what the roll budget and the wheels allow.

At 0 (standing: the protected controller's standing turn, control/standstill.py), 0.5, 1.0, 1.5
and 2.0 m/s asked (a rider holding the speed with the grip bar), two inputs held for 12 s: full
steer alone, and full steer with the full lean that turns the same way (the paper's
counter-intuitive lean: toward the outside of the turn, Discussion). Measured over the last 6 s:
the yaw rate, the radius V/r, the speed held, the peak roll and outrigger contacts. Beside them
two bounds: the roll budget's g tan(budget)/V (a steady turn leans by atan(V r / g)) and the
wheels' kinematics V (tan delta_f,max + tan delta_r,clamp)/L (unbounded standing, where the rear
wheel stands sideways).
"""

from __future__ import annotations

import math

import numpy as np

from twin.scenarios.library import ScenarioResult, SpeedRider, _outrigger_events
from twin.scenarios.recorder import Recorder
from twin.twin import Twin

SPEEDS_MPS = (0.0, 0.5, 1.0, 1.5, 2.0)
SETTLE_S = 8.0
HOLD_S = 12.0
MEASURE_S = 6.0
G_MPS2 = 9.81


def turn_lean_rad(tw: Twin) -> float:
    """The full lean that turns left with the steer (+): leaning right, the paper's Discussion."""
    return -0.3


def one_turn(speed_mps: float, with_lean: bool, seed: int, controller: str) -> dict:
    tw = Twin(rider=True, seed=seed, controller=controller)
    rec = Recorder(tw)
    rider = SpeedRider(tw)
    rec.run(2.0, rider)
    rider.v_target = speed_mps
    rec.run(SETTLE_S if speed_mps > 0 else 1.0, rider)
    rider.steer = 1.0
    if with_lean:
        rider.lean_target = turn_lean_rad(tw)
    rec.run(HOLD_S, rider)
    s = rec.series()
    w = s["t"] >= s["t"][-1] - MEASURE_S
    yaw = float(np.mean(s["yaw_rate"][w]))
    v = float(np.mean(s["v_ox"][w]))
    return {
        "asked_mps": speed_mps,
        "held_mps": v,
        "yaw_rate_rps": yaw,
        "radius_m": abs(v / yaw) if abs(yaw) > 1e-3 else math.inf,  # 0 standing: about the front contact
        "peak_roll_rad": float(np.max(np.abs(s["roll"][s["t"] >= s["t"][-1] - HOLD_S]))),
        "outrigger_events": _outrigger_events(tw),
        "roll_bound_rps": (G_MPS2 * math.tan(tw.controller.protection_status.roll_budget_rad) / max(v, 0.05)
                           if speed_mps > 0 else math.inf),
        "wheel_bound_rps": v * (math.tan(tw.control_config.drive.front_steer_max_rad)
                                + math.tan(tw.control_config.balance.locomotion_steer_max_rad)) / tw.geometry.l_m
        if speed_mps > 0 else math.inf,
    }


def turns(seed: int = 0, controller: str = "protected") -> ScenarioResult:
    """The turning table of control/README.md, and the bars of the protected controller."""
    rows = {}
    for lean in (False, True):
        for v in SPEEDS_MPS:
            rows[f"{'steer + lean' if lean else 'steer'} @ {v} m/s"] = one_turn(v, lean, seed, controller)
    steer = {v: rows[f"steer @ {v} m/s"] for v in SPEEDS_MPS}
    slow = [r for r in rows.values() if r["held_mps"] <= 1.0 + 0.05]
    checks = {
        "no_turn_touches_the_outriggers": all(r["outrigger_events"] == 0 for r in rows.values()),
        "full_steer_at_0.5_turns_at_0.09_rps": steer[0.5]["yaw_rate_rps"] >= 0.09,
        "full_steer_at_1.5_turns_at_0.25_rps_holding_1.2": steer[1.5]["yaw_rate_rps"] >= 0.25 and steer[1.5]["held_mps"] >= 1.2,
        "tightest_turn_at_or_below_1_mps_is_0.3_rps": max((abs(r["yaw_rate_rps"]) for r in slow), default=0.0) >= 0.3,
    }
    return ScenarioResult("turns", rows, checks, {"t": np.zeros(1)}, [])


def table(result: ScenarioResult) -> str:
    """The rows as a markdown table."""
    lines = ["| input | asked m/s | held m/s | yaw rate rad/s | radius m | peak roll rad | contacts | g tan(budget)/V | V (tan df + tan dr)/L |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, r in result.metrics.items():
        lines.append(f"| {name.split(' @ ')[0]} | {r['asked_mps']:.1f} | {r['held_mps']:.2f} | {r['yaw_rate_rps']:.3f} | "
                     f"{r['radius_m']:.1f} | {r['peak_roll_rad']:.3f} | {r['outrigger_events']} | {r['roll_bound_rps']:.2f} | "
                     f"{r['wheel_bound_rps']:.2f} |")
    return "\n".join(lines)
