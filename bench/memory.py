"""Peak RSS of a headless twin through a 10-minute simulated ride, faster than real time."""

from __future__ import annotations

import numpy as np
import psutil

from bench.common import write
from twin import Twin
from twin.scenarios.library import SpeedRider

# A 60 s lap: standstill, 2.0 m/s, 1.0 m/s with a lean turn, brake, standstill.
LAP = ((0.0, 5.0, 0.0), (2.0, 20.0, 0.0), (1.0, 15.0, -0.1), (0.0, 20.0, 0.0))


def run(short: bool = False) -> dict:
    sim_minutes = 1.5 if short else 10.0
    proc = psutil.Process()
    tw = Twin(rider=True, seed=0)
    rider = SpeedRider(tw)
    state = tw.state()
    samples = []  # (sim minutes, rss MB)
    t_sim = 0.0
    while t_sim < sim_minutes * 60.0:
        for v, dur, lean in LAP:
            rider.v_target, rider.lean_target = v, lean
            rider.brake = -0.6 if v == 0.0 and t_sim > 5.0 else None
            for _ in range(int(dur / 0.01)):
                rider(state)
                state = tw.step(0.01)
            t_sim += dur
            samples.append((t_sim / 60.0, proc.memory_info().rss / 2**20))
            if t_sim >= sim_minutes * 60.0:
                break
    t = np.array([s[0] for s in samples])
    rss = np.array([s[1] for s in samples])
    after = t >= 1.0
    slope = float(np.polyfit(t[after], rss[after], 1)[0]) if after.sum() >= 2 else 0.0
    res = {
        "sim_minutes": float(t[-1]),
        "peak_rss_mb": float(rss.max()),
        "rss_at_1_min_mb": float(rss[np.argmax(t >= 1.0)]),
        "rss_end_mb": float(rss[-1]),
        "slope_after_first_minute_mb_per_sim_min": slope,
        "outrigger_events": tw.outrigger_events,
        "samples": [[float(a), float(b)] for a, b in samples],
    }
    write("memory", res)
    return res


if __name__ == "__main__":
    run()
