"""The two element types of control/arrays.py give the same bits: a law over a batch equals the law alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control.arrays import ARRAYS, FLOATS, namespace
from control.config import ControlConfig
from control.limbs import Limbs
from twin.geometry import robot_geometry
from twin.model import load_model

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

RNG = np.random.default_rng(7)
X = np.concatenate([RNG.uniform(-20.0, 20.0, 20000), [0.0, -0.0, 1e-300, math.pi, -math.pi]])
Y = RNG.uniform(-3.0, 3.0, len(X))


def _bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    return a.tobytes() == b.tobytes()


@pytest.mark.parametrize("name", ["sin", "cos", "tan", "exp", "arctan", "arctan2", "arcsin", "sqrt", "log"])
def test_numpy_and_the_float_functions_give_the_same_bits(name):
    args = {"exp": (Y,), "arctan2": (Y, X), "arcsin": (Y / 3.0,), "sqrt": (np.abs(X),), "log": (np.abs(X) + 1e-3,)}.get(name, (X,))
    batch = getattr(ARRAYS, name)(*args)
    alone = np.array([getattr(FLOATS, name)(*(float(a[i]) for a in args)) for i in range(len(X))])
    assert _bits_equal(batch, alone)


def test_the_float_interp_is_numpys_bit_for_bit_including_the_breakpoints():
    xs, ys = (0.0, 0.15, 0.6, 0.85, 1.0), (0.0, -0.25, 0.0, 0.3, 0.3)
    x = np.concatenate([RNG.uniform(-0.2, 1.2, 20000), xs, np.nextafter(xs, 2.0), np.nextafter(xs, -2.0)])
    alone = np.array([FLOATS.interp(float(v), xs, ys) for v in x])
    assert _bits_equal(ARRAYS.interp(x, xs, ys), alone)


def test_clip_where_and_the_masks_mean_the_same_on_both():
    x = RNG.uniform(-2.0, 2.0, 1000)
    assert _bits_equal(ARRAYS.clip(x, -0.5, 0.7), np.array([FLOATS.clip(float(v), -0.5, 0.7) for v in x]))
    m = x > 0.3
    assert _bits_equal(ARRAYS.where(m, x, -x), np.array([FLOATS.where(bool(b), float(v), -float(v)) for b, v in zip(m, x)]))
    assert list(ARRAYS.logical_not(m) & (x < 1.0)) == [FLOATS.logical_not(bool(b)) & bool(v < 1.0) for b, v in zip(m, x)]
    assert namespace(np.zeros(2)) is ARRAYS and namespace(0.0) is FLOATS and namespace(True) is FLOATS


def test_the_limbs_of_a_batch_equal_each_robot_alone_bit_for_bit():
    """Eight robots with different speeds, rolls, yaw rates and support requests over 6 s, through
    every gait and the support posture: the batch's joint targets are each lone robot's, exactly."""
    geometry, config, n = robot_geometry(load_model()), ControlConfig(), 8
    batch, alone = Limbs(geometry, config, n), [Limbs(geometry, config) for _ in range(n)]
    phase = np.arange(n)
    gaits_seen, support_seen = set(), False
    for k in range(3000):
        t = 0.002 * k
        v = 1.2 * np.sin(0.3 * t + phase) + 0.6 + 0.01 * RNG.standard_normal(n)
        roll, yaw = 0.05 * np.sin(0.7 * t + phase), 0.3 * np.cos(0.2 * t + phase)
        support = np.sin(0.1 * t + phase) > 0.8
        batch.step(0.002, v, roll, yaw, support)
        for i, a in enumerate(alone):
            a.step(0.002, float(v[i]), float(roll[i]), float(yaw[i]), bool(support[i]))
        gaits_seen.update(batch.cpg.gait.tolist())
        support_seen |= bool(np.any(batch.support_blend > 0.5))
    assert gaits_seen == {0, 1, 2} and support_seen
    assert _bits_equal(np.array(batch.targets()), np.array([a.targets() for a in alone]).T)
    assert [int(g) for g in batch.cpg.gait] == [a.cpg.gait for a in alone]


def test_the_governor_of_a_batch_decides_each_robot_as_alone_bit_for_bit():
    """Six robots at different speeds, states, requests, held disturbances and road tilts, some of
    them outside the set, over 400 ticks with robots leaving for standstill and coming back: the
    batch's references, speed limits and status are each lone governor's, exactly."""
    from control.governor import LIMIT_NAMES, Governor
    from twin.twin import nominal_geometry

    g, c, n = nominal_geometry(True, 70.0), ControlConfig(), 6

    def make(batch):
        return Governor(g.omega_rps, g.l_m, g.l_f_m, g.l_eq_m, (c.balance.lambda1, c.balance.lambda2), g.lean_set_d_mps2,
                        g.outrigger_rad, c.drive.front_steer_max_rad, 2.2, c.balance.steer_rate_max_rps, c.governor, n=batch)

    batch, alone = make(n), [make(None) for _ in range(n)]
    rng = np.random.default_rng(3)
    outside_seen = 0
    for k in range(400):
        v = np.clip(0.2 + 1.6 * rng.random(n), 0.2, 2.2)
        x0 = rng.normal(0.0, [0.01, 0.1, 0.15, 0.1], (n, 4))
        request = np.stack([rng.choice([-0.3, 0.0, 0.3], n), rng.uniform(-0.05, 0.05, n), rng.uniform(-0.3, 0.3, n)], axis=1)
        d, tilt = rng.uniform(-0.5, 0.5, n), rng.uniform(-0.03, 0.03, n)
        moving = rng.random(n) > 0.1
        batch.observe(d, 0.002)
        got = batch.step(v, x0, request, 0.002, tilt, which=moving)
        batch.standstill(request[:, 1], 0.002, tilt, which=~moving)
        for i, a in enumerate(alone):
            a.observe(float(d[i]), 0.002)
            if moving[i]:
                ref = a.step(float(v[i]), x0[i], request[i], 0.002, float(tilt[i]))
                assert ref.tobytes() == got[i].tobytes()
            else:
                a.standstill(float(request[i, 1]), 0.002, float(tilt[i]))
        status = batch.status
        outside_seen += int(np.sum(~status.admissible))
        for i, a in enumerate(alone):
            s = a.status
            assert (s.speed_limit_mps, s.predicted_roll_rad, s.predicted_yaw_rate_rps, s.admissible, s.steer_limit_rad) == (
                status.speed_limit_mps[i], status.predicted_roll_rad[i], status.predicted_yaw_rate_rps[i],
                status.admissible[i], status.steer_limit_rad[i])
            assert a.v_applied.tobytes() == batch.v_applied[i].tobytes()
            assert s.limited == tuple(name for name, f in zip(LIMIT_NAMES, status.limited[i]) if f)
    assert outside_seen > 0  # the outside-the-set branches were taken
