"""Courses as data: cones, gates in order, a start and a finish (twin/courses/*.json).

Every course starts at the origin facing +x (where the twin resets), in the world frame of the
scene, metres. A file holds:

- `cones`: [{x_m, y_m, r_m}]: touching one (the robot's footprint within its radius) counts;
- `gates`: [{name, a, b}]: line segments the robot's centre must cross, in this order;
- `finish`: {a, b}: the finish line, crossed after the gates (or null: the lap ends otherwise);
- `bounds`: {x_min_m, x_max_m, y_min_m, y_max_m} or null: the footprint outside is time off course;
- `stop_box`: {x_min_m, ...} or null: the lap ends when the robot stands still with its centre in it;
- `speed_mps`: the speed a rider would choose; `time_limit_s`: the lap is abandoned past it;
- `line`: the racing line a model rider looks ahead along (twin/courses/rider.py); not scored.

`load(name)` checks a file and says what is wrong with it (a bad file changes nothing).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

COURSE_DIR = Path(__file__).parent
COURSES = ("slalom", "figure_eight", "u_turn", "stop_box")


class CourseError(ValueError):
    """A course file that cannot be used, with the reason."""


@dataclasses.dataclass(frozen=True)
class Cone:
    x_m: float
    y_m: float
    r_m: float


@dataclasses.dataclass(frozen=True)
class Segment:
    a: tuple[float, float]
    b: tuple[float, float]
    name: str = ""


@dataclasses.dataclass(frozen=True)
class Box:
    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float

    def contains(self, x: float, y: float) -> bool:
        return self.x_min_m <= x <= self.x_max_m and self.y_min_m <= y <= self.y_max_m


@dataclasses.dataclass(frozen=True)
class Course:
    name: str
    title: str
    description: str
    cones: tuple[Cone, ...]
    gates: tuple[Segment, ...]
    finish: Segment | None
    bounds: Box | None
    stop_box: Box | None
    speed_mps: float
    time_limit_s: float
    line: tuple[tuple[float, float], ...]

    def to_dict(self) -> dict:
        """The course as served to the dashboard and the 3D view (the file's fields)."""
        return {
            "name": self.name, "title": self.title, "description": self.description,
            "cones": [dataclasses.asdict(c) for c in self.cones],
            "gates": [{"name": g.name, "a": list(g.a), "b": list(g.b)} for g in self.gates],
            "finish": None if self.finish is None else {"a": list(self.finish.a), "b": list(self.finish.b)},
            "bounds": None if self.bounds is None else dataclasses.asdict(self.bounds),
            "stop_box": None if self.stop_box is None else dataclasses.asdict(self.stop_box),
            "speed_mps": self.speed_mps, "time_limit_s": self.time_limit_s,
            "line": [list(p) for p in self.line],
        }


def _number(where: str, value, lo: float = -1e4, hi: float = 1e4) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or not lo <= value <= hi:
        raise CourseError(f"{where}: a finite number in [{lo:g}, {hi:g}] is needed, got {value!r}")
    return float(value)


def _point(where: str, value) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise CourseError(f"{where}: a point [x, y] is needed, got {value!r}")
    return (_number(f"{where}[0]", value[0]), _number(f"{where}[1]", value[1]))


def _segment(where: str, value, name: str = "") -> Segment:
    if not isinstance(value, dict):
        raise CourseError(f"{where}: an object {{a, b}} is needed")
    seg = Segment(_point(f"{where}.a", value.get("a")), _point(f"{where}.b", value.get("b")), str(value.get("name", name)))
    if math.dist(seg.a, seg.b) < 0.1:
        raise CourseError(f"{where}: a line at least 0.1 m long is needed")
    return seg


def _box(where: str, value) -> Box | None:
    if value is None:
        return None
    if not isinstance(value, dict):
        raise CourseError(f"{where}: an object or null is needed")
    box = Box(*(_number(f"{where}.{k}", value.get(k)) for k in ("x_min_m", "x_max_m", "y_min_m", "y_max_m")))
    if box.x_min_m >= box.x_max_m or box.y_min_m >= box.y_max_m:
        raise CourseError(f"{where}: min must be below max")
    return box


def from_dict(d: dict) -> Course:
    """A course from its file's fields, checked."""
    if not isinstance(d, dict):
        raise CourseError("a course is a JSON object")
    name = d.get("name")
    if not isinstance(name, str) or not name.replace("_", "").isalnum():
        raise CourseError(f"name: letters, digits and _ are needed, got {name!r}")
    cones = d.get("cones", [])
    gates = d.get("gates", [])
    line = d.get("line", [])
    if not isinstance(cones, list) or not isinstance(gates, list) or not isinstance(line, list):
        raise CourseError("cones, gates and line are lists")
    course = Course(
        name=name,
        title=str(d.get("title", name)),
        description=str(d.get("description", "")),
        cones=tuple(Cone(_number(f"cones[{i}].x_m", c.get("x_m")), _number(f"cones[{i}].y_m", c.get("y_m")),
                         _number(f"cones[{i}].r_m", c.get("r_m"), 0.01, 2.0)) if isinstance(c, dict)
                    else _bad(f"cones[{i}]: an object is needed") for i, c in enumerate(cones)),
        gates=tuple(_segment(f"gates[{i}]", g) for i, g in enumerate(gates)),
        finish=None if d.get("finish") is None else _segment("finish", d["finish"], "finish"),
        bounds=_box("bounds", d.get("bounds")),
        stop_box=_box("stop_box", d.get("stop_box")),
        speed_mps=_number("speed_mps", d.get("speed_mps"), 0.1, 3.0),
        time_limit_s=_number("time_limit_s", d.get("time_limit_s"), 5.0, 3600.0),
        line=tuple(_point(f"line[{i}]", p) for i, p in enumerate(line)),
    )
    if course.finish is None and course.stop_box is None:
        raise CourseError("a course needs a finish line or a stop box")
    if len(course.line) < 2:
        raise CourseError("line: at least two points are needed")
    return course


def _bad(message: str):
    raise CourseError(message)


def load(name: str) -> Course:
    """One of COURSES (or a path to a course file)."""
    path = COURSE_DIR / f"{name}.json" if name in COURSES else Path(name)
    if name not in COURSES and path.suffix != ".json":
        raise CourseError(f"unknown course {name!r}: one of {', '.join(COURSES)}, or a .json file")
    try:
        doc = json.loads(path.read_text())
    except OSError as e:
        raise CourseError(f"{path}: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise CourseError(f"{path}: not JSON ({e})") from None
    return from_dict(doc)


def crosses(p0: tuple, p1: tuple, seg: Segment) -> bool:
    """Whether the move p0 -> p1 crosses the segment (either way)."""
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2 = orient(seg.a, seg.b, p0), orient(seg.a, seg.b, p1)
    d3, d4 = orient(p0, p1, seg.a), orient(p0, p1, seg.b)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


class CourseLine:
    """The course's racing line as a polyline with arc length: where along it a point is, and the
    point at an arc length. The model rider looks ahead along it; the scorer uses it to tell a
    skipped gate (behind the robot along the line) from one still ahead."""

    def __init__(self, points) -> None:
        self.points = np.asarray(points, dtype=float)
        self.seg_len = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.arc = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.length_m = float(self.arc[-1])

    def project(self, x_m: float, y_m: float, near_s: float, behind_m: float = 1.0, ahead_m: float = 8.0) -> float:
        """The arc length of the line's nearest point within [near_s - behind_m, near_s + ahead_m],
        never less than near_s (progress along a line that crosses itself stays on its branch)."""
        p = np.array([x_m, y_m])
        best, best_s = math.inf, near_s
        for i, n in enumerate(self.seg_len):
            if self.arc[i + 1] < near_s - behind_m or self.arc[i] > near_s + ahead_m:
                continue
            a, d = self.points[i], self.points[i + 1] - self.points[i]
            u = 0.0 if n == 0 else min(1.0, max(0.0, float(np.dot(p - a, d) / (n * n))))
            dist = float(np.linalg.norm(a + u * d - p))
            if dist < best:
                best, best_s = dist, float(self.arc[i] + u * n)
        return max(near_s, best_s)

    def point_at(self, s: float):
        s = min(max(s, 0.0), self.length_m)
        i = min(int(np.searchsorted(self.arc, s, side="right")) - 1, len(self.seg_len) - 1)
        n = self.seg_len[i]
        return self.points[i] + (0.0 if n == 0 else (s - self.arc[i]) / n) * (self.points[i + 1] - self.points[i])

    def crossing_s(self, seg: Segment, after_s: float = 0.0) -> float:
        """The arc length where the line first crosses seg after after_s (inf if it never does)."""
        for i, n in enumerate(self.seg_len):
            a, b = tuple(self.points[i]), tuple(self.points[i + 1])
            if self.arc[i + 1] <= after_s or not crosses(a, b, seg):
                continue
            # where along this piece: the intersection's parameter
            (x1, y1), (x2, y2), (x3, y3), (x4, y4) = a, b, seg.a, seg.b
            den = (x1 - x2) * (y3 - y4) - (y1 - y2) * (x3 - x4)
            u = ((x1 - x3) * (y3 - y4) - (y1 - y3) * (x3 - x4)) / den if den else 0.0
            return float(self.arc[i] + u * n)
        return math.inf
