"""A model rider who rides a course as a person does (docs/OPERABILITY.md).

It looks ahead along the course's line (pure pursuit: the arc to a point a lookahead distance
ahead, curvature kappa = 2 sin(alpha) / L_d), and asks for that curvature with the grip's steer
and the lean together. At speed it leans the paper's counter-intuitive way: toward the outside of
the turn (Discussion: opposite to a bicycle); at a walk it leaves the lean upright. It holds a
chosen speed with the grip's pull, and for a stop box brakes to stop at the box's centre.

A person is not instant: what it decides reaches its hands and body after a reaction delay
(0.2-0.3 s), and its lean moves at most about 1 rad/s. It sees the truth (where it is, its
heading and speed), as a rider sees the road; the controller still sees only its sensors.

Seeded: the same seed gives the same rider (skill, speed, delay, lookahead). For comparison the
same rider can lean a bicycle's way (into the turn, the newcomer's habit the paper warns of) or
not at all (`RiderTraits.lean_style`), and can turn round standing where the line is tighter than
it can ride (`RiderTraits.pivots`: it stops, holds full steer until it faces the line, lets go and
rides on; the protected controller's standing turn, control/README.md "Turning").
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from twin.courses import Course, CourseLine

LEAN_FULL_RAD = 0.3  # the rider API's full lean (twin.limits)
LEAN_SPEED_MPS = 0.4  # below, the rider sits upright: the counter-intuitive lean is a thing of speed
STEER_SPEED_MPS = 0.3  # below, the steer fades to none: at a standstill it only spins the robot (the start waits)
BRAKE_DECEL_MPS2 = 0.5  # the deceleration the rider plans a stop with
LEAN_STYLES = ("paper", "bicycle", "none")  # the paper's lean, a bicycle rider's habit, the grip alone
LEAN_SIGN = {"paper": -1.0, "bicycle": 1.0, "none": 0.0}  # lean per unit of turn (+ turn: left)
PIVOT_FROM_RAD = math.radians(60.0)  # a pivoting rider stops and turns standing when the line is this far off its heading ...
PIVOT_UNTIL_RAD = math.radians(45.0)  # ... and lets go this far short of it: the turn runs out by about 30 deg (3 s)


@dataclasses.dataclass(frozen=True)
class RiderTraits:
    """One model rider, drawn from a seed (`draw`)."""

    skill: float  # 0 a first ride .. 1 practised: how much of the lean it uses, how firmly it steers
    speed_mps: float  # the speed it rides the course at
    reaction_s: float  # input delay
    lean_rate_rps: float  # its lean's rate limit
    lookahead_s: float  # it looks this far ahead along the line (times its speed, at least 2 m)
    full_input_radius_m: float  # the radius it believes full steer and lean give (what it learned)
    lean_style: str = "paper"  # "paper": toward the outside of the turn; "bicycle": into it; "none": upright
    pivots: bool = False  # it turns round standing where the line is tighter than it rides (see the module)

    @staticmethod
    def draw(seed: int, course: Course, skill=(0.3, 1.0), speed_scale=(0.8, 1.1), lean_style: str = "paper",
             pivots: bool = False) -> "RiderTraits":
        if lean_style not in LEAN_STYLES:
            raise ValueError(f"lean_style must be one of {LEAN_STYLES}, got {lean_style!r}")
        rng = np.random.default_rng(seed)
        s = float(rng.uniform(*skill))
        return RiderTraits(
            lean_style=lean_style,
            pivots=bool(pivots),
            skill=s,
            speed_mps=float(course.speed_mps * rng.uniform(*speed_scale)),
            reaction_s=float(rng.uniform(0.2, 0.3)),
            lean_rate_rps=float(rng.uniform(0.8, 1.2)),
            lookahead_s=float(rng.uniform(2.0, 3.5)),
            full_input_radius_m=float(rng.uniform(3.5, 6.0)),
        )


class CourseRider:
    """Call with the state each 10 ms tick; it sets the twin's rider inputs (`Twin.set_rider`)."""

    def __init__(self, twin, course: Course, traits: RiderTraits, dt_s: float = 0.01) -> None:
        self.twin, self.course, self.traits, self.dt_s = twin, course, traits, dt_s
        self.line = CourseLine(course.line)
        self.progress_m = 0.0
        delay = max(1, int(round(traits.reaction_s / dt_s)))
        self._pending: collections.deque = collections.deque([(0.0, 0.0, 0.0)] * delay, maxlen=delay)
        self.lean_rad = 0.0
        self.lean_travel_rad = 0.0
        self.steer_travel = 0.0
        self._steer = 0.0
        self.pivoting = False  # stopping for, or in, a standing turn (RiderTraits.pivots)
        self.pivots_made = 0

    def decide(self, x_m: float, y_m: float, yaw_rad: float, v_mps: float, start_wait: str | None = None) -> tuple[float, float, float]:
        """(turn in [-1, 1], +left; throttle; lean target) this instant, before the delay. A start
        that waits (the state's `start_wait`: the robot spins or leans) gets the hands and body
        straight, as the dashboard's note tells a person to."""
        tr, c = self.traits, self.course
        self.progress_m = self.line.project(x_m, y_m, self.progress_m)
        lookahead = max(2.0, tr.lookahead_s * max(v_mps, 0.3))
        target = self.line.point_at(self.progress_m + lookahead)
        alpha = math.atan2(target[1] - y_m, target[0] - x_m) - yaw_rad
        alpha = math.atan2(math.sin(alpha), math.cos(alpha))
        kappa = 2.0 * math.sin(alpha) / lookahead
        if tr.pivots:
            if not self.pivoting and abs(alpha) > PIVOT_FROM_RAD:
                self.pivoting, self.pivots_made = True, self.pivots_made + 1
            elif self.pivoting and abs(alpha) < PIVOT_UNTIL_RAD:
                self.pivoting = False
        if self.pivoting:  # brake to a stop, then full steer toward the line, upright, until facing it
            throttle = 0.0 if v_mps < 0.05 else -1.0
            turn = math.copysign(1.0, alpha) if v_mps < 0.05 else 0.0
            return turn, throttle, 0.0
        turn = max(-1.0, min(1.0, kappa * tr.full_input_radius_m * (0.6 + 0.4 * tr.skill)))
        turn *= min(1.0, max(v_mps, 0.0) / STEER_SPEED_MPS)
        if start_wait:
            turn = 0.0
        v_want = tr.speed_mps
        if c.stop_box is not None:
            box = c.stop_box
            to_go = 0.5 * (box.x_min_m + box.x_max_m) - x_m
            v_want = 0.0 if to_go <= 0.0 else min(v_want, math.sqrt(2.0 * BRAKE_DECEL_MPS2 * to_go))
        if self.progress_m >= self.line.length_m - 0.5:
            v_want = 0.0
        err = v_want - v_mps
        throttle = max(-1.0, min(1.0, (0.08 if v_want > 0 else 0.0) + 1.2 * err))
        if v_want == 0.0 and v_mps < 0.05:
            throttle = 0.0
        # The paper's lean: to turn left (+), lean right (-), at speed; a newcomer uses less of it.
        lean = LEAN_SIGN[tr.lean_style] * turn * LEAN_FULL_RAD * (0.4 + 0.6 * tr.skill) if v_mps > LEAN_SPEED_MPS and not start_wait else 0.0
        return turn, throttle, lean

    def __call__(self, state: dict) -> None:
        x, y = state["base"]["pos_m"][0], state["base"]["pos_m"][1]
        self._pending.append(self.decide(x, y, state["yaw_rad"], state["v_ox_mps"], state.get("start_wait")))
        turn, throttle, lean_target = self._pending[0]
        step = self.traits.lean_rate_rps * self.dt_s
        new_lean = self.lean_rad + max(-step, min(step, lean_target - self.lean_rad))
        self.lean_travel_rad += float(abs(new_lean - self.lean_rad))
        self.steer_travel += float(abs(turn - self._steer))
        self.lean_rad, self._steer = new_lean, turn
        self.twin.set_rider(lean_rad=self.lean_rad, throttle=throttle, steer=turn)
