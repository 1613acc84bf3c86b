"""Operability: model riders on the four courses, per controller (docs/OPERABILITY.md).

    .venv/bin/python docs/operability.py --riders 50 [--controllers protected,paper] [--workers 2]

Rides every (course, controller, rider seed) lap with twin.courses.lap.ride_lap on a process
pool, writes docs/operability_laps.jsonl (one lap per line, paths dropped), prints the markdown
table of docs/OPERABILITY.md and draws docs/operability_paths.png (the paths driven).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
COURSE_NAMES = ("slalom", "figure_eight", "u_turn", "stop_box")


def _lap(job):
    from twin.courses.lap import ride_lap

    course, controller, law, rider_seed = job
    lap = ride_lap(course, controller=controller, law=law, rider_seed=rider_seed, seed=rider_seed)
    lap.pop("events")
    return lap


def table(laps: list[dict]) -> str:
    rows = ["| course | controller | riders | completed (95 % CI) | lap time median [p10–p90] s | gates missed / lap | cones touched / lap | off course s / lap | outrigger contacts (laps) | fallen | lean travel rad | steer travel |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    from twin.campaign.runner import wilson_interval

    for course in COURSE_NAMES:
        for ctl in sorted({lap["controller"] + ("/" + lap["law"] if lap["law"] != "paper" else "") for lap in laps}):
            sel = [lap for lap in laps if lap["course"] == course
                   and lap["controller"] + ("/" + lap["law"] if lap["law"] != "paper" else "") == ctl]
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
    """Per course and controller: riders, laps completed, and the completed laps' median and p10-p90 time."""
    out: dict = {}
    for lap in laps:
        key = lap["controller"] + ("/" + lap["law"] if lap["law"] != "paper" else "")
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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from twin.courses import load

    controllers = sorted({lap["controller"] for lap in laps})
    fig, axes = plt.subplots(len(COURSE_NAMES), len(controllers), figsize=(6.5 * len(controllers), 3.6 * len(COURSE_NAMES)), squeeze=False)
    for i, name in enumerate(COURSE_NAMES):
        course = load(name)
        for j, ctl in enumerate(controllers):
            ax = axes[i][j]
            for lap in laps:
                if lap["course"] == name and lap["controller"] == ctl and lap["law"] == "paper":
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--riders", type=int, default=50)
    ap.add_argument("--controllers", default="protected,paper")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", type=Path, default=HERE)
    ap.add_argument("--model-riders", type=Path, default=None,
                    help="the figures the dashboard compares a lap with (default OUT/model_riders.json; "
                         "the repository's: twin/courses/model_riders.json)")
    args = ap.parse_args()
    jobs = []
    for ctl in args.controllers.split(","):
        controller, _, law = ctl.partition("/")
        for course in COURSE_NAMES:
            jobs += [(course, controller, law or "paper", k) for k in range(args.riders)]
    with mp.get_context("spawn").Pool(args.workers) as pool:
        laps = list(pool.imap_unordered(_lap, jobs, chunksize=1))
    laps.sort(key=lambda lap: (lap["course"], lap["controller"], lap["law"], lap["rider_seed"]))
    with open(args.out / "operability_laps.jsonl", "w") as f:
        for lap in laps:
            f.write(json.dumps({k: v for k, v in lap.items() if k != "path"}) + "\n")
    figure(laps, args.out / "operability_paths.png")
    (args.model_riders or args.out / "model_riders.json").write_text(json.dumps(model_riders(laps), indent=1) + "\n")
    print(table(laps))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
