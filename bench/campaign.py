"""Campaign throughput: simulated seconds per wall second with all workers against one, in one run.

The same rides (cautious and stop_and_go profiles, nominal plant) run first on one worker,
then on all cores; the ratio is the parallel speed-up (ideal: the core count).
"""

from __future__ import annotations

import os
import tempfile

from bench.common import write
from twin.campaign import run_campaign


def run(short: bool = False) -> dict:
    rides, seconds = (2, 4.0) if short else (8, 30.0)
    cores = os.cpu_count() or 1
    profiles = ["cautious", "stop_and_go"]
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, workers in (("one_worker", 1), ("all_workers", cores)):
            s = run_campaign(profiles, rides=rides, seconds=seconds, workers=workers, out=os.path.join(tmp, label),
                             vary=False, progress=False, report=False)
            out[label] = {"workers": workers, "simulated_s": s["simulated_s"], "wall_s": s["wall_s"],
                          "sim_s_per_wall_s": s["sim_s_per_wall_s"]}
    res = {
        "rides": rides * len(profiles), "seconds_per_ride": seconds, "cores": cores, **out,
        "speedup_all_over_one": out["all_workers"]["sim_s_per_wall_s"] / out["one_worker"]["sim_s_per_wall_s"],
    }
    write("campaign", res)
    return res


if __name__ == "__main__":
    run()
