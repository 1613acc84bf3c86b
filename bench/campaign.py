"""Campaign throughput against the physics floor, in one run.

The same rides (aggressive and riderless, varied plants as the campaign varies them) run on all
cores twice: in batches, as `twin-campaign run` rides them (one batch per worker task), and one
ride per task, as rides ran before batches. The floor is the wall time those rides' own `mj_step`
calls took inside the batched run, on the same processes (MujocoBackend.physics_s), divided over
the workers: what the campaign would take if the controller, the sensors and the plumbing cost
nothing. Reported: simulated seconds per wall second each way, the floor's, and their ratios.
"""

from __future__ import annotations

import multiprocessing
import os
import time

from bench.common import write
from twin.campaign.ride import ride_seed, run_ride, run_rides
from twin.campaign.runner import batches

PROFILES = ("aggressive", "riderless")


def _batch(job: tuple) -> tuple:
    group, seconds = job
    stats: dict = {}
    records = run_rides([(p, s) for p, _, s in group], seconds, stats=stats)
    return sum(r["seconds"] for r in records), stats["physics_s"]


def _alone(job: tuple) -> float:
    profile, seed, seconds = job
    return run_ride(profile, seed, seconds)["seconds"]


def run(short: bool = False) -> dict:
    rides, seconds = (4, 3.0) if short else (64, 20.0)
    cores = os.cpu_count() or 1
    groups = batches(PROFILES, rides, seed=0)
    with multiprocessing.get_context("spawn").Pool(cores) as pool:
        pool.map(_alone, [(PROFILES[0], ride_seed(PROFILES[0], 0, 0), 0.5)] * cores)  # warm the workers up
        t0 = time.perf_counter()
        done = pool.map(_batch, [(g, seconds) for g in groups], chunksize=1)
        batched_wall = time.perf_counter() - t0
        t0 = time.perf_counter()
        alone = pool.map(_alone, [(p, s, seconds) for g in groups for p, _, s in g], chunksize=1)
        alone_wall = time.perf_counter() - t0
    sim_s = sum(d[0] for d in done)
    floor_wall = sum(d[1] for d in done) / cores
    res = {
        "rides": rides * len(PROFILES), "seconds_per_ride": seconds, "cores": cores, "batches": [len(g) for g in groups],
        "simulated_s": round(sim_s, 2), "simulated_s_alone": round(sum(alone), 2),
        "batched": {"wall_s": round(batched_wall, 2), "sim_s_per_wall_s": round(sim_s / batched_wall, 2)},
        "alone": {"wall_s": round(alone_wall, 2), "sim_s_per_wall_s": round(sum(alone) / alone_wall, 2)},
        "physics_floor": {"wall_s": round(floor_wall, 2), "sim_s_per_wall_s": round(sim_s / floor_wall, 2)},
    }
    res["batched_over_floor"] = round(res["batched"]["sim_s_per_wall_s"] / res["physics_floor"]["sim_s_per_wall_s"], 3)
    res["alone_over_floor"] = round(res["alone"]["sim_s_per_wall_s"] / res["physics_floor"]["sim_s_per_wall_s"], 3)
    res["batched_over_alone"] = round(res["batched"]["sim_s_per_wall_s"] / res["alone"]["sim_s_per_wall_s"], 3)
    write("campaign", res)
    return res


if __name__ == "__main__":
    run()
