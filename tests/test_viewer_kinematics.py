"""The viewer's pose conversion (numpy, from the state) matches MuJoCo's own kinematics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from twin.model import load_model
from twin.model_export import export_model
from web_panels.kinematics import Kinematics

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def _random_state(model, rng):
    joints = {}
    qpos = model.keyframe("home").qpos.copy()
    for j in range(model.njnt):
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        lo, hi = model.jnt_range[j] if model.jnt_limited[j] else (-np.pi, np.pi)
        q = rng.uniform(lo, hi)
        qpos[model.jnt_qposadr[j]] = q
        joints[model.joint(j).name] = float(q)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    pos = rng.uniform(-5, 5, 3)
    qpos[:3], qpos[3:7] = pos, quat
    return qpos, {"base": {"pos_m": pos.tolist(), "quat_wxyz": quat.tolist()}, "joints": joints}


def _same_rotation(q1, q2):
    return min(np.linalg.norm(q1 - q2), np.linalg.norm(q1 + q2))


@pytest.mark.parametrize("rider", [True, False])
def test_geom_poses_from_the_state_match_mujoco(rider):
    model = load_model(rider=rider, terrain="cable_ramp")
    data = mujoco.MjData(model)
    kin = Kinematics(export_model(model))
    rng = np.random.default_rng(7)
    for _ in range(6):
        qpos, state = _random_state(model, rng)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        gpos, gquat = kin.geom_poses(state)
        assert np.max(np.abs(gpos - data.geom_xpos)) < 1e-9
        for g in range(model.ngeom):
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, data.geom_xmat[g])
            assert _same_rotation(gquat[g], q) < 1e-7, model.geom(g).name


def test_center_of_mass_matches_mujoco():
    model = load_model()
    data = mujoco.MjData(model)
    kin = Kinematics(export_model(model))
    qpos, state = _random_state(model, np.random.default_rng(2))
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    assert np.allclose(kin.center_of_mass(state), data.subtree_com[0], atol=1e-9)
