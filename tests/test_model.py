"""The MuJoCo model: compiles, steps cleanly, and is what the foundation issue specifies."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from twin.model import load_model, table1
from twin.model.loader import MODEL_DIR

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

VARIANTS = [pytest.param(True, id="rider"), pytest.param(False, id="riderless")]


@pytest.mark.parametrize("rider", VARIANTS)
@pytest.mark.parametrize("terrain", ["flat", "cable_ramp"])
def test_scene_steps_2s_under_random_controls_without_warnings(rider, terrain):
    model = load_model(rider=rider, terrain=terrain)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    for step in range(2000):
        if step % 50 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [(i, w.number) for i, w in enumerate(data.warning)]
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))


def test_joint_ranges_are_compiled_in_radians():
    model = load_model()
    rng = {model.joint(i).name: model.jnt_range[i] for i in range(model.njnt)}
    assert rng["rear_steer"] == pytest.approx([-math.pi / 2, math.pi / 2], abs=1e-6)
    assert max(abs(rng["front_steer"][0]), abs(rng["front_steer"][1])) <= 0.35
    assert rng["front_steer"][1] > 0.2  # degrees would compile to ~0.005 rad
    for name in ("lf_shoulder", "lf_elbow", "lh_hip", "lh_knee", "neck_pitch"):
        assert rng[name][1] - rng[name][0] > 0.5, name


def _hinges_under(model, body_name):
    root = model.body(body_name).id
    names = []
    for j in range(model.njnt):
        b = model.jnt_bodyid[j]
        while b not in (0, root):
            b = model.body_parentid[b]
        if b == root and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            names.append(model.joint(j).name)
    return names


def test_dof_counts_per_limb_and_neck():
    model = load_model()
    assert _hinges_under(model, "lf_upper") == ["lf_shoulder", "lf_elbow", "lf_foot"]
    assert _hinges_under(model, "rf_upper") == ["rf_shoulder", "rf_elbow", "rf_foot"]
    assert _hinges_under(model, "lh_thigh") == ["lh_hip", "lh_knee"]
    assert _hinges_under(model, "rh_thigh") == ["rh_hip", "rh_knee"]
    assert _hinges_under(model, "neck") == ["neck_yaw", "neck_pitch"]
    for limb_joint in ("lf_shoulder", "lf_elbow", "lf_foot", "lh_hip", "lh_knee"):
        assert np.allclose(model.jnt_axis[model.joint(limb_joint).id], [0, 1, 0]), "sagittal joints"
    assert model.jnt_type[model.joint("root").id] == mujoco.mjtJoint.mjJNT_FREE


def test_every_driven_joint_has_an_actuator_with_a_torque_limit():
    model = load_model()
    driven = [model.joint(model.actuator_trnid[a, 0]).name for a in range(model.nu)]
    for name in ("front_steer", "rear_steer", "rear_wheel", "lf_shoulder", "rf_foot",
                 "rh_knee", "neck_yaw", "neck_pitch", "rider_lean"):
        assert name in driven
        assert model.actuator(name).name == name
    for a in range(model.nu):
        force = model.actuator_forcerange[a] if model.actuator_forcelimited[a] else model.actuator_ctrlrange[a]
        assert 0 < abs(force[1]) <= 1000, model.actuator(a).name
    assert "front_wheel" not in driven  # the front wheel rolls freely


def test_total_masses_robot_303kg_and_rider_configurable():
    assert load_model(rider=False).body_subtreemass[1] == pytest.approx(303.0, abs=0.01)
    assert load_model(rider=True).body_subtreemass[1] == pytest.approx(373.0, abs=0.01)
    heavy = load_model(rider=True, rider_mass_kg=95.0)
    assert heavy.body_subtreemass[heavy.body("rider").id] == pytest.approx(95.0, abs=1e-6)
    with pytest.raises(ValueError, match="rider_mass_kg"):
        load_model(rider_mass_kg=float("nan"))
    with pytest.raises(ValueError, match="terrain"):
        load_model(terrain="lava")


def test_robot_is_about_2_5_m_long():
    model = load_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
    mujoco.mj_forward(model, data)
    xs = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0 or model.geom(g).name.startswith("rider"):
            continue
        xs.append(data.geom_xpos[g][0] + model.geom_rbound[g] * np.array([-1, 1]))
    xs = np.concatenate(xs)
    # rbound over-estimates boxes, so allow a margin above 2.5 m.
    assert 2.4 <= xs.max() - xs.min() <= 2.9


def _roll_about_contact_line(model, data, qpos0, phi, pivot_z):
    data.qpos[:] = qpos0
    half = phi / 2
    data.qpos[3:7] = [math.cos(half), math.sin(half), 0.0, 0.0]
    # Rotate the base about the ground line (y = 0, z = pivot_z) instead of its origin.
    z0 = qpos0[2] - pivot_z
    data.qpos[1] = -z0 * math.sin(phi)
    data.qpos[2] = pivot_z + z0 * math.cos(phi)
    mujoco.mj_kinematics(model, data)


@pytest.mark.parametrize("rider", VARIANTS)
def test_outriggers_touch_at_0088_rad(rider):
    """Bisect the roll at which an outrigger reaches the floor, with MuJoCo's own distance."""
    model = load_model(rider=rider)
    data = mujoco.MjData(model)
    qpos0 = model.keyframe("home").qpos.copy()
    r_s = table1(model).r_s_m
    floor = model.geom("floor").id
    for side, sign in (("outrigger_left", 1.0), ("outrigger_right", -1.0)):
        g = model.geom(side).id
        lo, hi = 0.0, 0.2
        for _ in range(40):
            mid = (lo + hi) / 2
            # Positive roll lowers the -y side.
            _roll_about_contact_line(model, data, qpos0, -sign * mid, r_s)
            dist = mujoco.mj_geomDistance(model, data, g, floor, 1.0, None)
            lo, hi = (mid, hi) if dist > 0 else (lo, mid)
        assert lo == pytest.approx(0.088, abs=0.003), side
        assert table1(model).outrigger_angle_rad == pytest.approx(lo, abs=1e-3)


def test_keyframes_standing_and_riding():
    model = load_model()
    adr = model.joint("rear_steer").qposadr[0]
    assert model.keyframe("home").qpos[adr] == pytest.approx(math.pi / 2, abs=1e-6)
    assert model.keyframe("standing_minus").qpos[adr] == pytest.approx(-math.pi / 2, abs=1e-6)
    assert model.keyframe("riding").qpos[adr] == pytest.approx(0.0)
    riderless = load_model(rider=False)
    assert riderless.keyframe("home").qpos.shape == (riderless.nq,)


@pytest.mark.parametrize("rider", VARIANTS)
def test_table1_agrees_with_compiled_model(rider):
    model = load_model(rider=rider)
    t = table1(model)
    assert t.m_kg == pytest.approx(float(np.sum(model.body_mass)), rel=1e-12)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
    mujoco.mj_forward(model, data)
    # Recompute omega from MuJoCo's composite inertia about the CoG (mj_ cinert based).
    com = data.subtree_com[1]
    i_x = 0.0
    for b in range(1, model.nbody):
        ci = data.cinert[b]  # [3 rot inertia (xx,yy,zz,xy,xz,yz) about subtree com of world, 3 m*c, m]
        mass = ci[9]
        if mass == 0:
            continue
        c = ci[6:9] / mass  # body CoM relative to world subtree CoM (= data.subtree_com[0])
        p = c + data.subtree_com[0] - com
        ixx_about_origin = ci[0]
        i_x += ixx_about_origin - mass * (c[1] ** 2 + c[2] ** 2) + mass * (p[1] ** 2 + p[2] ** 2)
    h = com[2]
    omega = math.sqrt(9.81 / ((i_x + t.m_kg * h * h) / (t.m_kg * h)))
    assert t.i_x_kgm2 == pytest.approx(i_x, rel=1e-9)
    assert t.omega_rps == pytest.approx(omega, rel=1e-9)
    assert t.h_m == pytest.approx(h)
    assert t.l_f_m + t.l_r_m == pytest.approx(t.l_m)
    assert t.r_f_m == model.geom("front_tyre").size[0]
    assert t.r_s_m == pytest.approx(model.geom("rear_tyre").size[1] ** 2 / model.geom("rear_tyre").size[0])
    assert t.theta_cr_rad == pytest.approx(0.0)
    assert 0.0 < t.theta_cf_rad < 0.5


@pytest.mark.parametrize("rider", VARIANTS)
def test_pole_zero_speed_clears_the_limb_speed_limit(rider):
    t = table1(load_model(rider=rider))
    assert t.l_f_m * t.omega_rps >= 1.2 * 2.2


def test_tyres_are_thin_so_the_body_does_not_stand_up_by_itself():
    """With no control the robot must fall: the tyres give no passive lateral support."""
    model = load_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("riding").id)
    data.ctrl[:] = model.keyframe("riding").ctrl
    data.qvel[3] = 0.02  # a small initial roll rate
    for _ in range(3000):
        mujoco.mj_step(model, data)
    q = data.qpos[3:7]
    roll = math.atan2(2 * (q[0] * q[1] + q[2] * q[3]), 1 - 2 * (q[1] ** 2 + q[2] ** 2))
    assert abs(roll) >= 0.085  # resting on an outrigger


def test_model_readme_says_how_to_open_the_model_in_mujocos_viewer():
    text = (MODEL_DIR / "README.md").read_text()
    assert "python -m mujoco.viewer --mjcf=" in text
    for symbol in ("R_S", "L_f", "omega", "I_x", "theta_cf"):
        assert symbol in text


def test_model_readme_table_matches_the_table1_module():
    from twin.model.table1 import markdown_table

    text = (MODEL_DIR / "README.md").read_text()
    assert markdown_table(table1(load_model(rider=True)), table1(load_model(rider=False))) in text
