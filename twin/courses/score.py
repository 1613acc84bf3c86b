"""Scoring a lap from the truth: gates in order, cones touched, time off course, lap time.

The same scorer runs headless (twin-scenario course, the campaign's course profile) and in the
service (published on `koraidon/course`). It sees the truth of the plant, not the controller's
estimate: it is the referee, not part of the robot.

The robot is its footprint: the rectangle, in the torso's frame, that holds every geom of the
robot at its reset pose (`footprint_m`, from the model: outriggers, tail, head and wheels). A
cone is touched when it comes within its radius of that rectangle; the footprint is off course
when a corner leaves the course's bounds. A gate is passed when the torso's centre crosses it.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from twin.courses import Course, CourseLine, crosses

STOPPED_MPS = 0.05  # the stop box: standing still below this speed ...
STOPPED_FOR_S = 1.0  # ... for this long ends the lap


@dataclasses.dataclass(frozen=True)
class Footprint:
    """The robot's outline in the torso frame (x forward, y left), metres."""

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float

    def corners(self, x: float, y: float, yaw: float) -> np.ndarray:
        c, s = math.cos(yaw), math.sin(yaw)
        local = np.array([[self.x_min_m, self.y_min_m], [self.x_max_m, self.y_min_m],
                          [self.x_max_m, self.y_max_m], [self.x_min_m, self.y_max_m]])
        return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])

    def distance_m(self, x: float, y: float, yaw: float, px: float, py: float) -> float:
        """From a point to the footprint (0 inside)."""
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = px - x, py - y
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        ex = max(self.x_min_m - lx, 0.0, lx - self.x_max_m)
        ey = max(self.y_min_m - ly, 0.0, ly - self.y_max_m)
        return math.hypot(ex, ey)


def footprint_m(model: mujoco.MjModel) -> Footprint:
    """The rectangle holding every robot geom (not the world's) at the model's reset pose, in the torso frame."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    torso = model.body("torso").id
    r_wt, p_wt = data.xmat[torso].reshape(3, 3), data.xpos[torso]
    pts = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0:
            continue
        center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        r_wg, p_wg = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
        for sx in (-1, 1):
            for sy in (-1, 1):
                for sz in (-1, 1):
                    corner_w = p_wg + r_wg @ (center + half * np.array([sx, sy, sz]))
                    pts.append(r_wt.T @ (corner_w - p_wt))
    pts = np.array(pts)
    return Footprint(float(pts[:, 0].min()), float(pts[:, 0].max()), float(pts[:, 1].min()), float(pts[:, 1].max()))


class LapScorer:
    """One lap of a course. `update` with the truth each tick; it returns the lap's new events."""

    def __init__(self, course: Course, footprint: Footprint, t0_s: float = 0.0) -> None:
        self.course, self.footprint = course, footprint
        self.t0_s = t0_s
        self.t_s = t0_s
        self.next_gate = 0
        self.line = CourseLine(course.line)
        self.progress_m = 0.0
        # Where along the racing line each gate lies: a later gate crossed counts (the ones between
        # missed) only once the robot is past the next one along the line, not where the line
        # crosses a later gate early (the figure eight's crossing, ridden before its first loop).
        self.gate_s: list[float] = []
        after = 0.0
        for g in course.gates:
            after = self.line.crossing_s(g, after)
            self.gate_s.append(after)
        self.gates_passed: list[int] = []
        self.gates_missed: list[int] = []
        self.cones_touched: set[int] = set()
        self._touching: set[int] = set()
        self.off_course_s = 0.0
        self.finished = False
        self.abandoned = False
        self.lap_time_s: float | None = None
        self.stopped_in_box = False
        self._still_s = 0.0
        self._last: tuple[float, float] | None = None
        self.position = (0.0, 0.0)
        self.path: list[tuple[float, float]] = []

    @property
    def over(self) -> bool:
        return self.finished or self.abandoned

    def update(self, t_s: float, x_m: float, y_m: float, yaw_rad: float, v_mps: float) -> list[dict]:
        if self.over:
            return []
        c, events = self.course, []
        dt = max(0.0, t_s - self.t_s)
        self.t_s = t_s
        lap_t = t_s - self.t0_s
        here = (x_m, y_m)
        if not self.path or math.dist(self.path[-1], here) >= 0.1:
            self.path.append(here)
        self.progress_m = self.line.project(x_m, y_m, self.progress_m)
        if self._last is not None:
            for j in range(self.next_gate, len(c.gates)):
                skipping = j > self.next_gate
                if skipping and self.progress_m < self.gate_s[self.next_gate] - 1.0:
                    break
                if crosses(self._last, here, c.gates[j]):
                    self.gates_missed += list(range(self.next_gate, j))  # a later gate first: the ones between are missed
                    self.gates_passed.append(j)
                    self.next_gate = j + 1
                    events.append({"type": "course_gate", "gate": j, "name": c.gates[j].name, "lap_t": lap_t})
                    break
            if c.finish is not None and crosses(self._last, here, c.finish):
                self._finish(lap_t, events)
        self._last = here
        self.position = here
        for i, cone in enumerate(c.cones):
            touching = self.footprint.distance_m(x_m, y_m, yaw_rad, cone.x_m, cone.y_m) < cone.r_m
            if touching and i not in self._touching:
                events.append({"type": "course_cone", "cone": i, "lap_t": lap_t})
                self.cones_touched.add(i)
            (self._touching.add if touching else self._touching.discard)(i)
        if c.bounds is not None:
            inside = all(c.bounds.contains(px, py) for px, py in self.footprint.corners(x_m, y_m, yaw_rad))
            if not inside:
                self.off_course_s += dt
        if c.stop_box is not None and not self.over:
            still = abs(v_mps) < STOPPED_MPS and lap_t > 1.0
            self._still_s = self._still_s + dt if still else 0.0
            if self._still_s >= STOPPED_FOR_S:
                self.stopped_in_box = c.stop_box.contains(x_m, y_m)
                if self.stopped_in_box or self.next_gate == len(c.gates):
                    self._finish(lap_t, events)
        if not self.over and lap_t > c.time_limit_s:
            self.abandoned = True
            events.append({"type": "course_abandoned", "lap_t": lap_t})
        return events

    def _finish(self, lap_t: float, events: list) -> None:
        self.gates_missed += list(range(self.next_gate, len(self.course.gates)))
        self.next_gate = len(self.course.gates)
        self.finished = True
        self.lap_time_s = lap_t
        events.append({"type": "course_finish", "lap_t": lap_t, "gates_missed": len(self.gates_missed),
                       "cones_touched": len(self.cones_touched)})

    @property
    def completed(self) -> bool:
        """A clean lap: finished in time with every gate, never off the street, and in the box where
        there is one (a cone touched counts against the lap, not for its completion)."""
        return (self.finished and not self.gates_missed and self.off_course_s == 0.0
                and (self.course.stop_box is None or self.stopped_in_box))

    def result(self) -> dict:
        box = self.course.stop_box
        last = self.position
        return {
            "course": self.course.name,
            "lap_t_s": round(self.t_s - self.t0_s, 3),
            "finished": self.finished, "abandoned": self.abandoned, "completed": self.completed,
            "lap_time_s": None if self.lap_time_s is None else round(self.lap_time_s, 3),
            "gates_passed": len(self.gates_passed), "gates_total": len(self.course.gates),
            "gates_missed": len(self.gates_missed), "next_gate": self.next_gate,
            "cones_touched": len(self.cones_touched),
            "off_course_s": round(self.off_course_s, 3),
            "stopped_in_box": self.stopped_in_box if box is not None else None,
            "stop_error_m": None if box is None else round(math.dist(last, (0.5 * (box.x_min_m + box.x_max_m), 0.5 * (box.y_min_m + box.y_max_m))), 3),
        }
