"""The controller's RobotGeometry, read from the compiled model (via Table I)."""

from __future__ import annotations

import mujoco

from control.config import PlanarChain, RobotGeometry
from twin.model.table1 import TableI, table1


def _xz(vec) -> tuple[float, float]:
    return (float(vec[0]), float(vec[2]))


def _chain(model: mujoco.MjModel, bodies: tuple, joints: tuple, toe_site: str) -> PlanarChain:
    """Link vectors from each joint's body to the next, the last to the toe site."""
    links = [_xz(model.body(b).pos) for b in bodies[1:]]
    links.append(_xz(model.site(toe_site).pos))
    lower = tuple(float(model.joint(j).range[0]) for j in joints)
    upper = tuple(float(model.joint(j).range[1]) for j in joints)
    return PlanarChain(links_m=tuple(links), lower_rad=lower, upper_rad=upper)


def robot_geometry(model: mujoco.MjModel, table: TableI | None = None) -> RobotGeometry:
    """Everything the controller needs to know of this model; one source of truth."""
    t = table or table1(model)
    fore = _chain(model, ("lf_upper", "lf_lower", "lf_foot"), ("lf_shoulder", "lf_elbow", "lf_foot"), "lf_toe")
    hind = _chain(model, ("lh_thigh", "lh_shank"), ("lh_hip", "lh_knee"), "lh_toe")
    return RobotGeometry(
        m_kg=t.m_kg,
        h_m=t.h_m,
        l_eq_m=t.l_eq_m,
        omega_rps=t.omega_rps,
        l_m=t.l_m,
        l_f_m=t.l_f_m,
        r_r_m=t.r_r_m,
        l_h_m=dict(t.l_h_m),
        l_w_m=t.l_w_m,
        forelimb=fore,
        hindlimb=hind,
        m_lateral_rear_kg=t.m_lateral_rear_kg,
        m_forward_kg=t.m_forward_kg,
        outrigger_rad=t.outrigger_angle_rad,
        imu_height_m=_imu_height_m(model),
        imu_ahead_m=_imu_ahead_m(model, t),
        full_lean_d_mps2=_full_lean_d_mps2(model, t),
    )


def _imu_height_m(model: mujoco.MjModel) -> float:
    """The IMU site's height above the ground in the home keyframe (the wheels' contact line is on it)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
    mujoco.mj_kinematics(model, data)
    return float(data.site_xpos[model.site("imu").id][2])


def _imu_ahead_m(model: mujoco.MjModel, t: TableI) -> float:
    """The IMU site ahead of the CoG (the point O whose lateral velocity V_oy the estimator is given), along x."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
    mujoco.mj_kinematics(model, data)
    x_cog = float(data.xpos[model.body("front_wheel").id][0]) - t.l_f_m
    return float(data.site_xpos[model.site("imu").id][0]) - x_cog


def _full_lean_d_mps2(model: mujoco.MjModel, t: TableI) -> float:
    """The running model's d of the rider's full lean held still (RobotGeometry.full_lean_d_mps2).

    A CoG shifted dy sideways at height h tilts the pendulum's weight by dy / h: in Eq.
    (state_eq_run) that is d = omega^2 l_eq dy / h = g dy / h. The lean joint goes to its range's
    end from the home keyframe.
    """
    if not t.rider_present:
        return 0.0
    data = mujoco.MjData(model)
    lean = model.joint("rider_lean")
    shifts = []
    for angle in (0.0, float(lean.range[1])):
        mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
        data.qpos[lean.qposadr[0]] = angle
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        shifts.append(float(data.subtree_com[0][1]))
    return t.g_mps2 * abs(shifts[1] - shifts[0]) / t.h_m
