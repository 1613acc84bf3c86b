"""Simulated seconds per wall second: bare mj_step vs Twin.step on the `ride` scenario, one process."""

from __future__ import annotations

import time

import mujoco
import numpy as np

from bench.common import write
from twin import Twin
from twin.scenarios.library import SpeedRider


def run(short: bool = False) -> dict:
    """Alternate 1 s chunks of the two loops (20 each) so that machine noise hits both alike."""
    sim_s = 2.0 if short else 20.0
    chunk_s = 1.0
    tw = Twin(rider=True, seed=0)
    rider = SpeedRider(tw)
    state = tw.state()
    bare = mujoco.MjData(tw.model)
    mujoco.mj_resetDataKeyframe(tw.model, bare, tw.model.keyframe("home").id)
    steps_per_chunk = int(round(chunk_s / tw.model.opt.timestep))
    wall_twin, wall_bare, ratios = 0.0, 0.0, []
    t = 0.0
    while t < sim_s - 1e-9:
        w_twin = 0.0
        for _ in range(int(round(chunk_s / 0.01))):
            rider.v_target = 0.0 if t < 2.0 else 2.0 if t < 0.6 * sim_s else 1.0  # the ride scenario
            rider(state)
            t0 = time.perf_counter()
            state = tw.step(0.01)
            w_twin += time.perf_counter() - t0
            t += 0.01
        t0 = time.perf_counter()
        for _ in range(steps_per_chunk):
            mujoco.mj_step(tw.model, bare)
        w_bare = time.perf_counter() - t0
        wall_twin += w_twin
        wall_bare += w_bare
        ratios.append(w_twin / w_bare)
    res = {
        "sim_s": sim_s,
        "bare_mj_step_rtf": sim_s / wall_bare,
        "twin_step_rtf": sim_s / wall_twin,
        "ratio_wall_per_sim_s_twin_over_bare": wall_twin / wall_bare,
        "ratio_median_of_1s_chunks": float(np.median(ratios)),
        "targets": {"twin_step_rtf_min": 10.0, "ratio_max": 3.0, "ratio_goal": 1.5},
        "final_mode": tw.controller.mode,
        "max_v_ox_mps": state["v_ox_mps"],
    }
    write("loop", res)
    return res


if __name__ == "__main__":
    run()
