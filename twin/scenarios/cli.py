"""`twin-scenario NAME`: run a scenario faster than real time, print metrics, write plots."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from twin.scenarios.library import SCENARIOS, run_scenario
from twin.scenarios.plots import write_plots


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["replay"]:  # twin-scenario replay TRACE: an input trace or a recording, re-simulated exactly
        from twin.campaign.cli import main as campaign_main

        return campaign_main(argv)
    if argv[:1] == ["course"]:  # twin-scenario course NAME: a model rider's lap (twin/courses/cli.py)
        from twin.courses.cli import main as course_main

        return course_main(argv[1:])
    parser = argparse.ArgumentParser(prog="twin-scenario", description=__doc__ + "\n\n`twin-scenario replay TRACE [--fields ...]` "
                                     "re-simulates an input trace or a recording (.mcap) exactly; `twin-scenario course NAME` rides a "
                                     "course with a model rider (twin/courses/).")
    parser.add_argument("name", choices=sorted(SCENARIOS) + ["all"])
    parser.add_argument("--out", type=Path, default=Path("scenario-output"), help="folder for the PNG plots")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--controller", default="protected", choices=["protected", "paper"],
                        help="protected: the paper's laws with the governor (control/governor.py); paper: as published")
    args = parser.parse_args(argv)
    names = sorted(SCENARIOS) if args.name == "all" else [args.name]
    ok = True
    for name in names:
        t0 = time.perf_counter()
        result = run_scenario(name, seed=args.seed, controller=args.controller)
        wall = time.perf_counter() - t0
        line = result.summary()
        line["controller"] = args.controller
        line["wall_s"] = round(wall, 3)
        line["sim_s"] = round(float(result.series["t"][-1]), 3)
        if not args.no_plots:
            line["plots"] = [str(p) for p in write_plots(result, args.out)]
        print(json.dumps(line, default=str), flush=True)
        if name == "turns":
            from twin.scenarios.turns import table

            print(table(result), flush=True)
        ok = ok and result.passed
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
