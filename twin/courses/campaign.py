"""Many model riders on the courses: the campaign's course profile (`twin-campaign course`).

Each lap is one seeded model rider (twin/courses/rider.py: skill, speed, reaction delay and
lookahead drawn from the seed) on one course with one controller, ridden in the twin until it
finishes or runs out of time (twin/courses/lap.py), on a process pool over all cores. The figures:
completion (a clean lap: every gate, on the street, in the box), lap time, cones, outrigger
contacts, and the input a person spends (lean and steer travel). docs/OPERABILITY.md is made
from them.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from pathlib import Path

import numpy as np

from twin.campaign.runner import wilson_interval
from twin.courses import COURSES

COURSE_NAMES = COURSES


def run_laps(courses, controllers, riders: int, workers: int | None = None, first_seed: int = 0,
             lean_styles=("paper",), pivots: bool = False) -> list[dict]:
    """Every (course, controller[/law], lean style, rider seed) lap; controllers like "protected" or
    "protected/front_rear"; lean styles of twin/courses/rider.py (the paper's lean by default);
    pivots: the riders turn round standing where the line is too tight (RiderTraits.pivots)."""
    jobs = []
    for ctl in controllers:
        controller, _, law = ctl.partition("/")
        for style in lean_styles:
            for course in courses:
                jobs += [(course, controller, law or "paper", k, style, pivots) for k in range(first_seed, first_seed + riders)]
    with mp.get_context("spawn").Pool(workers or os.cpu_count() or 1) as pool:
        laps = list(pool.imap_unordered(_lap, jobs, chunksize=1))
    laps.sort(key=lambda lap: (lap["course"], lap["controller"], lap["law"], lap.get("lean_style", "paper"), lap["rider_seed"]))
    return laps


def variant(lap: dict) -> str:
    """The controller (with its law if not the paper's) and the rider's lean style if not the paper's."""
    key = lap["controller"] + ("/" + lap["law"] if lap["law"] != "paper" else "")
    style = lap.get("lean_style", "paper")
    key = key if style == "paper" else f"{key}, {style} lean"
    return key + (", pivoting" if lap.get("pivots") else "")


def _lap(job):
    """One lap on a worker: (course, controller, law, rider seed) -> its figures (events dropped)."""
    from twin.courses.lap import ride_lap

    course, controller, law, rider_seed, style, pivots = job
    lap = ride_lap(course, controller=controller, law=law, rider_seed=rider_seed, seed=rider_seed, lean_style=style, pivots=pivots)
    lap.pop("events")
    return lap


def table(laps: list[dict]) -> str:
    """The markdown table of docs/OPERABILITY.md."""
    rows = ["| course | controller | riders | completed (95 % CI) | lap time median [p10–p90] s | gates missed / lap | cones touched / lap | off course s / lap | outrigger contacts (laps) | fallen | lean travel rad | steer travel |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for course in COURSE_NAMES:
        for ctl in sorted({variant(lap) for lap in laps}):
            sel = [lap for lap in laps if lap["course"] == course and variant(lap) == ctl]
            if not sel:
                continue
            n = len(sel)
            done = sum(lap["completed"] for lap in sel)
            lo, hi = wilson_interval(done, n)
            times = np.array([lap["lap_time_s"] for lap in sel if lap["completed"]])
            t = f"{np.median(times):.1f} [{np.percentile(times, 10):.1f}–{np.percentile(times, 90):.1f}]" if len(times) else "–"
            rows.append(
                f"| {course} | {ctl} | {n} | {done} ({100 * done / n:.0f} %; {100 * lo:.0f}–{100 * hi:.0f} %) | {t} "
                f"| {np.mean([lap['gates_missed'] for lap in sel]):.2f} | {np.mean([lap['cones_touched'] for lap in sel]):.2f} "
                f"| {np.mean([lap['off_course_s'] for lap in sel]):.1f} "
                f"| {sum(lap['outrigger_contacts'] > 0 for lap in sel)} | {sum(lap['fallen'] for lap in sel)} "
                f"| {np.median([lap['lean_travel_rad'] for lap in sel]):.2f} | {np.median([lap['steer_travel'] for lap in sel]):.1f} |")
    return "\n".join(rows)


def model_riders(laps: list[dict]) -> dict:
    """Per course and controller: riders, laps completed, and the completed laps' median and p10-p90 time
    (twin/courses/model_riders.json: what the dashboard compares a lap with)."""
    out: dict = {}
    for lap in laps:
        if lap.get("lean_style", "paper") != "paper":
            continue  # the dashboard compares a lap with riders who lean the paper's way
        key = variant(lap)
        out.setdefault(lap["course"], {}).setdefault(key, []).append(lap)
    figures = {}
    for course, by_ctl in out.items():
        figures[course] = {}
        for key, sel in by_ctl.items():
            times = [lap["lap_time_s"] for lap in sel if lap["completed"]]
            figures[course][key] = {
                "riders": len(sel), "completed": len(times),
                "median_lap_s": round(float(np.median(times)), 1) if times else None,
                "p10_lap_s": round(float(np.percentile(times, 10)), 1) if times else None,
                "p90_lap_s": round(float(np.percentile(times, 90)), 1) if times else None,
            }
    return figures


def figure(laps: list[dict], out: Path) -> None:
    """The paths driven over each course (a row per course ridden), a column per variant (controller,
    law, lean style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from twin.courses import load

    variants = sorted({variant(lap) for lap in laps})
    courses = [c for c in COURSE_NAMES if any(lap["course"] == c for lap in laps)]
    fig, axes = plt.subplots(len(courses), len(variants), figsize=(6.5 * len(variants), 3.6 * len(courses)), squeeze=False)
    for i, name in enumerate(courses):
        course = load(name)
        for j, ctl in enumerate(variants):
            ax = axes[i][j]
            for lap in laps:
                if lap["course"] == name and variant(lap) == ctl:
                    p = np.array(lap["path"])
                    if len(p):
                        ax.plot(p[:, 0], p[:, 1], lw=0.7, alpha=0.45, color="tab:green" if lap["completed"] else "tab:red")
            line = np.array(course.line)
            ax.plot(line[:, 0], line[:, 1], "k--", lw=0.8, label="racing line")
            for g in course.gates:
                ax.plot([g.a[0], g.b[0]], [g.a[1], g.b[1]], color="tab:blue", lw=1.5)
            if course.finish is not None:
                ax.plot([course.finish.a[0], course.finish.b[0]], [course.finish.a[1], course.finish.b[1]], color="k", lw=2.5)
            for c in course.cones:
                ax.add_patch(plt.Circle((c.x_m, c.y_m), max(c.r_m, 0.25), color="tab:orange"))
            for box, style in ((course.bounds, "-"), (course.stop_box, "-")):
                if box is not None:
                    ax.plot([box.x_min_m, box.x_max_m, box.x_max_m, box.x_min_m, box.x_min_m],
                            [box.y_min_m, box.y_min_m, box.y_max_m, box.y_max_m, box.y_min_m], "k" + style, lw=1.0)
            ax.set_aspect("equal")
            ax.set_title(f"{course.title}, {ctl}: green completed, red not", fontsize=10)
            ax.set_xlabel("x m")
            ax.set_ylabel("y m")
    fig.tight_layout()
    fig.savefig(out, dpi=90)


