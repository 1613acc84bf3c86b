"""The tables of docs/ROBUSTNESS.md from campaign output folders (twin-campaign run --out DIR).

    .venv/bin/python docs/robustness_tables.py seed1-protected:1:protected seed1-paper:1:paper ...

Each argument is DIR:SEED:CONTROLLER; prints the per-profile table (with 95 % Wilson intervals)
and the by-terrain table, in that order of folders.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from twin.campaign.runner import wilson_interval


def _pct(lo_hi) -> str:
    return f"{100 * lo_hi[0]:.1f} %–{100 * lo_hi[1]:.1f} %"


def main(argv: list[str]) -> int:
    runs = [a.split(":") for a in argv]
    print("| profile | seed | controller | rides | capsized | capsize-free (95 % CI) | contact-free | contact-free (95 % CI) | peak roll median / max, rad |")
    print("|---|---|---|---|---|---|---|---|---|")
    for folder, seed, ctl in runs:
        summary = json.loads((Path(folder) / "summary.json").read_text())["profiles"]
        for name, p in summary.items():
            n, cap, free = p["rides"], p["capsized"], p["contact_free"]
            print(f"| {name} | {seed}{' (held out)' if seed != '0' else ''} | {ctl} | {n} | {cap} | {_pct(wilson_interval(n - cap, n))} "
                  f"| {free} ({100 * free / n:.1f} %) | {_pct(wilson_interval(free, n))} "
                  f"| {p['peak_roll_p50_rad']:.3f} / {p['peak_roll_max_rad']:.3f} |")
    print()
    print("| seed | controller | terrain | rides | capsized | contact-free |")
    print("|---|---|---|---|---|---|")
    for folder, seed, ctl in runs:
        rides = [json.loads(line) for line in (Path(folder) / "rides.jsonl").read_text().splitlines() if line.strip()]
        for terrain in ("flat", "cross_slope"):
            sel = [r for r in rides if r["plant"]["terrain"] == terrain]
            if sel:
                free = sum(r["contact_free"] for r in sel)
                print(f"| {seed} | {ctl} | {terrain} | {len(sel)} | {sum(r['capsized'] for r in sel)} | {free} ({100 * free / len(sel):.1f} %) |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
