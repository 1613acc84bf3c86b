"""twin-campaign: robustness campaigns and exact re-simulation of their failing rides.

    twin-campaign run --profiles cautious,newcomer --rides 200 --seconds 60 --workers 2 --out DIR [--ray auto]
    twin-campaign replay DIR/failing/<ride>.json [--at T]
    twin-campaign course --courses slalom,u_turn --riders 50 --controllers protected,paper --out DIR
"""

from __future__ import annotations

import argparse
import json
import sys

from twin.campaign.profiles import PROFILES


def _profiles(text: str) -> list:
    names = [p.strip() for p in text.split(",") if p.strip()]
    bad = [p for p in names if p not in PROFILES]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"unknown profile(s) {bad}; choose from {','.join(PROFILES)}")
    return names


def _positive_int(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError("must be >= 1")
    return v


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="twin-campaign", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="run a campaign")
    run.add_argument("--profiles", type=_profiles, default=list(PROFILES), help=f"comma-separated, of {','.join(PROFILES)}")
    run.add_argument("--rides", type=_positive_int, default=200, help="rides per profile")
    run.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per ride")
    run.add_argument("--workers", type=_positive_int, default=None, help="worker processes (default: all cores)")
    run.add_argument("--out", default="campaign", help="output directory")
    run.add_argument("--seed", type=int, default=0, help="campaign seed (each ride's seed derives from it)")
    run.add_argument("--no-vary", action="store_true", help="nominal plant (no rider-mass, CoG, bias, noise variations)")
    run.add_argument("--ray", default=None, metavar="auto|ADDRESS", help="run the rides on a running Ray cluster")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--law", default="paper", choices=["paper", "front_rear"],
                     help="the locomotion law: the paper's (default) or both steered wheels (control/front_rear.py)")
    run.add_argument("--controller", default="protected", choices=["protected", "paper"],
                     help="protected: the paper's laws with the governor (control/governor.py); paper: as published")
    run.add_argument("--actuator-limits", action=argparse.BooleanOptionalAction, default=True,
                     help="motor limits in the plant (twin/actuators.py; default on; --no-actuator-limits: ideal motors)")
    crs = sub.add_parser("course", help="model riders on courses (twin/courses/campaign.py, docs/OPERABILITY.md)")
    crs.add_argument("--courses", default="slalom,figure_eight,u_turn,stop_box", help="comma-separated course names")
    crs.add_argument("--riders", type=_positive_int, default=50, help="model riders per course and controller")
    crs.add_argument("--first-seed", type=int, default=0, help="the first rider's seed")
    crs.add_argument("--controllers", default="protected,paper", help="comma-separated: protected, paper, protected/front_rear")
    crs.add_argument("--lean-styles", default="paper", help="comma-separated: paper (toward the outside), bicycle (into the turn), none")
    crs.add_argument("--pivots", action="store_true", help="the riders stop and turn round standing where the line is too tight")
    crs.add_argument("--workers", type=_positive_int, default=None, help="worker processes (default: all cores)")
    crs.add_argument("--out", default="course-campaign", help="output directory: laps.jsonl, model_riders.json, paths.png")
    rep = sub.add_parser("replay", help="re-simulate an input trace exactly and print its final state")
    rep.add_argument("trace")
    rep.add_argument("--fields", default="t,mode,roll_rad,v_ox_mps,delta_r_rad,outrigger_events",
                     help="comma-separated state fields to print (or 'all')")
    args = ap.parse_args(argv)
    if args.cmd == "run":
        from twin.campaign.runner import run_campaign
        try:
            summary = run_campaign(args.profiles, rides=args.rides, seconds=args.seconds, workers=args.workers,
                                   out=args.out, seed=args.seed, vary=not args.no_vary, ray_address=args.ray,
                                   progress=not args.quiet, law=args.law, controller=args.controller,
                                   actuator_limits=args.actuator_limits)
        except (ValueError, RuntimeError) as e:
            print(f"twin-campaign: {e}", file=sys.stderr)
            return 2
        print(json.dumps(summary["profiles"], indent=2))
        print(f"wrote {args.out}/summary.json, rides.jsonl, report.png, failing/")
        return 0
    if args.cmd == "course":
        return _course(args)
    from twin.campaign.trace import InputTrace, replay
    try:
        trace = InputTrace.load(args.trace)
    except (OSError, ValueError) as e:
        print(f"twin-campaign: {e}", file=sys.stderr)
        return 2
    state = replay(trace)
    fields = list(state) if args.fields == "all" else args.fields.split(",")
    print(json.dumps({k: state.get(k) for k in fields}, indent=2))
    return 0


def _course(args) -> int:
    from pathlib import Path

    from twin.courses import COURSES
    from twin.courses.campaign import figure, model_riders, run_laps, table

    courses = [c.strip() for c in args.courses.split(",") if c.strip()]
    bad = [c for c in courses if c not in COURSES]
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    bad_ctl = [c for c in controllers if c not in ("protected", "paper", "protected/front_rear")]
    if bad or bad_ctl or not courses or not controllers:
        print(f"twin-campaign: unknown {'course ' + ','.join(bad) if bad else 'controller ' + ','.join(bad_ctl) or 'none given'}: "
              f"courses {', '.join(COURSES)}; controllers protected, paper, protected/front_rear", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from twin.courses.rider import LEAN_STYLES

    styles = [x.strip() for x in args.lean_styles.split(",") if x.strip()]
    if not styles or any(x not in LEAN_STYLES for x in styles):
        print(f"twin-campaign: lean styles are {', '.join(LEAN_STYLES)}, got {args.lean_styles!r}", file=sys.stderr)
        return 2
    laps = run_laps(courses, controllers, args.riders, args.workers, args.first_seed, styles, pivots=args.pivots)
    with open(out / "laps.jsonl", "w") as f:
        for lap in laps:
            f.write(json.dumps({k: v for k, v in lap.items() if k != "path"}) + "\n")
    (out / "model_riders.json").write_text(json.dumps(model_riders(laps), indent=1) + "\n")
    figure(laps, out / "paths.png")
    print(table(laps))
    print(f"wrote {out}/laps.jsonl, model_riders.json, paths.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
