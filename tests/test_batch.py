"""A plant stepped in a batch (twin/batch.py) goes through exactly what it goes through alone."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from twin.batch import PlantBatch
from twin.campaign.ride import vary_plant

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def _plants(n: int) -> list:
    return [vary_plant("aggressive", True, 500 + i).model() for i in range(n)]


def _controls(models, tick: int) -> np.ndarray:
    u = np.zeros((len(models), models[0].nu))
    u[:, models[0].actuator("rear_wheel").id] = 8.0 * np.sin(0.05 * tick + np.arange(len(models)))
    u[:, models[0].actuator("rear_steer").id] = 0.3 * np.sin(0.02 * tick)
    return u


def _alone(m, ticks: int, i: int, n: int) -> mujoco.MjData:
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.keyframe("home").id)
    for k in range(ticks):
        d.ctrl[:] = _controls([m] * n, k)[i]
        mujoco.mj_step(m, d)
        mujoco.mj_step(m, d)
    return d


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_a_plant_in_a_batch_of_eight_has_the_states_it_has_alone_bit_for_bit(threads):
    models = _plants(8)
    ticks = 150
    with PlantBatch(models, threads=threads, min_per_thread=1) as batch:
        assert batch.threads == threads
        for k in range(ticks):
            batch.step(_controls(models, k), nstep=2)
        for i, m in enumerate(models):
            d = _alone(m, ticks, i, len(models))
            for field in ("qpos", "qvel", "act", "qacc_warmstart", "sensordata"):
                assert np.array_equal(getattr(batch.datas[i], field), getattr(d, field)), (i, field)
            assert batch.datas[i].time == d.time


def test_a_small_batch_is_stepped_on_one_thread_and_bad_shapes_are_refused():
    models = _plants(3)
    with PlantBatch(models, threads=2) as batch:
        assert batch.threads == 1  # fewer than MIN_PER_THREAD plants per thread: no pool
        with pytest.raises(ValueError, match="3 plants"):
            batch.step(np.zeros((2, models[0].nu)))
        batch.step(None, nstep=3)
        assert all(d.time == pytest.approx(3 * m.opt.timestep) for m, d in zip(models, batch.datas))
    with pytest.raises(ValueError, match="3 models but 1 data"):
        PlantBatch(models, datas=[mujoco.MjData(models[0])])
