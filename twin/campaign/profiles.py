"""Rider profiles: seeded generators of input traces (issue 15, item 4).

A profile is a person (or a remote operator) at the controls. It is called
every 10 ms with the published state (what a rider feels and sees: the
simulator's truth, never the controller's internals) and returns the command
to send: ("rider", {lean_rad, throttle, steer}) or ("remote", {p1yd_m,
throttle, steer, enabled}). Same seed, same person.
"""

from __future__ import annotations

import math

import numpy as np

from twin.limits import LEAN_RANGE_RAD, P1YD_RANGE_M

TICK_S = 0.01
LEAN_MAX_RAD = LEAN_RANGE_RAD[1]
P1YD_MAX_M = P1YD_RANGE_M[1]


def _toward(x: float, target: float, max_step: float) -> float:
    return x + max(-max_step, min(max_step, target - x))


def speed_holder_throttle(v_target_mps: float, v_mps: float, brake: float) -> float:
    """A rider holding a speed on the grip bar (as twin.scenarios.library.SpeedRider); v_target 0 brakes with `brake`."""
    if v_target_mps <= 0.0:
        return -brake if v_mps > 0.05 else 0.0
    return max(-1.0, min(1.0, 0.08 + 1.2 * (v_target_mps - v_mps)))


class Profile:
    """Base: a seeded schedule of decisions, re-drawn when their hold time runs out."""

    name = "base"
    rider = True

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.t = 0.0
        self.next_change_s = 0.0

    def __call__(self, state: dict) -> tuple[str, dict]:
        if self.t >= self.next_change_s:
            self.next_change_s = self.t + self.decide(state)
        cmd = self.command(state)
        self.t += TICK_S
        return cmd

    def decide(self, state: dict) -> float:  # returns the hold time, s
        raise NotImplementedError

    def command(self, state: dict) -> tuple[str, dict]:
        raise NotImplementedError

    @staticmethod
    def rider_cmd(lean: float, throttle: float, steer: float) -> tuple[str, dict]:
        return "rider", {"lean_rad": round(lean, 6), "throttle": round(throttle, 6), "steer": round(steer, 6)}


class Cautious(Profile):
    """A speed holder choosing speeds in 0-2 m/s, with gentle steer (|s| <= 0.3) and lean (<= 0.1 rad)."""

    name = "cautious"

    def __init__(self, seed: int) -> None:
        super().__init__(seed)
        self.v_target = self.steer_target = self.lean_target = 0.0
        self.steer = self.lean = 0.0
        self.brake = 0.3

    def decide(self, state: dict) -> float:
        r = self.rng
        self.v_target = 0.0 if r.random() < 0.2 else float(r.uniform(0.3, 2.0))
        self.steer_target = float(r.uniform(-0.3, 0.3)) if r.random() < 0.6 else 0.0
        self.lean_target = float(r.uniform(-0.1, 0.1)) if r.random() < 0.5 else 0.0
        self.brake = float(r.uniform(0.2, 0.5))
        return float(r.uniform(4.0, 10.0))

    def command(self, state: dict) -> tuple[str, dict]:
        self.steer = _toward(self.steer, self.steer_target, 0.5 * TICK_S)
        self.lean = _toward(self.lean, self.lean_target, 0.3 * TICK_S)
        return self.rider_cmd(self.lean, speed_holder_throttle(self.v_target, state["v_ox_mps"], self.brake), self.steer)


class Newcomer(Profile):
    """Raw joystick values: abrupt changes, full deflections, the lean slider dragged anywhere."""

    name = "newcomer"

    def __init__(self, seed: int) -> None:
        super().__init__(seed)
        self.throttle = self.steer = self.lean = 0.0

    def decide(self, state: dict) -> float:
        r = self.rng
        self.throttle = float(r.choice([-1.0, -0.5, 0.0, 0.3, 0.6, 1.0, 1.0, float(r.uniform(-1, 1))]))
        self.steer = float(r.choice([-1.0, 1.0, 0.0, float(r.uniform(-1, 1)), float(r.uniform(-1, 1))]))
        if r.random() < 0.3:
            self.lean = float(r.uniform(-LEAN_MAX_RAD, LEAN_MAX_RAD))
        elif r.random() < 0.3:
            self.lean = 0.0
        return float(r.uniform(0.3, 3.0))

    def command(self, state: dict) -> tuple[str, dict]:
        return self.rider_cmd(self.lean, self.throttle, self.steer)


class Aggressive(Profile):
    """Top speed, full-lock steering, hard brakes, and off again at once."""

    name = "aggressive"

    def __init__(self, seed: int) -> None:
        super().__init__(seed)
        self.phase = "go"
        self.steer = self.lean = 0.0
        self.phase_end_s = 0.0

    def decide(self, state: dict) -> float:
        r = self.rng
        if self.t >= self.phase_end_s:
            self.phase = "brake" if self.phase == "go" else "go"
            self.phase_end_s = self.t + (float(r.uniform(3.0, 8.0)) if self.phase == "go" else float(r.uniform(1.0, 3.0)))
        self.steer = float(r.choice([-1.0, 1.0, 0.0]))
        self.lean = float(r.choice([-LEAN_MAX_RAD, LEAN_MAX_RAD, 0.0, 0.0]))
        return float(r.uniform(0.5, 2.0))

    def command(self, state: dict) -> tuple[str, dict]:
        if self.t >= self.phase_end_s:
            self.next_change_s = self.t
        throttle = 1.0 if self.phase == "go" else (-1.0 if state["v_ox_mps"] > 0.05 else 0.0)
        return self.rider_cmd(self.lean, throttle, self.steer)


class StopAndGo(Profile):
    """Go, stop, go again at any rhythm: starts while still rolling, reversals mid-transition, let-go stops."""

    name = "stop_and_go"

    def __init__(self, seed: int) -> None:
        super().__init__(seed)
        self.going = False
        self.v_target = 0.0
        self.stop_style = "brake"
        self.brake = 0.5
        self.steer = 0.0

    def decide(self, state: dict) -> float:
        r = self.rng
        self.going = not self.going
        if self.going:
            self.v_target = float(r.uniform(0.3, 2.0))
            self.steer = float(r.uniform(-0.2, 0.2)) if r.random() < 0.3 else 0.0
            return float(r.uniform(0.3, 6.0))
        self.stop_style = str(r.choice(["brake", "let_go", "reverse"]))
        self.brake = float(r.uniform(0.3, 1.0))
        self.steer = 0.0
        return float(r.uniform(0.0, 5.0))

    def command(self, state: dict) -> tuple[str, dict]:
        v = state["v_ox_mps"]
        if self.going:
            throttle = speed_holder_throttle(self.v_target, v, self.brake)
        elif self.stop_style == "let_go":
            throttle = 0.0
        elif self.stop_style == "reverse":  # the grip pushed hard, even after the stop
            throttle = -self.brake
        else:
            throttle = speed_holder_throttle(0.0, v, self.brake)
        return self.rider_cmd(0.0, throttle, self.steer)


class Riderless(Profile):
    """A remote operator: P1yd, throttle and steer on the wireless controller."""

    name = "riderless"
    rider = False

    def __init__(self, seed: int) -> None:
        super().__init__(seed)
        self.p1yd = self.throttle = self.steer = 0.0

    def decide(self, state: dict) -> float:
        r = self.rng
        self.throttle = 0.0 if r.random() < 0.25 else float(r.uniform(0.1, 1.0))
        self.steer = float(r.choice([0.0, float(r.uniform(-1, 1)), -1.0, 1.0]))
        self.p1yd = float(r.uniform(-P1YD_MAX_M, P1YD_MAX_M)) if r.random() < 0.4 else 0.0
        return float(r.uniform(1.0, 8.0))

    def command(self, state: dict) -> tuple[str, dict]:
        return "remote", {"p1yd_m": round(self.p1yd, 6), "throttle": round(self.throttle, 6),
                          "steer": round(self.steer, 6), "enabled": True}


class CalmThenWild(Profile):
    """Calm (as Cautious) for 20-40 s, then full inputs (as Aggressive) for the rest of the ride."""

    name = "calm_then_wild"

    def __init__(self, seed: int) -> None:
        super().__init__(seed)
        self.calm, self.wild = Cautious(seed), Aggressive(seed + 1)
        self.calm_s = float(self.rng.uniform(20.0, 40.0))

    def __call__(self, state: dict) -> tuple[str, dict]:
        self.t += TICK_S
        return (self.calm if self.t < self.calm_s else self.wild)(state)


class Rocking(Profile):
    """Holds a speed in 0.5-2 m/s and rocks the lean as a sine (0.1-0.3 rad, 1-6 s period), some steer."""

    name = "rocking"

    def __init__(self, seed: int) -> None:
        super().__init__(seed)
        self.v_target = self.amplitude = self.steer = 0.0
        self.period_s = 3.0

    def decide(self, state: dict) -> float:
        r = self.rng
        self.v_target = float(r.uniform(0.5, 2.0))
        self.amplitude = float(r.uniform(0.1, LEAN_MAX_RAD))
        self.period_s = float(r.uniform(1.0, 6.0))
        self.steer = float(r.uniform(-0.5, 0.5)) if r.random() < 0.3 else 0.0
        return float(r.uniform(8.0, 20.0))

    def command(self, state: dict) -> tuple[str, dict]:
        lean = self.amplitude * math.sin(2.0 * math.pi * self.t / self.period_s)
        return self.rider_cmd(lean, speed_holder_throttle(self.v_target, state["v_ox_mps"], 0.4), self.steer)


PROFILES = {p.name: p for p in (Cautious, Newcomer, Aggressive, StopAndGo, Riderless, CalmThenWild, Rocking)}


def make_profile(name: str, seed: int) -> Profile:
    if name not in PROFILES:
        raise ValueError(f"unknown profile {name!r}; one of {sorted(PROFILES)}")
    return PROFILES[name](seed)


__all__ = ["PROFILES", "make_profile", "Profile", "speed_holder_throttle"]
