"""The whole controller of the paper's Fig. control_scheme, wired from the parts.

Inputs are sensor values only (IMU, motor angles, rear wheel speed, grip-bar
sensors, the wireless controller); outputs are actuator commands. Balance runs
at every call (500 Hz in the twin); the limbs and neck at `gait.limb_rate_hz`.

One controller steps one robot (floats) or a batch of N (arrays with a leading robot axis,
control/arrays.py), through the same code: each mode's law runs for the robots in that mode
(a mask), and every state it changes is kept for the others.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from control import fore_aft, front_rear, inputs, locomotion, standstill
from control.closed_loop import delta_f_model_dot
from control.governor import Governor, GovernorStatus
from control.estimation import Estimate, estimate, ground_wheel_speed
from control.gains import GainSchedule, Gains, check_stable
from control.config import CONTROLLERS, LIMBS, LOCOMOTION_LAWS, ControlConfig, RobotGeometry, speed_limit_mps
from control.attitude import ComplementaryFilter
from control.road import RoadTilt
from control.limbs import JOINTS, Limbs
from control.arrays import FLOATS, batch_namespace, namespace
from control.mode import FALLEN, HALF_PI, LOCOMOTION, MODES, START, STANDSTILL, SUPPORT, TRANSITION, WAITS, ModeMachine
from control.transition import vectoring
from control.vef import VirtualExternalForce, v_by_model_dot


class Telemetry(NamedTuple):
    """The controller's values of the last tick (SI units), for the state and the plots."""

    roll_rad: float
    roll_rate_rps: float
    yaw_rate_rps: float
    p1y_m: float
    p1y_dot_mps: float
    p1yd_m: float
    v_ox_mps: float
    v_ry_mps: float
    v_by_mps: float
    v_byd_mps: float
    u_mps2: float
    tau_drive_nm: float
    tau_fore_aft_nm: float
    delta_f_cmd_rad: float
    delta_r_cmd_rad: float


class LawOutput(NamedTuple):
    """What a balance law decided this tick."""

    u_mps2: float
    v_byd_mps: float
    delta_f_rad: float
    p1yd_m: float
    tau_nm: float


@dataclasses.dataclass
class Sensors:
    """What the robot measures (paper Fig. mecha_des): one robot's (floats, 1-D vectors) or a
    batch's (arrays with a leading robot axis).

    Attributes:
        imu_quat_wxyz: body orientation from the IMU.
        imu_gyro_rps: body angular velocity in the body frame, rad/s.
        front_steer_rad, rear_steer_rad: steering motor angles delta_f, delta_r.
        rear_wheel_rps: rear wheel rolling speed omega_r (+ rolls forward).
        joint_pos_rad: limb and neck motor angles by joint name.
        grip_steer: grip-bar steering torque (strain gauges), normalised [-1, 1], + to the left.
        grip_pull: grip-bar position sensor, normalised [-1, 1], + pulled (drive), - pushed (brake).
    """

    imu_quat_wxyz: np.ndarray
    imu_gyro_rps: np.ndarray
    front_steer_rad: float
    rear_steer_rad: float
    rear_wheel_rps: float
    joint_pos_rad: dict
    grip_steer: float = 0.0
    grip_pull: float = 0.0
    imu_accel_mps2: tuple | None = None  # specific force in the body frame (m/s^2), when the IMU has an accelerometer


@dataclasses.dataclass
class RemoteCommand:
    """The wireless controller (riderless demos): P1yd in m, throttle and steer in [-1, 1] (per robot in a batch)."""

    p1yd_m: float = 0.0
    throttle: float = 0.0
    steer: float = 0.0
    enabled: bool = False


@dataclasses.dataclass
class Commands:
    front_steer_rad: float
    rear_steer_rad: float
    rear_wheel_torque_nm: float
    joint_targets_rad: dict


class Controller:
    """The paper's controller for one robot, or for a batch of n robots (n None: one, in floats).
    See control/README.md for the equation map."""

    def __init__(self, geometry: RobotGeometry, config: ControlConfig = ControlConfig(), rider_present=True,
                 n: int | None = None):
        self.geometry = geometry
        self.config = config
        self.n = n
        self.xp = batch_namespace(n)
        self.rider_present = rider_present if n is None else np.broadcast_to(np.asarray(rider_present, dtype=bool), (n,))
        # The fastest a wheel on the ground changes its speed (ModeConfig.ground_wheel_accel_margin).
        self.ground_accel_max_rps2 = (config.mode.ground_wheel_accel_margin * config.drive.tau_drive_max_nm
                                      / (geometry.m_lateral_rear_kg * geometry.r_r_m**2))
        self.torque_per_accel = standstill.lateral_torque_per_accel(geometry.m_lateral_rear_kg, geometry.r_r_m, geometry.l_m, geometry.l_f_m)
        self.v_limit_mps = speed_limit_mps(geometry, config.balance)
        if config.controller not in CONTROLLERS:
            raise ValueError(f"controller must be one of {list(CONTROLLERS)}, got {config.controller!r}")
        self.protected = config.controller == "protected"
        self.mode_config = config.mode  # the same mode machine in both controllers (the paper's gap, filled)
        # The protection layer (control/governor.py): the protected controller only.
        self.governor = Governor(
            geometry.omega_rps, geometry.l_m, geometry.l_f_m, geometry.l_eq_m,
            (config.balance.lambda1, config.balance.lambda2), config.governor.lean_set_share * geometry.lean_set_d_mps2,
            geometry.outrigger_rad,
            config.drive.front_steer_max_rad, self.v_limit_mps, config.balance.steer_rate_max_rps, config.governor, n=n,
        ) if self.protected else None
        self._status = GovernorStatus(geometry.outrigger_rad, config.drive.front_steer_max_rad)
        if config.attitude_source not in ("imu", "estimator"):
            raise ValueError(f"attitude_source must be 'imu' or 'estimator', got {config.attitude_source!r}")
        if config.locomotion_law not in LOCOMOTION_LAWS:
            raise ValueError(f"locomotion_law must be one of {list(LOCOMOTION_LAWS)}, got {config.locomotion_law!r}")
        if config.locomotion_law == "front_rear" and not self.protected:
            raise ValueError("locomotion_law 'front_rear' runs with the protected controller only")
        if config.locomotion_law == "front_rear" and n is not None:
            raise ValueError("locomotion_law 'front_rear' runs for one robot, not a batch")
        cf = config.front_rear
        self.front_rear = front_rear.FrontRearBalance(  # its gain table only when the law is chosen
            front_rear.GainTable(geometry.omega_rps, geometry.l_m, geometry.l_f_m, cf) if config.locomotion_law == "front_rear" else None,
            config.drive.front_steer_max_rad, cf.front_steer_rate_max_rps, cf.integral_max_ms)
        self._p1y_target_m = 0.0
        self._fr_active = False
        self.gain_schedule = GainSchedule(Gains.from_config(config))  # live tuning (control/gains.py)
        self._applied_gains: Gains | None = None
        self.limbs = Limbs(geometry, config, n)
        self.reset()
        self._apply_gains(self.gain_schedule.current)  # k_xi, the poles and the VEF's gains

    # -- state ---------------------------------------------------------------------------
    def reset(self, standstill_sign=1.0, joint_pos_rad: dict | None = None) -> None:
        """Back to standstill. joint_pos_rad: the limbs' measured angles by joint name (the rest pose)."""
        c, n, xp = self.config, self.n, self.xp
        zero = xp.full(n, 0.0)
        self.modes = ModeMachine(self.mode_config, standstill_sign, n)
        g = self.gain_schedule.current
        self.vef = VirtualExternalForce(g.k_dob, g.k_vef, zero, zero, zero)
        if self.governor is not None:
            self.governor.reset()
        self.rear_steer_target_rad = self.modes.standstill_sign * HALF_PI
        self.prev_wheel_rps = None  # the last tick's omega_r and delta_r (None: no tick yet)
        self.wheel_accel_rps2 = zero
        self.prev_rear_steer_rad = None
        self.rear_steer_rate_rps = zero  # delta_r_dot from the steer's sensor, filtered as omega_r_dot
        self.ground_wheel_rps = None  # estimation.ground_wheel_speed
        self.at_clamp = xp.full(n, False)  # the rear steer at its clamp with the law pushing into it (this tick)
        self.remote_throttle = zero  # the remote's throttle as ramped (_ramped_remote)
        self.delta_f_rad = zero  # the front steer commanded last tick, and its rate
        self.delta_f_rate_rps = zero
        self._alpha_dt, self._alpha = None, 0.0
        # The limbs from the pose the robot was reset in, which is also the fallen mode's rest pose.
        self.limbs.reset(joint_pos_rad)
        self._update_joint_targets()
        self._t = None
        self.attitude = ComplementaryFilter(self.config.attitude_filter_s, imu_height_m=self.geometry.imu_height_m)
        self.road = RoadTilt(self.config.road, n)  # the cross slope from the pitch (control/road.py): the governor's roll bound
        self._road_quiet_s = zero  # how long the pitch has measured the road (_pitch_measures_the_road)
        self.roll_est_rad = None
        self._p1yd_applied = zero
        self.support_x_m = zero  # the support's displacement at standstill (standstill.support_feedback)
        self.standing_turn_rps = zero  # the standing turn's yaw-rate request as ramped (_standing_turn)
        self._x_before_turn_m = xp.full(n, math.nan)  # X_s when the standing turn began (NaN: no turn; _support_feedback)
        self.tau_fore_aft_nm = zero

    @property
    def mode(self):
        """The mode: its name for one robot, indices into control.mode.MODES for a batch."""
        return MODES[self.modes.mode] if self.n is None else self.modes.mode

    # -- live gains (control/gains.py) ------------------------------------------------------
    def set_gains(self, **changes) -> Gains:
        """Check a (partial) set of gains against the closed loop and ramp to it over 1 s.
        Raises UnstableGains (a ValueError naming the speed and eigenvalue) and changes nothing."""
        g = self.geometry
        target = self.gain_schedule.target.replace(**changes)
        check_stable(target, g.omega_rps, g.l_m, g.l_f_m)
        self.gain_schedule.set_target(target)
        return target

    def reset_gains(self) -> Gains:
        self.gain_schedule.set_target(self.gain_schedule.default)
        return self.gain_schedule.default

    def _apply_gains(self, gains: Gains) -> None:
        g = self.geometry
        self.k_xi = standstill.k_xi_for_dcm_pole(g.omega_rps, gains.standstill_pole)
        self.lambdas = gains.locomotion_poles
        # The governor's sets are rebuilt for the gains a ramp ends at (not for every step of it), and
        # only when they differ from those it was built for (not at construction: it was just built).
        roll_limit = gains.envelope_margin * g.outrigger_rad
        gov = self.governor
        if (gov is not None and gains == self.gain_schedule.target
                and (tuple(gains.locomotion_poles) != gov.lambdas or roll_limit != gov.roll_limit_rad)):
            gov.set_gains(gains.locomotion_poles, roll_limit)
        self.vef.k_dob_per_s, self.vef.k_vef_per_s = gains.k_dob, gains.k_vef
        self._applied_gains = gains

    # -- one control tick ------------------------------------------------------------------
    def step(self, s: Sensors, remote: RemoteCommand, dt_s: float, support_requested=False) -> Commands:
        """One tick, in stages: gains, estimate, arbitrate inputs, mode, balance law, limbs."""
        xp = self.xp
        gains_now = self.gain_schedule.step(dt_s)
        if gains_now is not self._applied_gains:
            self._apply_gains(gains_now)
        att = self._attitude(s, dt_s)
        # The estimator's attitude from the gyro and the accelerometer only (the IMU's own attitude
        # output only when asked for, for comparison).
        use_estimate = self.config.attitude_source == "estimator" and att is not None
        e = estimate(s, self.geometry, att if use_estimate else None)
        if self.protected and att is not None:
            on = (self.modes.mode != SUPPORT) & (self.modes.mode != FALLEN)
            # The pitch measures the road once it has done so for the attitude filter's time constant:
            # an error taken on outside (a swing, a crawl on the clamp) decays over that time.
            quiet_s = xp.where(self._pitch_measures_the_road(s), self._road_quiet_s + dt_s, 0.0)
            self._road_quiet_s = xp.where(on, quiet_s, self._road_quiet_s)
            self.road.step(e.yaw_rate_rps, att[1], dt_s, which=on, measures=self._road_quiet_s >= self.config.attitude_filter_s)
        self._filter_wheel_accel(e.omega_r_rps, e.delta_r_rad, dt_s)
        self.ground_wheel_rps = ground_wheel_speed(self.ground_wheel_rps, e.omega_r_rps, dt_s, self.ground_accel_max_rps2)
        d = inputs.arbitrate(s.grip_pull, s.grip_steer, self._ramped_remote(remote, dt_s), self.rider_present,
                             e.v_ox_mps, self.config.drive, self.config.mode.throttle_start)
        mode = self._mode(e, d, support_requested)
        fallen, running = mode == FALLEN, mode == LOCOMOTION
        standing = xp.logical_not(fallen | running)
        laws = []
        if xp.any(running):
            laws.append((running, self._locomotion(e, d, s.front_steer_rad, dt_s, running)))
        if xp.any(standing):
            laws.append((standing, self._standstill_or_transition(e, d, mode, dt_s, standing)))
        law = _merge(xp, laws, fallen)
        if xp.any(fallen):
            self._fallen_step(fallen)
        self._p1yd_applied = xp.where(fallen, self._p1yd_applied, law.p1yd_m)
        # The limbs of the robots still up (a lone fallen robot's stay at rest).
        if self.n is not None or not fallen:
            if self.limbs.step(dt_s, e.v_ox_mps, e.roll_rad, e.yaw_rate_rps, mode == SUPPORT, True if self.n is None else ~fallen):
                self._update_joint_targets()
        self._t = Telemetry(e.roll_rad, e.roll_rate_rps, e.yaw_rate_rps, e.p1y_m, e.p1y_dot_mps, xp.where(fallen, self._p1yd_applied, law.p1yd_m),
                            e.v_ox_mps, e.v_ry_mps, e.v_by_mps, law.v_byd_mps, law.u_mps2, law.tau_nm, self.tau_fore_aft_nm,
                            law.delta_f_rad, self.rear_steer_target_rad)
        return Commands(law.delta_f_rad, self.rear_steer_target_rad, law.tau_nm, self._joint_targets)

    # -- stages ---------------------------------------------------------------------------
    def _mode(self, e: Estimate, d: inputs.Demand, support_requested):
        """The mode machine (control/mode.py), and what a mode change resets."""
        xp, g, mc = self.xp, self.geometry, self.mode_config
        prev_mode = self.modes.mode
        fallen = self.modes.has_fallen(e.roll_rad, e.roll_rate_rps, g.omega_rps)
        dcm_m = xp.maximum(abs(e.p1y_m), abs(e.p1y_m + e.p1y_dot_mps / g.omega_rps))
        upright = dcm_m < mc.start_dcm_max_m
        # A standing turn not yet run out is not still: a start waits until the turn has stopped.
        turning = xp.logical_not(self._x_before_turn_m != self._x_before_turn_m)  # not NaN
        still = (abs(e.yaw_rate_rps) < mc.start_yaw_rate_max_rps) & xp.logical_not(turning)
        settled = (dcm_m < mc.start_abort_margin * mc.start_dcm_max_m) & (abs(e.yaw_rate_rps) < mc.start_abort_margin * mc.start_yaw_rate_max_rps)
        v_ox_ground = locomotion.v_ox(g.r_r_m, self._ground_omega(e), e.delta_r_rad)
        mode = self.modes.update(d.wants_motion, v_ox_ground, e.delta_r_rad, support_requested,
                                 feet_down=self.limbs.support_blend > 0.02, fallen=fallen, upright=upright, still=still,
                                 settled=settled)
        alive = mode != FALLEN
        self.support_x_m = xp.where(alive & (mode != STANDSTILL) & (mode != SUPPORT), 0.0, self.support_x_m)
        left = alive & (mode != STANDSTILL)
        self.standing_turn_rps = xp.where(left, 0.0, self.standing_turn_rps)
        self._x_before_turn_m = xp.where(left, math.nan, self._x_before_turn_m)
        entered = alive & (mode == LOCOMOTION) & (prev_mode != LOCOMOTION)
        if xp.any(entered):
            self.vef.reset(e.v_by_mps, entered)
            self._fr_active = xp.where(entered, False, self._fr_active)  # the front-and-rear law starts afresh
            self.rear_steer_target_rad = xp.where(entered, e.delta_r_rad, self.rear_steer_target_rad)
        return mode

    def _locomotion(self, e: Estimate, d: inputs.Demand, front_steer_rad, dt_s: float, which=True) -> "LawOutput":
        """Eqs. (u_run), (K_P), the VEF of Eq. (V_by_DOB) and the steering-rate law; the governor's
        references. For the robots in `which` (in locomotion)."""
        xp, g, c, gov = self.xp, self.geometry, self.config, self.governor
        p1y, v_ox, v_ry, v_by = e.p1y_m, e.v_ox_mps, e.v_ry_mps, e.v_by_mps
        v_ox_gain = xp.clip(v_ox, 0.0, self.v_limit_mps)
        gains = locomotion.running_gains(g.omega_rps, v_ox_gain, g.l_m, g.l_f_m, *self.lambdas)
        v_byd_vef = 0.0 * v_ox
        if c.vef_enabled:
            model_dot = v_by_model_dot(g.omega_rps, p1y, self._p1yd_applied, v_ox, g.l_m, v_ry)
            if self.protected:
                # delta_f fed into the observer's model (control/closed_loop.py): the VEF then adapts to the
                # rider's weight shift and to real disturbances, not to the rider's own steering.
                model_dot = model_dot + delta_f_model_dot(v_ox, g.l_m, g.l_f_m, front_steer_rad, self.delta_f_rate_rps)
            v_byd_vef = self.vef.step(v_by, model_dot, dt_s, which)
        if c.locomotion_law == "front_rear" and self._front_rear_active(e):
            return self._locomotion_front_rear(e, d, dt_s)
        v_limit = self.v_limit_mps
        if self.protected:
            if c.vef_enabled:  # the observer's disturbance less what P1yd accounts for (Eq. (V_by_DOB))
                gov.observe(-self.vef.v_by_dob_mps2 - g.omega_rps**2 * self._p1yd_applied, dt_s, which)
            request = _stack([xp.clip(d.steer, -1.0, 1.0) * c.drive.front_steer_max_rad, d.p1yd_request_m, v_byd_vef])
            x0 = _stack([p1y, v_by, v_ry, front_steer_rad])
            refs = gov.step(v_ox, x0, request, dt_s, self.road.bound_tilt_rad, which)
            delta_f, p1yd, v_byd = (float(r) for r in refs) if self.n is None else (refs[:, 0], refs[:, 1], refs[:, 2])
            if c.vef_enabled:  # the VEF saturates at what the governor allows (no wind-up)
                self.vef.v_byd_mps = xp.where(which, v_byd, self.vef.v_byd_mps)
            v_limit = xp.minimum(v_limit, gov.speed_limit_mps)
        else:  # the paper's inputs as they come
            delta_f, p1yd, v_byd = inputs.front_steer_from_grip(d.steer, c.drive), d.p1yd_request_m, v_byd_vef
        self._front_steer(delta_f, dt_s, which)
        u = locomotion.running_input(gains, p1y, p1yd, v_by, v_byd, v_ry)
        demand = self._rear_steer_and_fore_aft(u, e, d.tau_demand_nm, dt_s, which)
        # The speed limit acts on the rider's demand; the fore-aft perturbation (zero-mean, Sec. III-D)
        # rides on top, or a limiter holding V_ox at the limit would cancel it.
        tau = self._with_fore_aft(inputs.speed_limited(demand, v_ox, v_limit, c.drive))
        return LawOutput(u, v_byd, delta_f, p1yd, self._with_clamp_drive(tau, u, e, which))

    def _ramped_remote(self, remote: RemoteCommand, dt_s: float) -> RemoteCommand:
        """The remote's throttle (a speed request) moved toward its value at DriveConfig.remote_accel_mps2."""
        c, xp = self.config.drive, self.xp
        wanted = xp.clip(remote.throttle, 0.0, 1.0)
        step = c.remote_accel_mps2 * dt_s / c.remote_speed_max_mps
        ramped = self.remote_throttle + xp.clip(wanted - self.remote_throttle, -step, step)
        self.remote_throttle = xp.where(remote.enabled, ramped, 0.0)
        return dataclasses.replace(remote, throttle=self.remote_throttle)

    def _with_fore_aft(self, tau_nm):
        """The fore-aft perturbation torque of Sec. III-D added, within the motor's torque."""
        lim = self.config.drive.tau_drive_max_nm
        return self.xp.clip(tau_nm + self.tau_fore_aft_nm, -lim, lim)

    def _front_steer(self, delta_f_rad, dt_s: float, which=True) -> None:
        """Remember the front steer commanded and its rate (the observer's delta_f terms)."""
        xp = self.xp
        rate = (delta_f_rad - self.delta_f_rad) / dt_s if dt_s > 0 else 0.0 * delta_f_rad
        self.delta_f_rate_rps = xp.where(which, rate, self.delta_f_rate_rps)
        self.delta_f_rad = xp.where(which, delta_f_rad, self.delta_f_rad)

    def _rear_steer_and_fore_aft(self, u_mps2, e: Estimate, tau_demand_nm, dt_s: float, which=True):
        """Both locomotion laws: V_ry_dot = u to the rear steer by the steering-rate equation (after
        Eq. (u_run)), clamped; the fore-aft perturbation torque of Sec. III-D while the legs move.
        Returns the rider's drive demand within what the rear steer's rate can cancel (feasibility)."""
        xp, g, c = self.xp, self.geometry, self.config
        rate = locomotion.steering_rate(
            u_mps2, g.r_r_m, e.omega_r_rps, self.wheel_accel_rps2, e.delta_r_rad,
            c.balance.min_rolling_speed_mps, c.balance.steer_rate_max_rps,
        )
        b = c.balance
        lim = b.locomotion_steer_max_rad
        target = xp.clip(self.rear_steer_target_rad + rate * dt_s, -lim, lim)
        self.rear_steer_target_rad = xp.where(which, target, self.rear_steer_target_rad)
        # At the clamp with the law pushing on into it: the drive takes over (_with_clamp_drive, protected).
        pushing = (abs(target) >= lim) & (rate * target > 0.0)
        self.at_clamp = xp.where(which, self.protected & pushing, self.at_clamp)
        fore_aft_nm = 0.0 * u_mps2
        if c.fore_aft.enabled:
            stepping = self.limbs.stepping()
            fore_aft_nm = xp.where(stepping, fore_aft.perturbation_torque(self.limbs.cpg.theta_rad, c.fore_aft.accel_amplitude_mps2,
                                                                           g.m_kg, g.r_r_m, self.limbs.duty_by_limb), 0.0)
        self.tau_fore_aft_nm = xp.where(which, fore_aft_nm, self.tau_fore_aft_nm)
        if not self.protected:
            return tau_demand_nm
        # The drive-rate feasibility (ours): the drive's own push on V_ry within what the steer's rate cancels.
        a_max = locomotion.feasible_forward_accel(e.v_ox_mps, e.delta_r_rad, c.balance.steer_rate_max_rps,
                                                  c.balance.drive_steer_rate_share, c.balance.min_rolling_speed_mps)
        tau_max = g.m_forward_kg * g.r_r_m * a_max
        return xp.clip(tau_demand_nm, -tau_max, tau_max)

    def _front_rear_active(self, e: Estimate) -> bool:
        """The front-and-rear law's speed range, with hysteresis; a bumpless hand-over either way."""
        c, v = self.config.front_rear, e.v_ox_mps
        active = v >= c.active_above_mps or (self._fr_active and v > c.inactive_below_mps)
        if active and not self._fr_active:  # from the front steer the governor left, no integral yet
            self.front_rear.reset(self.delta_f_rad)
            self._p1y_target_m = 0.0
        elif self._fr_active and not active:
            self.vef.reset(e.v_by_mps)
            self.governor.v_applied = np.array([self.delta_f_rad, 0.0, 0.0])
        self._fr_active = active
        return active

    def _locomotion_front_rear(self, e: Estimate, d: inputs.Demand, dt_s: float) -> "LawOutput":
        """Both steered wheels balance (control/front_rear.py); the rear through the paper's steering-rate law."""
        g, c, gov, fr = self.geometry, self.config, self.governor, self.front_rear
        cf = c.front_rear
        v_ox = e.v_ox_mps
        p1yd_req = gov.limit_p1yd(d.p1yd_request_m) if d.use_remote else None
        # The observer of Eq. (V_by_DOB), the front steer in its model: the disturbance (a lean, a slope).
        model_dot = v_by_model_dot(g.omega_rps, e.p1y_m, 0.0, v_ox, g.l_m, e.v_ry_mps)
        model_dot += delta_f_model_dot(v_ox, g.l_m, g.l_f_m, fr.delta_f_rad, fr.delta_f_rate_rps)
        self.vef.step(e.v_by_mps, model_dot, dt_s)
        gov.observe(-self.vef.v_by_dob_mps2, dt_s)  # the slow part, as the governor keeps it
        # The turn is sized for the speed a moment from now: braking in a leaned turn tightens it.
        a_x = min(0.0, d.tau_demand_nm) * cf.brake_share_min / (g.m_forward_kg * g.r_r_m)
        v_soon = max(0.0, v_ox + a_x * cf.stand_up_horizon_s)
        lean_max, steer_max = front_rear.turn_accel_max(cf, v_soon, g.l_m)
        target = front_rear.lean_target(d.steer, p1yd_req, gov.p1y_limit_m, gov.d_slow_mps2, g.omega_rps, lean_max, steer_max)
        self._p1y_target_m += (target - self._p1y_target_m) * min(1.0, dt_s / cf.target_filter_s)
        # The steady turn's front wheel: a = omega^2 P1y* + d, delta_f* = L a / V^2 (rear straight).
        a_turn = g.omega_rps**2 * self._p1y_target_m + gov.d_slow_mps2
        lim_f = cf.steer_turn_max_rad
        df_target = max(-lim_f, min(lim_f, g.l_m * a_turn / max(v_ox, cf.active_above_mps) ** 2))
        u = fr.step(max(v_ox, 0.0), e.p1y_m, self._p1y_target_m, e.v_by_mps, e.v_ry_mps, dt_s, df_target)
        self._front_steer(fr.delta_f_rad, dt_s)
        demand = self._rear_steer_and_fore_aft(u, e, d.tau_demand_nm, dt_s)
        wanted = front_rear.lean_target(d.steer, p1yd_req, gov.p1y_limit_m, gov.d_slow_mps2, g.omega_rps, lean_max)
        limited = ("steer",) if abs(wanted - target) > 1e-4 and abs(d.steer) > 1e-3 else ()
        gov.set_status(
            True, limited, steer_limit_rad=c.drive.front_steer_max_rad, admissible=True,
            predicted_roll_rad=-math.asin(max(-1.0, min(1.0, self._p1y_target_m / g.l_eq_m))),
            predicted_yaw_rate_rps=(g.omega_rps**2 * self._p1y_target_m + gov.d_slow_mps2) / max(v_ox, 0.3),
            speed_limit_mps=self.v_limit_mps,
        )
        if demand < 0.0:  # stand up, then brake
            demand *= front_rear.brake_share(cf, e.roll_rad)
        tau = self._with_fore_aft(inputs.speed_limited(demand, v_ox, self.v_limit_mps, c.drive))
        return LawOutput(u, 0.0, fr.delta_f_rad, self._p1y_target_m, self._with_clamp_drive(tau, u, e))

    def _with_clamp_drive(self, tau_nm, u_mps2, e: Estimate, which=True):
        """The locomotion drive torque with the rear steer at its clamp and the law pushing on into it
        (ours, kept: docs/governor.md): the steer can turn no further, so Eq. (u_run)'s V_ry_dot comes
        from the wheel's own acceleration, R_r omega_r_dot sin(delta_r) (locomotion.clamp_drive_torque),
        in place of the rider's torque (above GovernorConfig.crawl_speed_mps, only where it drives
        less). Within the motor's torque."""
        xp, c, g = self.xp, self.config, self.geometry
        at = self.at_clamp & which
        if xp.any(at):
            self.governor.mark_limited("rear_steer", at)  # said in the state: the drive balances
            crawl = locomotion.clamp_drive_torque(u_mps2, e.delta_r_rad, g.m_lateral_rear_kg * g.r_r_m,
                                                  c.mode.transition_lateral_authority_min)
            # Faster than a crawl it may brake, never drive harder than the (speed-limited) rider:
            # speed grows the roll's response (Eq. (K_P)).
            tau_nm = xp.where(at, xp.where(e.v_ox_mps < c.governor.crawl_speed_mps, crawl, xp.minimum(tau_nm, crawl)), tau_nm)
        lim = c.drive.tau_drive_max_nm
        return xp.clip(tau_nm, -lim, lim)

    def _standstill_or_transition(self, e: Estimate, d: inputs.Demand, mode, dt_s: float, which=True) -> "LawOutput":
        """Eqs. (u_DCM), (tau_drive) with our support feedback; the transition's vectoring. For the
        robots in `which` (in standstill, support or the transition)."""
        xp, g, c, gov = self.xp, self.geometry, self.config, self.governor
        p1y, delta_r = e.p1y_m, e.delta_r_rad
        moving = mode == TRANSITION
        self.tau_fore_aft_nm = xp.where(which, 0.0, self.tau_fore_aft_nm)
        spin = 0.0 * p1y
        if self.protected:
            # Standstill balance assumes delta_f = 0 (paper, before Eq. (tau_drive)): with the front
            # wheel turned, the sideways-driven rear wheel spins the robot about its front contact.
            # The transition carries no lean request: P1yd returns to 0 while delta_r travels.
            delta_f, p1yd = gov.standstill(xp.where(moving, 0.0, d.p1yd_request_m), dt_s, self.road.bound_tilt_rad, which)
            spin = standstill.spin_share(e.yaw_rate_rps, p1yd, e.v_ry_mps, c.governor.standstill_spin_max_rps)
            gives = which & (spin > 0.0)
            if xp.any(gives):  # a lean request driving the spin gives way, and the support feedback comes back
                p1yd = xp.where(gives, p1yd * (1.0 - spin), p1yd)
                gov.give_way_p1yd(p1yd, gives)
        else:
            delta_f, p1yd = inputs.front_steer_from_grip(d.steer, c.drive), d.p1yd_request_m
        self._front_steer(delta_f, dt_s, which)
        u = standstill.dcm_input(p1y, e.p1y_dot_mps, p1yd, self.k_xi, g.omega_rps)
        if self.protected:
            u = u + standstill.p1yd_feedforward(p1yd, g.omega_rps)
        tau = 0.0 * u
        travels, stands = which & moving, which & xp.logical_not(moving)
        if xp.any(travels):
            tau = xp.where(travels, self._transition(u, d.tau_demand_nm, e.v_ox_mps, e.omega_r_rps, delta_r, dt_s, travels), tau)
        if xp.any(stands):
            # Standstill and support: Eq. (tau_drive), rear wheel held at +-pi/2; in the protected
            # controller the support brought to rest where it stood (standstill.support_feedback).
            self.rear_steer_target_rad = xp.where(stands, self.modes.standstill_goal(delta_r), self.rear_steer_target_rad)
            if self.protected:
                turn = self._standing_turn(d, mode, dt_s, stands)
                u = xp.where(stands, u + self._support_feedback(e, p1yd, spin, turn, dt_s, stands), u)
            tau = xp.where(stands, standstill.standstill_drive_torque(u, delta_r, self.torque_per_accel), tau)
        tau = xp.clip(tau, -c.drive.tau_drive_max_nm, c.drive.tau_drive_max_nm)
        return LawOutput(u, 0.0 * u, delta_f, p1yd, tau)

    def _standing_turn(self, d: inputs.Demand, mode, dt_s: float, which):
        """The standing turn's yaw-rate request: the steer at standstill, ramped; none while a start is asked for."""
        xp, b = self.xp, self.config.balance
        steer = xp.clip(d.steer, -1.0, 1.0)
        beyond = xp.maximum(0.0, abs(steer) - b.standing_turn_deadband) / (1.0 - b.standing_turn_deadband)
        wanted = xp.where(d.wants_motion | (mode != STANDSTILL), 0.0, xp.copysign(beyond, steer) * b.standing_turn_rate_rps)
        step = b.standing_turn_accel_rps2 * dt_s
        self.standing_turn_rps = xp.where(which, self.standing_turn_rps + xp.clip(wanted - self.standing_turn_rps, -step, step),
                                          self.standing_turn_rps)
        return self.standing_turn_rps

    def _support_feedback(self, e: Estimate, p1yd, spin, turn_rps, dt_s: float, which):
        """standstill.support_feedback with its conditional integration; the disturbance held still.
        The support is brought to the standing turn's speed (0: to rest where it stood)."""
        xp, g, b = self.xp, self.geometry, self.config.balance
        # A remote lean (P1yd) held at standstill needs the support to keep accelerating
        # (u_ff = omega^2 P1yd): the support is brought to rest only when no lean is asked
        # for, or when the spin that lean drives has made it give way.
        hold = xp.maximum(xp.maximum(0.0, 1.0 - abs(p1yd) / b.standstill_p1yd_free_m), spin)
        v_support = (g.l_f_m / g.l_m) * e.v_ry_mps
        v_s = v_support - standstill.standing_turn_support_velocity(turn_rps, g.l_f_m)
        lim_x = b.standstill_support_position_max_m
        before = self._x_before_turn_m
        no_turn = before != before  # NaN: no standing turn under way
        begins = which & (turn_rps != 0.0) & no_turn
        # A turn's lag behind its ramp, and its run-out after the let-go, are no place to return
        # to: once the support turns the robot at under a quarter of the rate a start waits for,
        # the robot stands where the turn left it (integrated on, the run-out swung it back).
        ends = (which & (turn_rps == 0.0) & xp.logical_not(no_turn)
                & (abs(v_support) / g.l_f_m < 0.25 * self.mode_config.start_yaw_rate_max_rps))
        self._x_before_turn_m = xp.where(begins, self.support_x_m, xp.where(ends, math.nan, before))
        x_s = xp.where(ends, before, self.support_x_m)
        # Conditional integration (anti-windup): a shove that sends the support off fast
        # is not a lean to hold; integrating it dragged the robot back and made it swing.
        integrating = which & (abs(v_s) < b.standstill_support_integrate_below_mps)
        self.support_x_m = xp.where(integrating, xp.clip(x_s + hold * v_s * dt_s, -lim_x, lim_x), x_s)
        # Held still, the body settles at P1y = -e: the lean the locomotion governor will meet.
        held = which & (hold == 1.0)
        if xp.any(held):
            self.governor.observe(-(g.omega_rps**2) * e.p1y_m, dt_s, held)
        return hold * standstill.support_feedback(v_s, self.support_x_m, b.standstill_support_velocity_gain_per_s,
                                                  b.standstill_support_position_gain_per_s2)

    # -- parts ----------------------------------------------------------------------------
    def _fallen_step(self, which) -> None:
        """Fallen (ours, control/mode.py): drive torque 0, both wheels straight, limbs and neck at rest
        (the robots in `which`; their commands are zeroed in _merge)."""
        xp = self.xp
        self.tau_fore_aft_nm = xp.where(which, 0.0, self.tau_fore_aft_nm)
        self.rear_steer_target_rad = xp.where(which, 0.0, self.rear_steer_target_rad)
        if self.governor is not None:
            self.governor.reset(which)
        self.limbs.rest(which)
        self._update_joint_targets()

    def _transition(self, u, tau_demand, v_ox, omega_r, delta_r, dt_s: float, which):
        """delta_r travels by contact-acceleration vectoring (control/transition.py)."""
        xp, g, c = self.xp, self.geometry, self.config
        # N m of wheel torque per m/s^2 of rear-contact acceleration, along x and along y.
        mx_r, my_r = g.m_forward_kg * g.r_r_m, g.m_lateral_rear_kg * g.r_r_m
        # Starting: drive (capped) or coast; a brake request while starting is not a start.
        cap = c.mode.transition_forward_torque_max_nm
        a_x = xp.where(self.modes.direction == START, xp.clip(tau_demand, 0.0, cap) / mx_r,
                       -c.mode.stop_brake_gain_nm_per_mps * v_ox / mx_r)
        goal = self.modes.standstill_goal(self.rear_steer_target_rad)
        a_y = u * g.l_m / g.l_f_m  # support acceleration -> rear contact acceleration
        tau, rate = vectoring(
            a_x, a_y, g.r_r_m * omega_r, delta_r, goal, c.mode.transition_goal_gain_per_s,
            c.balance.min_rolling_speed_mps, c.balance.steer_rate_max_rps,
            mx_r, my_r, c.mode.transition_lateral_authority_min,
        )
        self.rear_steer_target_rad = xp.where(which, xp.clip(self.rear_steer_target_rad + rate * dt_s, -HALF_PI, HALF_PI),
                                              self.rear_steer_target_rad)
        return tau

    def _attitude(self, s: Sensors, dt_s: float):
        """The complementary filter (control/attitude.py) on this tick's gyro and accelerometer."""
        if s.imu_accel_mps2 is None:
            return None
        g = self.geometry
        v_ox = locomotion.v_ox(g.r_r_m, s.rear_wheel_rps, s.rear_steer_rad)
        v_ox_dot = locomotion.v_ox_dot(g.r_r_m, s.rear_wheel_rps, self.wheel_accel_rps2, s.rear_steer_rad, self.rear_steer_rate_rps)
        v_ry = locomotion.v_ry(g.r_r_m, s.rear_wheel_rps, s.rear_steer_rad)
        v_oy = (g.l_f_m / g.l_m) * v_ry + ((g.l_m - g.l_f_m) / g.l_m) * v_ox * s.front_steer_rad
        gyro_z = s.imu_gyro_rps[2] if self.n is None else s.imu_gyro_rps[:, 2]
        v_oy = v_oy + gyro_z * g.imu_ahead_m  # at the IMU, not at the CoG: the yaw's share (rigid body)
        roll, pitch = self.attitude.step(s.imu_gyro_rps, s.imu_accel_mps2, v_ox, v_ox_dot, dt_s, v_oy)
        self.roll_est_rad = roll
        return roll, pitch

    def _pitch_measures_the_road(self, s: Sensors):
        """On its wheels the chassis' pitch against the road is fixed, so the estimator's pitch measures
        the road (control/road.py): standing, or riding with the rear steer inside the governor's bound.
        Not in the transition's swing, nor in a crawl on the rear steer's clamp, where the pitch
        estimate was seen 0.02-0.04 rad off for seconds (the accelerometer's compensation fails there)."""
        m = self.modes.mode
        riding = (m == LOCOMOTION) & (abs(s.rear_steer_rad) < self.config.governor.rear_steer_limit_rad)
        return self.attitude.levelled & ((m == STANDSTILL) | riding)

    def _ground_omega(self, e: Estimate):
        """omega_r as a wheel on the ground could have it (estimation.ground_wheel_speed), rad/s."""
        return e.omega_r_rps if self.ground_wheel_rps is None else self.ground_wheel_rps

    def _filter_wheel_accel(self, omega_r, delta_r, dt_s: float) -> None:
        """omega_r_dot and delta_r_dot from their sensors, low-passed (BalanceConfig.wheel_accel_filter_hz)."""
        if self.prev_wheel_rps is not None and dt_s > 0:
            raw = (omega_r - self.prev_wheel_rps) / dt_s
            if dt_s != self._alpha_dt:  # first-order low-pass coefficient, cached per dt
                self._alpha_dt = dt_s
                self._alpha = 1.0 - math.exp(-2.0 * math.pi * self.config.balance.wheel_accel_filter_hz * dt_s)
            alpha = self._alpha
            self.wheel_accel_rps2 = self.wheel_accel_rps2 + alpha * (raw - self.wheel_accel_rps2)
            self.rear_steer_rate_rps = self.rear_steer_rate_rps + alpha * ((delta_r - self.prev_rear_steer_rad) / dt_s - self.rear_steer_rate_rps)
        self.prev_wheel_rps, self.prev_rear_steer_rad = omega_r, delta_r

    def _update_joint_targets(self) -> None:
        self._joint_targets = dict(zip(JOINTS, self.limbs.targets()))

    @property
    def gait(self) -> str:
        return self.limbs.gait_name()

    @property
    def protection_status(self) -> GovernorStatus:
        """What the protection layer did this tick (nothing, for the paper's controller)."""
        return self.governor.status if self.governor is not None else self._status

    @property
    def t(self) -> dict:
        """The last tick's values by name (SI units)."""
        return self._t._asdict() if self._t is not None else {}

    def telemetry(self) -> dict:
        """A lone robot's internal values for the state dict (all floats, SI units)."""
        out = self.t
        cpg = self.limbs.cpg
        out.update(
            mode=self.mode,
            start_wait=WAITS[self.modes.start_wait],
            gait=self.gait,
            roll_est_rad=self.roll_est_rad,
            theta_cpg_rad=cpg.theta_cpg_rad,
            limbs={
                j: {"phase_rad": cpg.theta_rad[j], "phase_d_rad": cpg.theta_d_rad[j], "stance": bool(self.limbs.stance(j))}
                for j in LIMBS
            },
            neck=dict(yaw_rad=self.limbs.neck_rad[0], pitch_rad=self.limbs.neck_rad[1]),
        )
        return out


def _stack(values: list) -> np.ndarray:
    """One robot's values as a vector, or a batch's as (N, k) rows."""
    return np.array(values) if namespace(*values) is FLOATS else np.stack(np.broadcast_arrays(*values), axis=-1)


def _merge(xp, laws: list, fallen) -> LawOutput:
    """The balance laws' outputs merged by the masks they ran for; a fallen robot's commands are 0."""
    if not laws:
        return LawOutput(*(0.0 * fallen for _ in LawOutput._fields))
    out = laws[-1][1]
    for mask, law in laws[:-1]:
        out = LawOutput(*(xp.where(mask, a, b) for a, b in zip(law, out)))
    if xp.any(fallen):
        out = LawOutput(*(xp.where(fallen, 0.0, a) for a in out))
    return out
