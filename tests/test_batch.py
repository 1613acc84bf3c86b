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


def _ride_alone_and_in_a_batch(kwargs: list, seconds: float, drive) -> tuple:
    """The same twins ridden alone (each its own controller, in floats) and as one TwinBatch (one
    controller over a robot axis), with the same inputs: drive(twin, i, tick) sets them. Returns
    both and the modes each robot went through alone."""
    from twin import Twin
    from twin.batch import TwinBatch

    alone = [Twin(**k) for k in kwargs]
    batch = TwinBatch([Twin(**k) for k in kwargs])
    modes = [set() for _ in kwargs]
    for tick in range(int(round(seconds / 0.01))):
        for i, (a, b) in enumerate(zip(alone, batch.twins)):
            drive(a, i, tick)
            drive(b, i, tick)
            a.step(0.01)
            modes[i].add(a.controller.mode)
        batch.step(0.01)
    return alone, batch, modes


def _same_bits(alone, batch) -> bool:
    return all(a.data.qpos.tobytes() == b.data.qpos.tobytes() and a.data.qvel.tobytes() == b.data.qvel.tobytes()
               and a.data.ctrl.tobytes() == b.data.ctrl.tobytes() for a, b in zip(alone, batch.twins))


def test_riders_in_a_batch_ride_as_they_ride_alone_bit_for_bit():
    """Four riders of different masses and CoG heights, one on a 2 deg cross slope, starting, riding,
    turning and leaning at random for 8 s: every plant's state in the batch is the state it has alone
    (the batch's controller over a robot axis in arrays, each lone one in floats)."""
    kwargs = [dict(seed=10 + i, rider_mass_kg=50.0 + 18.0 * i, cog_height_offset_m=0.02 * (i - 1.5),
                   **({"terrain": "cross_slope", "terrain_angle_rad": 0.035} if i == 0 else {})) for i in range(4)]
    rng = np.random.default_rng(4)
    inputs = [[(float(rng.uniform(-0.1, 0.1)), float(rng.uniform(0.3, 1.0)), float(rng.uniform(-1.0, 1.0))) if i else (0.0, 0.8, 0.0)
               for i in range(4)] for _ in range(16)]  # on the slope: a steady start
    alone, batch, modes = _ride_alone_and_in_a_batch(kwargs, 8.0, lambda tw, i, tick: tw.set_rider(*inputs[tick // 50][i]))
    # Three started and rode; the one on the slope starts and gives way to its spin (twin.Twin alone does the same).
    assert all({"transition", "locomotion"} <= m for m in modes[1:]) and {"transition", "standstill"} <= modes[0], modes
    assert _same_bits(alone, batch)


def test_riderless_robots_on_the_remote_and_a_fall_in_a_batch_equal_each_robot_alone():
    """Three riderless robots on the wireless controller (lean, throttle, steer), one of them pushed
    over: the fallen robot leaves its laws, the others ride on, and each is bit for bit itself alone."""
    kwargs = [dict(rider=False, seed=20 + i) for i in range(3)]

    def drive(tw, i, tick):
        if tick == 0:
            tw.set_remote(p1yd_m=0.01 * (i - 1), throttle=0.5 + 0.2 * i, steer=0.5 * (1 - i), enabled=True)
        if i == 2 and tick == 300:
            tw.backend.push((0.0, 2500.0, 0.0), until_s=tw.time_s + 0.3)

    alone, batch, modes = _ride_alone_and_in_a_batch(kwargs, 6.0, drive)
    assert all("locomotion" in m for m in modes), modes
    assert alone[2].controller.mode == "fallen" and {a.controller.mode for a in alone[:2]} == {"locomotion"}
    assert _same_bits(alone, batch)
