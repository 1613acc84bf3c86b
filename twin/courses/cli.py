"""`twin-scenario course NAME`: one model rider's lap of a course, and its figures.

    twin-scenario course slalom [--controller protected|paper] [--law paper|front_rear]
                                [--rider-seed K] [--seed S] [--riders N]

Prints, per rider, the lap time, gates missed, cones touched, time off course, the cross-track
RMS from the racing line, outrigger contacts and the peak roll, then one JSON line per lap.
"""

from __future__ import annotations

import argparse
import json
import sys

from twin.courses import COURSES, CourseError, load

FIELDS = ("completed", "lap_time_s", "gates_missed", "cones_touched", "off_course_s", "cross_track_rms_m",
          "outrigger_contacts", "peak_roll_rad", "lean_travel_rad", "steer_travel")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="twin-scenario course", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", help=f"one of {', '.join(COURSES)}, or a course .json file")
    parser.add_argument("--controller", default="protected", choices=["protected", "paper"])
    parser.add_argument("--law", default="paper", choices=["paper", "front_rear"],
                        help="the locomotion law (front_rear: both steered wheels, protected only)")
    parser.add_argument("--rider-seed", type=int, default=0, help="the model rider (its skill, speed, delay)")
    parser.add_argument("--riders", type=int, default=1, help="this many riders from --rider-seed on")
    parser.add_argument("--seed", type=int, default=0, help="the plant's seed (sensor noise)")
    args = parser.parse_args(argv)
    if args.law == "front_rear" and args.controller != "protected":
        parser.error("--law front_rear is an option of the protected controller")
    try:
        course = load(args.name)
    except CourseError as e:
        parser.error(str(e))
    from twin.courses.lap import ride_lap

    print(f"{course.title}: {course.description}")
    print("rider  " + "  ".join(f"{f:>18}" for f in FIELDS))
    laps = []
    for k in range(args.riders):
        lap = ride_lap(course, controller=args.controller, rider_seed=args.rider_seed + k, seed=args.seed, law=args.law)
        laps.append(lap)
        print(f"{lap['rider_seed']:>5}  " + "  ".join(f"{str(lap[f]):>18}" for f in FIELDS), flush=True)
    for lap in laps:
        print(json.dumps({k: v for k, v in lap.items() if k not in ("path", "events")}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
