"""One model rider's lap of a course in the twin: the figures of `twin-scenario course` and
of the campaign's course profile (docs/OPERABILITY.md)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from twin.courses import Course, load
from twin.courses.rider import CourseRider, RiderTraits
from twin.courses.score import LapScorer, footprint_m

TICK_S = 0.01


def cross_track_m(line: np.ndarray, x: float, y: float) -> float:
    """Distance from (x, y) to the polyline."""
    a, b = line[:-1], line[1:]
    d = b - a
    n2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-12)
    u = np.clip(np.einsum("ij,ij->i", np.array([x, y]) - a, d) / n2, 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + u[:, None] * d - np.array([x, y]), axis=1)))


def ride_lap(course: Course | str, controller: str = "protected", rider_seed: int = 0, seed: int = 0,
             law: str = "paper", traits: RiderTraits | None = None, twin=None, lean_style: str = "paper",
             pivots: bool = False) -> dict:
    """A lap from the start until it finishes, stops in the box, or runs out of time."""
    from control.config import ControlConfig
    from twin.twin import Twin

    course = load(course) if isinstance(course, str) else course
    tw = twin if twin is not None else Twin(
        rider=True, seed=seed, control=dataclasses.replace(ControlConfig(), controller=controller, locomotion_law=law))
    traits = traits or RiderTraits.draw(rider_seed, course, lean_style=lean_style, pivots=pivots)
    rider = CourseRider(tw, course, traits)
    scorer = LapScorer(course, footprint_m(tw.model), t0_s=tw.time_s)
    line = np.asarray(course.line, dtype=float)
    state = tw.state()
    xt2, n, peak_roll = 0.0, 0, 0.0
    contacts0 = tw.outrigger_events
    events = []
    while not scorer.over and not state["fallen"]:
        rider(state)
        state = tw.step(TICK_S)
        x, y = state["base"]["pos_m"][0], state["base"]["pos_m"][1]
        events += scorer.update(state["t"], x, y, state["yaw_rad"], state["v_ox_mps"])
        xt2 += cross_track_m(line, x, y) ** 2
        n += 1
        peak_roll = max(peak_roll, abs(state["roll_rad"]))
    out = scorer.result()
    out.update({
        "controller": controller, "law": law, "rider_seed": rider_seed, "seed": seed, "lean_style": traits.lean_style,
        "traits": {k: (round(v, 3) if isinstance(v, float) else v) for k, v in dataclasses.asdict(traits).items()},
        "cross_track_rms_m": round(math.sqrt(xt2 / max(n, 1)), 3),
        "outrigger_contacts": int(tw.outrigger_events - contacts0),
        "peak_roll_rad": round(peak_roll, 4),
        "fallen": bool(state["fallen"]),
        "lean_travel_rad": round(rider.lean_travel_rad, 3),
        "steer_travel": round(rider.steer_travel, 3),
        "pivots": traits.pivots,
        "pivots_made": rider.pivots_made,
        "path": [[round(px, 2), round(py, 2)] for px, py in scorer.path],
        "events": events,
    })
    return out
