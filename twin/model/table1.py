"""Table I of the paper, computed from the compiled model (one source of truth).

Nothing in this module is a typed-in physical number: every value is read from
a compiled ``mujoco.MjModel`` in its ``home`` keyframe (standstill pose, rider
upright). The E2PMD-LIP reading used throughout (docs/MODEL.md):

    l_eq = (I_x + m h^2) / (m h),   omega = sqrt(g / l_eq),

i.e. the whole robot as a rigid pendulum rolling about the ground line through
the two tyre contacts, replaced by the simple pendulum with the same period.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from control.config import LIMBS  # one list of limbs
_LIMB_ROOT_BODY = {"LF": "lf_upper", "RF": "rf_upper", "LH": "lh_thigh", "RH": "rh_thigh"}


@dataclasses.dataclass(frozen=True)
class TableI:
    """The paper's Table I symbols with numbers filled in (SI units, rad).

    Attributes:
        m_kg: total mass m (robot, plus rider when present).
        h_m: CoG height above the ground h.
        i_x_kgm2: total roll inertia about the CoG, I_x.
        g_mps2: gravitational acceleration g.
        r_f_m, r_r_m: wheel radii R_f, R_r.
        r_s_m: tyre section radius at the contact R_S (= b^2 / R of the ellipsoid).
        theta_cf_rad, theta_cr_rad: caster angles (front, rear).
        l_m: wheelbase L (front contact to rear contact).
        l_f_m, l_r_m: front / rear contact to CoG, along x.
        l_eq_m: equivalent pendulum length of the E2PMD-LIP.
        omega_rps: E2PMD-LIP natural frequency omega.
        outrigger_angle_rad: roll at which an outrigger touches the ground.
        m_lateral_rear_kg: effective mass seen by a lateral force at the rear
            contact when the body turns about the front contact:
            I_z,front / L^2 + J_rear / R_r^2 (J: wheel spin inertia).
        m_forward_kg: effective mass seen by the drive along x: m + J_f/R_f^2 + J_r/R_r^2.
        l_h_m: per limb, height of the shoulder / hip above the ground (l_h_j).
        l_w_m: lateral offset of the shoulders / hips from the centre plane (l_w).
        rider_present: whether the rider is in the model.
    """

    m_kg: float
    h_m: float
    i_x_kgm2: float
    g_mps2: float
    r_f_m: float
    r_r_m: float
    r_s_m: float
    theta_cf_rad: float
    theta_cr_rad: float
    l_m: float
    l_f_m: float
    l_r_m: float
    l_eq_m: float
    omega_rps: float
    outrigger_angle_rad: float
    m_lateral_rear_kg: float
    m_forward_kg: float
    l_h_m: dict
    l_w_m: float
    rider_present: bool

    @property
    def pole_zero_speed_mps(self) -> float:
        """V_ox = L_f omega, where Eq. (K_P) has its pole-zero cancellation."""
        return self.l_f_m * self.omega_rps

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["pole_zero_speed_mps"] = self.pole_zero_speed_mps
        return d


def inertia_about(model: mujoco.MjModel, data: mujoco.MjData, root: int, point: np.ndarray, axis: int) -> float:
    """Inertia of body `root`'s subtree about the world axis `axis` (0 x, 1 y, 2 z) through a point, kg m^2."""
    others = [k for k in range(3) if k != axis]
    total = 0.0
    for b in _subtree(model, root):
        rot = data.ximat[b].reshape(3, 3)
        inertia_world = rot @ np.diag(model.body_inertia[b]) @ rot.T
        r = data.xipos[b] - point
        total += inertia_world[axis, axis] + model.body_mass[b] * sum(r[k] ** 2 for k in others)
    return float(total)


def roll_inertia_about(model: mujoco.MjModel, data: mujoco.MjData, root: int, point: np.ndarray) -> float:
    """Roll (x-axis) inertia about a point, kg m^2."""
    return inertia_about(model, data, root, point, 0)


def yaw_inertia_about(model: mujoco.MjModel, data: mujoco.MjData, root: int, point: np.ndarray) -> float:
    """Yaw (vertical-axis) inertia about a point, kg m^2."""
    return inertia_about(model, data, root, point, 2)


def _subtree(model: mujoco.MjModel, root: int) -> list:
    out = []
    for b in range(model.nbody):
        a = b
        while a not in (root, 0):
            a = model.body_parentid[a]
        if a == root:
            out.append(b)
    return out


def _spin_inertia(model: mujoco.MjModel, body: str) -> float:
    """Inertia of a wheel about its axle (the body's y axis, a principal axis here)."""
    return float(model.body_inertia[model.body(body).id][1])


def _tyre(model: mujoco.MjModel, name: str) -> tuple[float, float]:
    size = model.geom(name).size
    radius, half_width = float(size[0]), float(size[1])
    return radius, half_width**2 / radius


def outrigger_angle(model: mujoco.MjModel, data: mujoco.MjData, r_s_m: float) -> float:
    """Roll angle at which an outrigger sphere touches a flat floor, rad.

    The body rolls about the line through the tyre section centres (height R_S),
    so a sphere of radius r at lateral offset d and height z touches when
    (z - R_S) cos(phi) - d sin(phi) + R_S = r.
    """
    g = model.geom("outrigger_left")
    pos = data.geom_xpos[g.id]
    d, z, r = abs(float(pos[1])), float(pos[2]), float(g.size[0])
    a, b, c = z - r_s_m, d, r - r_s_m
    # a cos(phi) - b sin(phi) = c  ->  phi = atan2(a, b) - acos(c / hypot(a, b)) ... solved as:
    rho = math.hypot(a, b)
    return math.acos(c / rho) - math.atan2(b, a)


def table1(model: mujoco.MjModel) -> TableI:
    """Compute Table I from a compiled model in its ``home`` keyframe."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
    mujoco.mj_forward(model, data)
    torso = model.body("torso").id
    m = float(model.body_subtreemass[torso])
    com = data.subtree_com[torso].copy()
    h = float(com[2])
    i_x = roll_inertia_about(model, data, torso, com)
    g = float(np.linalg.norm(model.opt.gravity))
    r_f, r_s_f = _tyre(model, "front_tyre")
    r_r, r_s_r = _tyre(model, "rear_tyre")
    axis_f = model.jnt_axis[model.joint("front_steer").id]
    axis_r = model.jnt_axis[model.joint("rear_steer").id]
    theta_cf = math.atan2(-axis_f[0], axis_f[2]) + 0.0
    theta_cr = math.atan2(-axis_r[0], axis_r[2]) + 0.0  # +0.0 turns -0.0 into 0.0
    # Contacts lie under the wheel centres (ellipsoid tyres, wheels upright).
    x_front = float(data.xpos[model.body("front_wheel").id][0])
    x_rear = float(data.xpos[model.body("rear_wheel").id][0])
    l_eq = (i_x + m * h * h) / (m * h)
    omega = math.sqrt(g / l_eq)
    l_h = {j: float(data.xpos[model.body(_LIMB_ROOT_BODY[j]).id][2]) for j in LIMBS}
    front_contact = np.array([x_front, 0.0, 0.0])
    i_z_front = yaw_inertia_about(model, data, torso, front_contact)
    j_f, j_r = _spin_inertia(model, "front_wheel"), _spin_inertia(model, "rear_wheel")
    l = x_front - x_rear
    l_w = abs(float(data.xpos[model.body("lf_upper").id][1]))
    return TableI(
        m_kg=m,
        h_m=h,
        i_x_kgm2=i_x,
        g_mps2=g,
        r_f_m=r_f,
        r_r_m=r_r,
        r_s_m=r_s_r if abs(r_s_r - r_s_f) < 1e-12 else min(r_s_f, r_s_r),
        theta_cf_rad=theta_cf,
        theta_cr_rad=theta_cr,
        l_m=x_front - x_rear,
        l_f_m=x_front - float(com[0]),
        l_r_m=float(com[0]) - x_rear,
        l_eq_m=l_eq,
        omega_rps=omega,
        outrigger_angle_rad=outrigger_angle(model, data, r_s_r),
        m_lateral_rear_kg=i_z_front / l**2 + j_r / r_r**2,
        m_forward_kg=m + j_f / r_f**2 + j_r / r_r**2,
        l_h_m=l_h,
        l_w_m=l_w,
        rider_present=model.nbody > 0 and _has_body(model, "rider"),
    )


def _has_body(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0




# Why each value is what it is: printed beside the numbers by markdown_table().
REASONS = {
    "m_kg": "303 kg character weight (public figure); +70 kg default rider",
    "h_m": "high seat of the character; from the mass layout",
    "i_x_kgm2": "from every body's inertia (parallel-axis sum about the CoG)",
    "g_mps2": "MuJoCo option gravity",
    "r_f_m": "small wheels hidden in the exterior (paper, Sec. II)",
    "r_r_m": "same wheel as the front",
    "r_s_m": "ellipsoid tyre (R, b, R): R_S = b^2/R; thin so it gives no passive support",
    "theta_cf_rad": "front steering axis tilted back; trail R_f tan(theta_cf) = 0.03 m",
    "theta_cr_rad": "vertical rear steering axis (paper: theta_cr = 0)",
    "l_m": "wheelbase inside the 2.5 m body",
    "l_f_m": "long enough that L_f omega >= 1.2 x 2.2 m/s",
    "l_r_m": "rest of the wheelbase",
    "l_eq_m": "(I_x + m h^2)/(m h): equivalent LIP length",
    "omega_rps": "sqrt(g / l_eq): E2PMD-LIP natural frequency",
    "outrigger_angle_rad": "paper: outriggers keep abs(phi_b) <= 0.088 rad",
    "pole_zero_speed_mps": "L_f omega, Eq. (K_P) pole-zero cancellation; must exceed 2.2 m/s",
    "m_lateral_rear_kg": "I_z about the front contact / L^2 + J_r/R_r^2: maps u to the drive torque",
    "m_forward_kg": "m + wheel spin inertias / R^2: maps a forward acceleration to the drive torque",
}
SYMBOLS = {
    "m_kg": ("m", "kg"), "h_m": ("h", "m"), "i_x_kgm2": ("I_x", "kg m^2"), "g_mps2": ("g", "m/s^2"),
    "r_f_m": ("R_f", "m"), "r_r_m": ("R_r", "m"), "r_s_m": ("R_S", "m"), "theta_cf_rad": ("theta_cf", "rad"),
    "theta_cr_rad": ("theta_cr", "rad"), "l_m": ("L", "m"), "l_f_m": ("L_f", "m"), "l_r_m": ("L_r", "m"),
    "l_eq_m": ("l_eq", "m"), "omega_rps": ("omega", "rad/s"), "outrigger_angle_rad": ("phi_out", "rad"),
    "pole_zero_speed_mps": ("L_f omega", "m/s"),
    "m_lateral_rear_kg": ("m_y,rear", "kg"), "m_forward_kg": ("m_x", "kg"),
}


def markdown_table(with_rider: TableI, riderless: TableI) -> str:
    """Table I as markdown, with rider and riderless side by side (4 significant digits)."""
    a, b = with_rider.as_dict(), riderless.as_dict()
    lines = ["| symbol | unit | with rider | riderless | why |", "|---|---|---|---|---|"]
    for key, (sym, unit) in SYMBOLS.items():
        lines.append(f"| {sym} | {unit} | {a[key]:.4g} | {b[key]:.4g} | {REASONS[key]} |")
    return "\n".join(lines)


if __name__ == "__main__":
    from twin.model.loader import load_model

    print(markdown_table(table1(load_model(rider=True)), table1(load_model(rider=False))))
