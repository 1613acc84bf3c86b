"""A robustness campaign: many seeded rides in parallel, a summary, a report, replayable failures.

    from twin.campaign import run_campaign
    summary = run_campaign(["cautious", "newcomer"], rides=200, seconds=60, workers=None, out="campaign")

Rides run in batches (twin.campaign.ride.run_rides: the rides of one profile on one controller
over a robot axis, each ride's record the one it has alone) in worker processes (all cores by
default; multiprocessing, no sockets) or on a running Ray cluster (`ray_address="auto"` or an
address; the optional `cluster` extra), one batch per task.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import sys
import time
from pathlib import Path

import numpy as np

from control.config import CONTROLLERS, LOCOMOTION_LAWS
from twin.campaign.profiles import PROFILES
from twin.campaign.ride import ride_seed, run_rides

FAILING_DIR = "failing"
BATCH_RIDES = 64  # rides per batch at most: past about this a robot's share of the batch's cost stops falling (docs/PERFORMANCE.md)


def _batch_job(job: tuple) -> list:
    rides, seconds, vary, law, limits, controller = job  # rides: [(profile, index, seed), ...] of one profile
    records = run_rides([(p, seed) for p, _, seed in rides], seconds, vary=vary, law=law, actuator_limits=limits, controller=controller)
    for (_, index, _), rec in zip(rides, records):
        rec["index"] = index
    return records


def batches(profiles, rides: int, seed: int, batch_rides: int = BATCH_RIDES) -> list:
    """Each profile's rides split evenly into batches of at most batch_rides: [[(profile, index, seed), ...], ...]."""
    out = []
    for p in profiles:
        k = math.ceil(rides / batch_rides)
        bounds = [round(j * rides / k) for j in range(k + 1)]
        out += [[(p, i, ride_seed(p, i, seed)) for i in range(lo, hi)] for lo, hi in zip(bounds, bounds[1:])]
    return out


def _progress(done: int, total: int, t0: float, stream=sys.stderr) -> None:
    width = 30
    frac = done / total if total else 1.0
    bar = "#" * int(width * frac) + "-" * (width - int(width * frac))
    rate = done / max(1e-9, time.monotonic() - t0)
    eta = (total - done) / rate if rate > 0 else float("inf")
    stream.write(f"\rcampaign [{bar}] {done}/{total} rides  {rate:.2f} rides/s  eta {eta:5.0f} s")
    if done == total:
        stream.write("\n")
    stream.flush()


def _run_local(jobs: list, workers: int, progress: bool):
    t0, done, total = time.monotonic(), 0, sum(len(j[0]) for j in jobs)
    if workers == 1:
        results = map(_batch_job, jobs)
        pool = None
    else:
        # "spawn": a clean interpreter per worker (no forked MuJoCo or Zenoh state).
        pool = multiprocessing.get_context("spawn").Pool(workers)
        results = pool.imap_unordered(_batch_job, jobs)
    try:
        for records in results:
            yield from records
            done += len(records)
            if progress:
                _progress(done, total, t0)
    finally:
        if pool is not None:
            pool.close()
            pool.join()


def _run_ray(jobs: list, address: str, progress: bool):
    try:
        import ray
    except ImportError:
        raise RuntimeError("Ray is not installed: pip install -e '.[cluster]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        # Connect only ("auto" or an address): we never start a Ray instance ourselves, because
        # Ray 2.61 listens on all interfaces whatever node address it is given.
        ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        remote = ray.remote(_batch_job)
        pending = [remote.remote(job) for job in jobs]
        t0, done, total = time.monotonic(), 0, sum(len(j[0]) for j in jobs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                records = ray.get(ref)
                done += len(records)
                yield from records
                if progress:
                    _progress(done, total, t0)
    finally:
        if started_here:
            ray.shutdown()


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> list[float]:
    """The Wilson score interval of a rate (95 % by default), as [low, high]."""
    if n <= 0:
        return [0.0, 1.0]
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [round(max(0.0, centre - half), 4), round(min(1.0, centre + half), 4)]


def summarize(records: list, profiles: list) -> dict:
    out = {"profiles": {}}
    for name in profiles:
        rs = [r for r in records if r["profile"] == name]
        peaks = np.array([r["peak_roll_rad"] for r in rs]) if rs else np.zeros(1)
        out["profiles"][name] = {
            "rides": len(rs),
            "capsized": int(sum(r["capsized"] for r in rs)),
            "contact_free": int(sum(r["contact_free"] for r in rs)),
            "contact_free_fraction": (sum(r["contact_free"] for r in rs) / len(rs)) if rs else 0.0,
            "contact_free_wilson95": wilson_interval(int(sum(r["contact_free"] for r in rs)), len(rs)),
            "capsize_free_wilson95": wilson_interval(int(sum(not r["capsized"] for r in rs)), len(rs)),
            "peak_roll_p50_rad": float(np.median(peaks)),
            "peak_roll_max_rad": float(peaks.max()),
        }
    return out


def run_campaign(profiles, rides: int = 200, seconds: float = 60.0, workers: int | None = None,
                 out: str | os.PathLike = "campaign", seed: int = 0, vary: bool = True,
                 ray_address: str | None = None, progress: bool = True, report: bool = True, law: str = "paper",
                 controller: str = "protected",
                 actuator_limits: bool = True) -> dict:
    """Run `rides` rides of `seconds` per profile; write summary.json, rides.jsonl, report.png, failing/.

    Returns the summary (the contents of summary.json).
    Raises:
        ValueError: on an unknown profile or a non-positive count or duration.
    """
    profiles = list(profiles)
    if law not in LOCOMOTION_LAWS:
        raise ValueError(f"unknown law {law!r}; one of {list(LOCOMOTION_LAWS)}")
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; one of {list(CONTROLLERS)}")
    if law == "front_rear" and controller != "protected":
        raise ValueError("law 'front_rear' runs with the protected controller only")
    for p in profiles:
        if p not in PROFILES:
            raise ValueError(f"unknown profile {p!r}; one of {sorted(PROFILES)}")
    if not profiles:
        raise ValueError("no profiles given")
    if not (isinstance(rides, int) and rides > 0):
        raise ValueError(f"rides must be a positive integer, got {rides!r}")
    if not (seconds > 0 and seconds <= 3600):
        raise ValueError(f"seconds must be in (0, 3600], got {seconds!r}")
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    out = Path(out)
    (out / FAILING_DIR).mkdir(parents=True, exist_ok=True)
    jobs = [(group, float(seconds), vary, law, bool(actuator_limits), controller) for group in batches(profiles, rides, seed)]
    t0 = time.monotonic()
    gen = _run_ray(jobs, ray_address, progress) if ray_address else _run_local(jobs, workers, progress)
    records = []
    with open(out / "rides.jsonl", "w") as f:
        for rec in gen:
            trace = rec.pop("trace", None)
            if trace is not None:
                name = f"{rec['profile']}-{rec['index']:04d}-seed{rec['seed']}.json"
                (out / FAILING_DIR / name).write_text(json.dumps(trace, allow_nan=False))
                rec["trace_file"] = f"{FAILING_DIR}/{name}"
            records.append(rec)
            f.write(json.dumps({k: v for k, v in rec.items() if k != "roll_10hz_rad"}, allow_nan=False) + "\n")
    wall = time.monotonic() - t0
    summary = summarize(records, profiles)
    sim_s = sum(r["seconds"] for r in records)
    summary.update({
        "rides_per_profile": rides, "seconds_per_ride": seconds, "law": law, "controller": controller, "actuator_limits": bool(actuator_limits), "campaign_seed": seed, "plant_variations": vary,
        "workers": 0 if ray_address else workers, "ray": ray_address, "wall_s": round(wall, 2),
        "simulated_s": round(sim_s, 2), "sim_s_per_wall_s": round(sim_s / wall, 2) if wall > 0 else None,
    })
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False))
    if report:
        from twin.campaign.report import write_report
        write_report(records, summary, out / "report.png")
    return summary
