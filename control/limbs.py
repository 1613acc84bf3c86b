"""The limbs and the neck of a robot or a batch: CPG, gait, toe trajectories, clearance and IK.

Paper Sec. III (Fig. control_scheme's right half), at `gait.limb_rate_hz` on average. Each value
is a float for one robot or an array over N robots (control/arrays.py); a batch's robots tick
together, so they share one limb clock.
"""

from __future__ import annotations

from control import clearance, neck
from control.arrays import batch_namespace
from control.config import FORELIMBS, LIMBS, ControlConfig, RobotGeometry
from control.cpg import GAITS, STOP, Cpg
from control.ik import LevenbergMarquardtIK
from control.trajectory import in_stance, stance_fraction, toe_target

NECK_JOINTS = ("neck_yaw", "neck_pitch")
LIMB_JOINTS = {  # the joint names of each limb, root to foot: the one list (twin/sensors.py reads it)
    "LF": ("lf_shoulder", "lf_elbow", "lf_foot"),
    "RF": ("rf_shoulder", "rf_elbow", "rf_foot"),
    "LH": ("lh_hip", "lh_knee"),
    "RH": ("rh_hip", "rh_knee"),
}
JOINTS = tuple(n for j in LIMBS for n in LIMB_JOINTS[j]) + NECK_JOINTS  # every commanded joint, in one order
SUPPORT_BLEND_S = 0.5  # blend time into and out of the support posture (ours)
PHASE_MOVING_RPS = 0.5  # a limb phase rate below which the feet come down in proportion (ours)


class Limbs:
    """The limb and neck commands (paper Secs. III-A to III-C).

    Attributes: cpg (control/cpg.py); support_blend in [0, 1], 1 in the support posture;
    q_limb_rad the IK's joint angles by limb, root to foot; neck_rad [yaw, pitch]; each value a
    float, or an array over the batch's N robots.
    """

    def __init__(self, geometry: RobotGeometry, config: ControlConfig, n: int | None = None) -> None:
        self.geometry, self.config, self.n = geometry, config, n
        self.xp = batch_namespace(n)
        tc = config.trajectory  # each limb's stance fraction follows from its stroke (trajectory.stance_fraction)
        self.duty_by_limb = {
            j: stance_fraction(tc.w_traj_fore_m if j in FORELIMBS else tc.w_traj_hind_m, config.gait.pi_over_w_traj_per_m)
            for j in LIMBS
        }
        self.ik = {
            j: LevenbergMarquardtIK(geometry.forelimb if j in FORELIMBS else geometry.hindlimb, track_pitch=j in FORELIMBS)
            for j in LIMBS
        }
        self.reset()

    def reset(self, joint_pos_rad: dict | None = None) -> None:
        """Back to rest in the pose joint_pos_rad (by joint name), or the middle of each joint's
        range; that pose is also the fallen mode's rest pose (rest)."""
        xp, n = self.xp, self.n
        self.cpg = Cpg(self.config.gait, n)
        self.clock_s = 0.0  # the limb clock's remainder
        self.elapsed_s = 0.0  # the true time since the last limb tick
        self.support_blend = xp.full(n, 0.0)
        self.q_limb_rad = {}
        for j in LIMBS:
            ik = self.ik[j]
            mid = 0.5 * (ik.lower + ik.upper)
            q0 = [joint_pos_rad[name] for name in LIMB_JOINTS[j]] if joint_pos_rad is not None else [xp.full(n, float(v)) for v in mid]
            self.q_limb_rad[j] = [xp.clip(v, lo, hi) for v, lo, hi in zip(q0, ik._lo, ik._hi)]
        self.neck_rad = [xp.full(n, 0.0), xp.full(n, 0.0)]
        self._rest = {j: list(q) for j, q in self.q_limb_rad.items()}

    def rest(self, which=True) -> None:
        """The robots in `which` (all by default): limbs back to the rest pose, the neck straight."""
        xp = self.xp
        for j in LIMBS:
            self.q_limb_rad[j] = [xp.where(which, r, q) for r, q in zip(self._rest[j], self.q_limb_rad[j])]
        self.neck_rad = [xp.where(which, 0.0, v) for v in self.neck_rad]

    def step(self, dt_s: float, v_ox_mps, roll_rad, yaw_rate_rps, support, which=True) -> bool:
        """Advance the limb clock by dt_s; at a limb tick, the new commands for the robots in `which`
        (a batch's others keep theirs). Returns whether it ticked."""
        c = self.config
        # Limbs at limb_rate_hz on average: the clock carries the remainder, h is the true elapsed time.
        self.clock_s += dt_s
        self.elapsed_s += dt_s
        period = 1.0 / c.gait.limb_rate_hz
        if self.clock_s + 1e-12 < period:
            return False
        h = self.elapsed_s
        self.clock_s -= period
        self.elapsed_s = 0.0
        if which is not True:
            return self._masked_step(h, v_ox_mps, roll_rad, yaw_rate_rps, support, which)
        self._tick(h, v_ox_mps, roll_rad, yaw_rate_rps, support)
        return True

    def _masked_step(self, h, v_ox_mps, roll_rad, yaw_rate_rps, support, which) -> bool:
        xp, cpg, sel = self.xp, self.cpg, self.cpg.selector
        keep = lambda new, old: xp.where(which, new, old)  # noqa: E731
        old = (cpg.theta_cpg_rad, dict(cpg.theta_rad), dict(cpg.theta_d_rad), dict(cpg.phase_rate_rps), sel.gait,
               sel._candidate, sel._candidate_s, self.support_blend, {j: list(q) for j, q in self.q_limb_rad.items()}, list(self.neck_rad))
        self._tick(h, v_ox_mps, roll_rad, yaw_rate_rps, support)
        cpg.theta_cpg_rad = keep(cpg.theta_cpg_rad, old[0])
        for j in LIMBS:
            cpg.theta_rad[j], cpg.theta_d_rad[j] = keep(cpg.theta_rad[j], old[1][j]), keep(cpg.theta_d_rad[j], old[2][j])
            cpg.phase_rate_rps[j] = keep(cpg.phase_rate_rps[j], old[3][j])
            self.q_limb_rad[j] = [keep(q, q0) for q, q0 in zip(self.q_limb_rad[j], old[8][j])]
        sel.gait, sel._candidate, sel._candidate_s = keep(sel.gait, old[4]), keep(sel._candidate, old[5]), keep(sel._candidate_s, old[6])
        self.support_blend = keep(self.support_blend, old[7])
        self.neck_rad = [keep(v, v0) for v, v0 in zip(self.neck_rad, old[9])]
        return True

    def _tick(self, h: float, v_ox_mps, roll_rad, yaw_rate_rps, support) -> None:
        """One limb tick, h after the last, for every robot."""
        c, g, xp = self.config, self.geometry, self.xp
        cpg = self.cpg
        cpg.step(v_ox_mps, h)
        b = self.support_blend = self.support_blend + (xp.where(support, 1.0, 0.0) - self.support_blend) * min(1.0, h / SUPPORT_BLEND_S)
        blend = xp.where(b > 1e-3, b, 0.0)  # exactly 0: the stepping targets as they are
        tc = c.trajectory
        for j in LIMBS:
            fore = j in FORELIMBS
            depth = clearance.ground_clearance_depth(j, g.l_h_m[j], g.l_w_m, roll_rad, tc.l_clr_m)
            # The servo lags a moving target (TrajectoryConfig.servo_lead_s): aim where the toe is due then.
            theta_lead = cpg.theta_rad[j] + cpg.phase_rate_rps[j] * tc.servo_lead_s
            target = toe_target(theta_lead, depth, fore, tc, self.duty_by_limb[j])
            # When the limb phases stand still (stop gait converged) the feet come down.
            moving = xp.minimum(1.0, xp.abs(cpg.phase_rate_rps[j]) / PHASE_MOVING_RPS)
            z = -depth + (target.z_m + depth) * moving
            x, pitch = target.x_m, target.pitch_rad * moving
            # The support posture: feet down under the stroke's centre, blended in and out.
            if xp.any(blend > 0.0):
                xs = tc.x_center_fore_m if fore else tc.x_center_hind_m
                zs = -(depth + tc.support_depth_extra_m)
                x, z, pitch = (1 - blend) * x + blend * xs, (1 - blend) * z + blend * zs, (1 - blend) * pitch
            # One warm-started LM iteration per limb tick: the target moves a few mm per tick.
            self.q_limb_rad[j] = self.ik[j].solve_list(self.q_limb_rad[j], (x, z), pitch, iterations=1)
        self.neck_rad = [neck.neck_yaw(yaw_rate_rps, c.neck.yaw_gain_s, c.neck.yaw_limit_rad),
                         neck.neck_pitch(cpg.theta_cpg_rad, c.neck.g_neck_rad)]

    def rest_targets(self) -> list:
        """The fallen mode's targets in JOINTS order: the rest pose, the neck straight."""
        return [v for j in LIMBS for v in self._rest[j]] + [0.0 * v for v in self.neck_rad]

    def targets(self) -> list:
        """Every joint's target in JOINTS order (floats, or arrays over the batch)."""
        return [v for j in LIMBS for v in self.q_limb_rad[j]] + self.neck_rad

    def stance(self, limb: str):
        """Whether the limb is in its stance phase."""
        return in_stance(self.cpg.theta_rad[limb], self.duty_by_limb[limb])

    def gait_name(self) -> str:
        """The gait of a lone robot (a batch's: GAITS[k] for each index)."""
        return GAITS[int(self.cpg.gait)]

    def stepping(self):
        """The gait is not stop (the fore-aft perturbation acts, Sec. III-D)."""
        return self.cpg.gait != STOP
