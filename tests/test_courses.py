"""Courses as data, their scoring from the truth, and the model rider (twin/courses/)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from twin.courses import COURSE_DIR, COURSES, CourseError, CourseLine, from_dict, load
from twin.courses.rider import CourseRider, RiderTraits
from twin.courses.score import LapScorer, footprint_m
from twin.model.loader import load_model

pytestmark = pytest.mark.sim

FOOT = footprint_m(load_model(rider=True))


def ride_kinematic(course, points, v_mps: float = 1.0, dt_s: float = 0.1, stop_for_s: float = 0.0):
    """Drive the scorer along a polyline at a steady speed, heading along it (no physics)."""
    scorer = LapScorer(course, FOOT)
    line = CourseLine(points)
    t, s, events = 0.0, 0.0, []
    while s < line.length_m and not scorer.over:
        p, q = line.point_at(s), line.point_at(s + 0.05)
        events += scorer.update(t, p[0], p[1], math.atan2(q[1] - p[1], q[0] - p[0]), v_mps)
        s += v_mps * dt_s
        t += dt_s
    end = line.point_at(line.length_m)
    while stop_for_s > 0 and not scorer.over:
        events += scorer.update(t, end[0], end[1], 0.0, 0.0)
        t += dt_s
        stop_for_s -= dt_s
    return scorer, events


def test_the_four_courses_load_with_their_stated_geometry():
    assert set(COURSES) == {"slalom", "figure_eight", "u_turn", "stop_box"}
    slalom = load("slalom")
    xs = [c.x_m for c in slalom.cones]
    assert len(xs) == 6 and np.allclose(np.diff(xs), 6.0)
    eight = load("figure_eight")
    assert math.dist((eight.cones[0].x_m, eight.cones[0].y_m), (eight.cones[1].x_m, eight.cones[1].y_m)) == pytest.approx(10.0)
    street = load("u_turn").bounds
    assert street.y_max_m - street.y_min_m == pytest.approx(7.0)
    box = load("stop_box")
    assert box.stop_box.x_max_m - box.stop_box.x_min_m == pytest.approx(2.0) and box.speed_mps == pytest.approx(1.5)


def test_the_footprint_is_the_robots_outline():
    """2.5 m long (the paper) and as wide as the outriggers."""
    assert 2.4 <= FOOT.x_max_m - FOOT.x_min_m <= 2.8
    assert 1.1 <= FOOT.y_max_m - FOOT.y_min_m <= 1.3


@pytest.mark.parametrize("change, message", [
    ({"speed_mps": float("nan")}, "speed_mps"),
    ({"cones": [{"x_m": 1.0, "y_m": "left", "r_m": 0.1}]}, "cones[0].y_m"),
    ({"finish": None, "stop_box": None}, "finish line or a stop box"),
    ({"gates": [{"a": [0, 0], "b": [0, 0.01]}]}, "0.1 m long"),
    ({"line": [[0, 0]]}, "two points"),
])
def test_a_bad_course_file_is_refused_with_the_reason(change, message):
    doc = json.loads((COURSE_DIR / "slalom.json").read_text())
    doc.update(change)
    with pytest.raises(CourseError, match=message.replace("[", r"\[").replace("]", r"\]")):
        from_dict(doc)


def test_the_racing_line_passes_every_slalom_gate_without_a_cone():
    course = load("slalom")
    scorer, events = ride_kinematic(course, course.line)
    r = scorer.result()
    assert r["completed"] and r["gates_passed"] == 6 and r["cones_touched"] == 0
    assert [e["gate"] for e in events if e["type"] == "course_gate"] == list(range(6))


def test_straight_through_the_slalom_touches_every_cone_and_misses_half_the_gates():
    course = load("slalom")
    scorer, _ = ride_kinematic(course, [(0.0, 0.0), (50.0, 0.0)])
    r = scorer.result()
    assert r["finished"] and not r["completed"]
    assert r["cones_touched"] == 6 and r["gates_missed"] == 6  # every gate is off the centre line


def test_the_figure_eights_crossing_ridden_first_is_not_its_second_gate():
    course = load("figure_eight")
    scorer, events = ride_kinematic(course, course.line)
    assert [e["gate"] for e in events if e["type"] == "course_gate"] == [0, 1, 2]
    assert scorer.result()["completed"]


def test_off_the_street_is_timed():
    course = load("u_turn")
    scorer, _ = ride_kinematic(course, [(0.0, 0.0), (14.0, 0.0), (14.0, 6.5), (0.0, 6.5), (-2.0, 6.5)])
    r = scorer.result()
    assert r["gates_missed"] == 0 and r["off_course_s"] > 10.0  # the way back ran beyond the kerb
    inside, _ = ride_kinematic(course, [(0.0, 0.0), (16.0, 0.0), (16.0, 3.5), (0.0, 3.5), (-2.0, 3.5)])
    assert inside.result()["off_course_s"] < 3.0  # only the corners of the sharp turn


def test_the_stop_box_lap_ends_standing_still_in_it_and_not_short_of_it():
    course = load("stop_box")
    scorer, events = ride_kinematic(course, [(0.0, 0.0), (22.0, 0.0)], stop_for_s=2.0)
    assert scorer.result()["completed"] and scorer.result()["stopped_in_box"]
    short, _ = ride_kinematic(course, [(0.0, 0.0), (18.0, 0.0)], stop_for_s=2.0)
    assert short.result()["finished"] and not short.result()["completed"]


def test_the_model_rider_is_seeded():
    course = load("slalom")
    assert RiderTraits.draw(7, course) == RiderTraits.draw(7, course)
    assert RiderTraits.draw(7, course) != RiderTraits.draw(8, course)
    t = RiderTraits.draw(7, course)
    assert 0.2 <= t.reaction_s <= 0.3 and 0.8 <= t.lean_rate_rps <= 1.2


class _Inputs:
    def __init__(self):
        self.calls = []

    def set_rider(self, **kw):
        self.calls.append(kw)


def test_the_model_rider_leans_against_the_turn_at_speed_and_sits_up_at_a_walk():
    course = load("slalom")
    rider = CourseRider(_Inputs(), course, RiderTraits.draw(0, course))
    turn, _, lean = rider.decide(6.0, -1.0, 0.0, 1.0)  # the line's next point is to the left
    assert turn > 0.0 and lean < 0.0  # the paper's lean: to the right for a left turn
    rider = CourseRider(_Inputs(), course, RiderTraits.draw(0, course))
    turn, _, lean = rider.decide(6.0, -1.0, 0.0, 0.2)
    assert turn > 0.0 and lean == 0.0


def test_the_model_riders_hands_follow_after_its_reaction_delay_and_its_lean_rate():
    course = load("slalom")
    inputs = _Inputs()
    traits = RiderTraits.draw(0, course)
    rider = CourseRider(inputs, course, traits)
    state = {"base": {"pos_m": [6.0, -1.0, 0.9]}, "yaw_rad": 0.0, "v_ox_mps": 1.0}
    for _ in range(60):
        rider(state)
    delay = int(round(traits.reaction_s / 0.01))
    steers = [c["steer"] for c in inputs.calls]
    assert all(s == 0.0 for s in steers[:delay - 1]) and steers[delay] > 0.0
    leans = np.array([c["lean_rad"] for c in inputs.calls])
    assert np.max(np.abs(np.diff(leans))) <= traits.lean_rate_rps * 0.01 + 1e-12


def test_a_model_rider_stops_in_the_box_on_the_protected_controller():
    from twin.courses.lap import ride_lap

    lap = ride_lap("stop_box", controller="protected", rider_seed=3)
    assert lap["completed"] and lap["stopped_in_box"], lap
    assert lap["outrigger_contacts"] == 0 and not lap["fallen"]


def test_twin_scenario_course_prints_the_laps_figures():
    out = subprocess.run([sys.executable, "-m", "twin.scenarios.cli", "course", "stop_box", "--rider-seed", "3"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lap = json.loads(out.stdout.strip().splitlines()[-1])
    for field in ("lap_time_s", "gates_missed", "cones_touched", "cross_track_rms_m", "outrigger_contacts", "peak_roll_rad"):
        assert field in lap
    assert lap["controller"] == "protected" and lap["completed"]
    bad = subprocess.run([sys.executable, "-m", "twin.scenarios.cli", "course", "nowhere"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "unknown course" in bad.stderr


def test_the_campaigns_course_profile_rides_seeded_riders_and_writes_their_figures(tmp_path):
    out = tmp_path / "laps"
    run = subprocess.run([sys.executable, "-m", "twin.campaign.cli", "course", "--courses", "stop_box", "--riders", "2",
                          "--controllers", "protected", "--workers", "1", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    laps = [json.loads(line) for line in (out / "laps.jsonl").read_text().splitlines()]
    assert [lap["rider_seed"] for lap in laps] == [0, 1] and all(lap["course"] == "stop_box" for lap in laps)
    assert laps[0]["traits"] != laps[1]["traits"]  # two riders, not one twice
    figures = json.loads((out / "model_riders.json").read_text())
    assert figures["stop_box"]["protected"]["riders"] == 2
    assert (out / "paths.png").stat().st_size > 10_000 and "| stop_box | protected | 2 |" in run.stdout
    bad = subprocess.run([sys.executable, "-m", "twin.campaign.cli", "course", "--courses", "moon", "--out", str(tmp_path / "x")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "unknown course moon" in bad.stderr


def test_the_same_rider_can_lean_the_bicycles_way_or_not_at_all_for_comparison():
    course = load("slalom")
    leans = {}
    for style in ("paper", "bicycle", "none"):
        rider = CourseRider(_Inputs(), course, RiderTraits.draw(0, course, lean_style=style))
        turn, _, leans[style] = rider.decide(6.0, -1.0, 0.0, 1.0)
        assert turn > 0.0
    assert leans["paper"] < 0.0 < leans["bicycle"] and leans["none"] == 0.0
    assert leans["paper"] == -leans["bicycle"]
    with pytest.raises(ValueError, match="lean_style"):
        RiderTraits.draw(0, course, lean_style="sideways")


def test_a_pivoting_model_rider_turns_round_standing_in_the_street_on_the_protected_controller():
    """The street is tighter than the protected controller rides round (docs/OPERABILITY.md); a
    rider who stops and turns standing (the standing turn) gets round it within the kerbs."""
    from twin.courses.lap import ride_lap

    lap = ride_lap("u_turn", "protected", rider_seed=1, seed=1, pivots=True)
    assert lap["completed"] and lap["off_course_s"] == 0.0 and lap["pivots_made"] >= 1, lap
    assert lap["outrigger_contacts"] == 0 and not lap["fallen"]
    riding_round = ride_lap("u_turn", "protected", rider_seed=1, seed=1)
    assert not riding_round["completed"] and riding_round["off_course_s"] > 0.0 and riding_round["pivots_made"] == 0
