"""Operability: model riders on the four courses, per controller (docs/OPERABILITY.md).

    .venv/bin/python docs/operability.py --riders 50 [--controllers protected,paper] [--lean-styles paper,bicycle,none]

The same as `twin-campaign course` (twin/courses/campaign.py), writing where the docs take it:
docs/operability_laps.jsonl (one lap per line, paths dropped), docs/operability_paths.png (the
paths driven), twin/courses/model_riders.json (what the dashboard compares a lap with), and
the markdown table of docs/OPERABILITY.md on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from twin.courses.campaign import COURSE_NAMES, figure, model_riders, run_laps, table

HERE = Path(__file__).parent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--riders", type=int, default=50)
    ap.add_argument("--controllers", default="protected,paper")
    ap.add_argument("--lean-styles", default="paper", help="comma-separated: paper, bicycle, none (twin/courses/rider.py)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", type=Path, default=HERE)
    ap.add_argument("--model-riders", type=Path, default=None,
                    help="default OUT/model_riders.json; the repository's: twin/courses/model_riders.json")
    args = ap.parse_args()
    laps = run_laps(COURSE_NAMES, args.controllers.split(","), args.riders, args.workers, lean_styles=args.lean_styles.split(","))
    with open(args.out / "operability_laps.jsonl", "w") as f:
        for lap in laps:
            f.write(json.dumps({k: v for k, v in lap.items() if k != "path"}) + "\n")
    figure(laps, args.out / "operability_paths.png")
    (args.model_riders or args.out / "model_riders.json").write_text(json.dumps(model_riders(laps), indent=1) + "\n")
    print(table(laps))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
