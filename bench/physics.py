"""Batched physics: which way to step N plants, each its own model, in C threads without the GIL.

`python -m bench physics`: N robots (each its own `MjModel`: rider mass 45-110 kg, CoG +-5 cm, a
quarter on a cross slope, as the campaign varies them) held at their standing keyframe with the
rear wheel driven, stepped closed-loop in the twin's rhythm: 2 physics steps (1 kHz) per control
tick, the controls written between ticks. Candidates, measured in the same run on the same plants:

- `serial`: one Python loop over the robots calling `mujoco.mj_step`: the physics floor per core.
- `threads`: `twin.batch.PlantBatch`, the same loop split over a thread pool, one slice of robots
  per thread; the batch scales only if `mj_step` releases the GIL.
- `rollout`: `mujoco.rollout.Rollout` (MuJoCo's own C++ pool, persistent per-thread `MjData`), one
  call per tick with nstep=2, the state and the solver's warm start carried from tick to tick.

Printed and written to bench/results/physics.json: the cost per robot-tick (us) and the simulated
seconds per wall second of the whole batch, for N = 1, 4, 16, 64, 256, and each candidate's speed-up
over `serial` at the same N (ratios, in one run, on this noisy machine).
"""

from __future__ import annotations

import os
import time

import mujoco
import numpy as np
from mujoco import rollout

from bench.common import write
from twin.batch import PlantBatch
from twin.campaign.ride import vary_plant

STEPS_PER_TICK = 2  # the twin: physics at 1 kHz, the controller at 500 Hz
SIZES = (1, 4, 16, 64, 256)


def plants(n: int) -> list[mujoco.MjModel]:
    """n models varied as the campaign varies them (twin/campaign/ride.py)."""
    return [vary_plant("cautious", True, 1000 + i).model() for i in range(n)]


def _datas(models) -> list[mujoco.MjData]:
    out = []
    for m in models:
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, m.keyframe("home").id)
        out.append(d)
    return out


def _controls(models, tick: int) -> np.ndarray:
    """A closed loop stands in: controls that change every tick (the rear wheel's torque)."""
    u = np.zeros((len(models), models[0].nu))
    wheel = models[0].actuator("rear_wheel").id
    u[:, wheel] = 5.0 * np.sin(0.01 * tick + np.arange(len(models)))
    return u


def run_serial(models, ticks: int, datas=None) -> float:
    datas = _datas(models) if datas is None else datas
    t0 = time.perf_counter()
    for k in range(ticks):
        u = _controls(models, k)
        for i, (m, d) in enumerate(zip(models, datas)):
            d.ctrl[:] = u[i]
            for _ in range(STEPS_PER_TICK):
                mujoco.mj_step(m, d)
    return time.perf_counter() - t0


def run_threads(models, ticks: int, nthread: int, datas=None) -> float:
    """twin.batch.PlantBatch with `nthread` threads whatever N (the pool's cost shows at small N)."""
    with PlantBatch(models, _datas(models) if datas is None else datas, threads=nthread, min_per_thread=1) as batch:
        t0 = time.perf_counter()
        for k in range(ticks):
            batch.step(_controls(models, k), STEPS_PER_TICK)
        return time.perf_counter() - t0


def run_rollout(models, ticks: int, nthread: int, datas=None) -> float:
    datas = _datas(models) if datas is None else datas
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    m0 = models[0]
    state = np.stack([_get_state(m, d, spec) for m, d in zip(models, datas)])
    warm = np.zeros((len(models), m0.nv))
    pool_datas = [mujoco.MjData(m0) for _ in range(nthread)]
    with rollout.Rollout(nthread=nthread) as r:
        t0 = time.perf_counter()
        for k in range(ticks):
            u = _controls(models, k)[:, None, :]
            out, _ = r.rollout(models, pool_datas, state, u, nstep=STEPS_PER_TICK, initial_warmstart=warm)
            state = out[:, -1]
        wall = time.perf_counter() - t0
    for m, d, x in zip(models, datas, state):
        mujoco.mj_setState(m, d, x, spec)
    return wall


def _get_state(m, d, spec) -> np.ndarray:
    s = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s, spec)
    return s


def run(short: bool = False) -> dict:
    nthread = os.cpu_count() or 1
    sizes = SIZES[:3] if short else SIZES
    rows = []
    for n in sizes:
        models = plants(n)
        ticks = max(10, int((200 if short else 2000) / n))  # about the same work per size
        ds = {name: _datas(models) for name in ("serial", "threads", "rollout")}
        walls = {"serial": run_serial(models, ticks, ds["serial"]), "threads": run_threads(models, ticks, nthread, ds["threads"]),
                 "rollout": run_rollout(models, ticks, nthread, ds["rollout"])}
        # The same plants, the same controls: how far each batch's states are from stepping each alone.
        ref = np.stack([d.qpos for d in ds["serial"]])
        differs = {name: float(np.max(np.abs(np.stack([d.qpos for d in ds[name]]) - ref))) for name in ds}
        sim_s = ticks * STEPS_PER_TICK * float(models[0].opt.timestep)
        row = {"n": n, "ticks": ticks}
        for name, wall in walls.items():
            row[name] = {"us_per_robot_tick": 1e6 * wall / (n * ticks), "batch_sim_s_per_wall_s": n * sim_s / wall,
                         "speedup_over_serial": walls["serial"] / wall, "max_abs_qpos_diff_from_serial": differs[name]}
        rows.append(row)
        print(f"N={n:4d}  " + "  ".join(f"{k} {row[k]['us_per_robot_tick']:7.1f} us x{row[k]['speedup_over_serial']:.2f}"
                                       f" (qpos {differs[k]:.1e})" for k in walls), flush=True)
    res = {"threads": nthread, "steps_per_tick": STEPS_PER_TICK, "mujoco": mujoco.__version__, "sizes": rows}
    write("physics", res)
    return res


if __name__ == "__main__":
    run()
