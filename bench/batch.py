"""A batch's cost per robot as the batch grows: N twins on one controller over a robot axis.

For N = 1, 4, 16, 64 and 256, N riders (varied plants, a steady ride with a turn each way) ride
one `TwinBatch` for a few simulated seconds; alongside, a lone `Twin` rides the same. Reported per
robot and per simulated second: the batch's wall time, the part of it its plants spent in
`mj_step` (MujocoBackend.physics_s, the same run), and their ratio; and the lone twin's, which runs
its controller in floats (control/arrays.py).
"""

from __future__ import annotations

import time

from bench.common import write
from twin import Twin
from twin.batch import TwinBatch

SIZES = (1, 4, 16, 64, 256)


def _ride(twins, step, seconds: float) -> float:
    for k, tw in enumerate(twins):
        tw.set_rider(0.0, 0.6, 0.3 if k % 2 else -0.3)
    t0 = time.perf_counter()
    for _ in range(int(round(seconds / 0.01))):
        step()
    return time.perf_counter() - t0


def run(short: bool = False) -> dict:
    seconds = 0.5 if short else 4.0
    sizes = SIZES[:3] if short else SIZES
    lone = Twin(seed=0, rider_mass_kg=70.0)
    lone_wall = _ride([lone], lambda: lone.step(0.01), seconds)
    rows = []
    for n in sizes:
        twins = [Twin(seed=i, rider_mass_kg=45.0 + 65.0 * i / max(1, n - 1)) for i in range(n)]
        batch = TwinBatch(twins)
        physics0 = sum(tw.backend.physics_s for tw in twins)
        wall = _ride(twins, lambda: batch.step(0.01), seconds)
        physics = sum(tw.backend.physics_s for tw in twins) - physics0
        rows.append({"n": n, "ms_per_robot_per_sim_s": round(1e3 * wall / n / seconds, 2),
                     "physics_ms_per_robot_per_sim_s": round(1e3 * physics / n / seconds, 2),
                     "wall_over_physics": round(wall / physics, 3)})
    res = {"seconds": seconds, "lone_twin_ms_per_sim_s": round(1e3 * lone_wall / seconds, 2),
           "lone_physics_ms_per_sim_s": round(1e3 * lone.backend.physics_s / seconds, 2), "batches": rows}
    write("batch", res)
    return res


if __name__ == "__main__":
    run()
