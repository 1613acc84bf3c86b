"""The whole controller of the paper's Fig. control_scheme, wired from the parts.

Inputs are sensor values only (IMU, motor angles, rear wheel speed, grip-bar
sensors, the wireless controller); outputs are actuator commands. Balance runs
at every call (1 kHz in the twin); the limbs and neck at `gait.limb_rate_hz`.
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
from control.mode import FALLEN, HALF_PI, LOCOMOTION, STANDSTILL, SUPPORT, TRANSITION, ModeMachine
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
    """What the robot measures (paper Fig. mecha_des).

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
    """The wireless controller (riderless demos): P1yd in m, throttle and steer in [-1, 1]."""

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
    """The paper's controller. See control/README.md for the equation map."""

    def __init__(self, geometry: RobotGeometry, config: ControlConfig = ControlConfig(), rider_present: bool = True):
        self.geometry = geometry
        self.config = config
        self.rider_present = rider_present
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
            config.drive.front_steer_max_rad, self.v_limit_mps, config.balance.steer_rate_max_rps, config.governor,
        ) if self.protected else None
        self._status = GovernorStatus(geometry.outrigger_rad, config.drive.front_steer_max_rad)
        if config.attitude_source not in ("imu", "estimator"):
            raise ValueError(f"attitude_source must be 'imu' or 'estimator', got {config.attitude_source!r}")
        if config.locomotion_law not in LOCOMOTION_LAWS:
            raise ValueError(f"locomotion_law must be one of {list(LOCOMOTION_LAWS)}, got {config.locomotion_law!r}")
        if config.locomotion_law == "front_rear" and not self.protected:
            raise ValueError("locomotion_law 'front_rear' runs with the protected controller only")
        cf = config.front_rear
        self.front_rear = front_rear.FrontRearBalance(  # its gain table only when the law is chosen
            front_rear.GainTable(geometry.omega_rps, geometry.l_m, geometry.l_f_m, cf) if config.locomotion_law == "front_rear" else None,
            config.drive.front_steer_max_rad, cf.front_steer_rate_max_rps, cf.integral_max_ms)
        self._p1y_target_m = 0.0
        self._fr_active = False
        self.gain_schedule = GainSchedule(Gains.from_config(config))  # live tuning (control/gains.py)
        self._applied_gains: Gains | None = None
        self.limbs = Limbs(geometry, config)  # a batch of one (control/limbs.py)
        self.reset()
        self._apply_gains(self.gain_schedule.current)  # k_xi, the poles and the VEF's gains

    # -- state ---------------------------------------------------------------------------
    def reset(self, standstill_sign: float = 1.0, joint_pos_rad: dict | None = None) -> None:
        c = self.config
        self.modes = ModeMachine(self.mode_config, standstill_sign)
        g = self.gain_schedule.current
        self.vef = VirtualExternalForce(g.k_dob, g.k_vef)
        if self.governor is not None:
            self.governor.reset()
        self.rear_steer_target_rad = self.modes.standstill_sign * HALF_PI
        self.prev_wheel_rps: float | None = None
        self.wheel_accel_rps2 = 0.0
        self.prev_rear_steer_rad: float | None = None
        self.rear_steer_rate_rps = 0.0  # delta_r_dot from the steer's sensor, filtered as omega_r_dot
        self.ground_wheel_rps: float | None = None  # estimation.ground_wheel_speed
        self.at_clamp = False  # the rear steer at its clamp with the law pushing into it (this tick)
        self.remote_throttle = 0.0  # the remote's throttle as ramped (_ramped_remote)
        self.delta_f_rad = 0.0  # the front steer commanded last tick, and its rate
        self.delta_f_rate_rps = 0.0
        self._alpha_dt, self._alpha = None, 0.0
        # The limbs from the pose the robot was reset in, which is also the fallen mode's rest pose.
        self.limbs.reset(joint_pos_rad)
        self._update_joint_targets()
        self._rest_targets = self._joint_targets
        self._t = None
        self.attitude = ComplementaryFilter(self.config.attitude_filter_s, imu_height_m=self.geometry.imu_height_m)
        self.road = RoadTilt(self.config.road)  # the cross slope from the pitch (control/road.py): the governor's roll bound
        self._road_quiet_s = 0.0  # how long the pitch has measured the road (_pitch_measures_the_road)
        self.roll_est_rad: float | None = None
        self._p1yd_applied = 0.0
        self.support_x_m = 0.0  # the support's displacement at standstill (standstill.support_feedback)
        self.standing_turn_rps = 0.0  # the standing turn's yaw-rate request as ramped (_standing_turn)
        self._x_before_turn_m: float | None = None  # X_s when the standing turn began (_support_feedback)
        self.tau_fore_aft_nm = 0.0

    @property
    def mode(self) -> str:
        return self.modes.mode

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
    def step(self, s: Sensors, remote: RemoteCommand, dt_s: float, support_requested: bool = False) -> Commands:
        """One tick, in stages: gains, estimate, arbitrate inputs, mode, balance law, limbs."""
        gains_now = self.gain_schedule.step(dt_s)
        if gains_now is not self._applied_gains:
            self._apply_gains(gains_now)
        att = self._attitude(s, dt_s)
        # The estimator's attitude from the gyro and the accelerometer only (the IMU's own attitude
        # output only when asked for, for comparison).
        use_estimate = self.config.attitude_source == "estimator" and att is not None
        e = estimate(s, self.geometry, att if use_estimate else None)
        if self.protected and att is not None and self.mode not in (SUPPORT, FALLEN):
            # The pitch measures the road once it has done so for the attitude filter's time constant:
            # an error taken on outside (a swing, a crawl on the clamp) decays over that time.
            self._road_quiet_s = self._road_quiet_s + dt_s if self._pitch_measures_the_road(s) else 0.0
            quiet = self._road_quiet_s >= self.config.attitude_filter_s
            self.road.step(e.yaw_rate_rps, att[1] if quiet else None, dt_s)
        self._filter_wheel_accel(e.omega_r_rps, e.delta_r_rad, dt_s)
        self.ground_wheel_rps = ground_wheel_speed(self.ground_wheel_rps, e.omega_r_rps, dt_s, self.ground_accel_max_rps2)
        d = inputs.arbitrate(s.grip_pull, s.grip_steer, self._ramped_remote(remote, dt_s), self.rider_present,
                             e.v_ox_mps, self.config.drive, self.config.mode.throttle_start)
        mode = self._mode(e, d, support_requested)
        if mode == FALLEN:
            return self._fallen_step(e)
        if mode == LOCOMOTION:
            law = self._locomotion(e, d, s.front_steer_rad, dt_s)
        else:
            law = self._standstill_or_transition(e, d, mode, dt_s)
        self._p1yd_applied = law.p1yd_m
        self._limbs(dt_s, e.v_ox_mps, e.roll_rad, e.yaw_rate_rps, mode == SUPPORT)
        self._t = Telemetry(e.roll_rad, e.roll_rate_rps, e.yaw_rate_rps, e.p1y_m, e.p1y_dot_mps, law.p1yd_m, e.v_ox_mps,
                            e.v_ry_mps, e.v_by_mps, law.v_byd_mps, law.u_mps2, law.tau_nm, self.tau_fore_aft_nm,
                            law.delta_f_rad, self.rear_steer_target_rad)
        return Commands(law.delta_f_rad, self.rear_steer_target_rad, law.tau_nm, self._joint_targets)

    # -- stages ---------------------------------------------------------------------------
    def _mode(self, e: Estimate, d: inputs.Demand, support_requested: bool) -> str:
        """The mode machine (control/mode.py), and what a mode change resets."""
        prev_mode = self.mode
        fallen = self.modes.has_fallen(e.roll_rad, e.roll_rate_rps, self.geometry.omega_rps)
        mc = self.mode_config
        dcm_m = max(abs(e.p1y_m), abs(e.p1y_m + e.p1y_dot_mps / self.geometry.omega_rps))
        upright = dcm_m < mc.start_dcm_max_m
        # A standing turn not yet run out is not still: a start waits until the turn has stopped.
        still = abs(e.yaw_rate_rps) < mc.start_yaw_rate_max_rps and self._x_before_turn_m is None
        settled = (dcm_m < mc.start_abort_margin * mc.start_dcm_max_m
                   and abs(e.yaw_rate_rps) < mc.start_abort_margin * mc.start_yaw_rate_max_rps)
        v_ox_ground = locomotion.v_ox(self.geometry.r_r_m, self._ground_omega(e), e.delta_r_rad)
        mode = self.modes.update(d.wants_motion, v_ox_ground, e.delta_r_rad, support_requested,
                                 feet_down=self.limbs.support_blend > 0.02, fallen=fallen, upright=upright, still=still,
                                 settled=settled)
        if mode == FALLEN:
            return mode
        if mode not in (STANDSTILL, SUPPORT):
            self.support_x_m = 0.0
        if mode != STANDSTILL:
            self.standing_turn_rps, self._x_before_turn_m = 0.0, None
        if mode == LOCOMOTION and prev_mode != LOCOMOTION:
            self.vef.reset(e.v_by_mps)
            self._fr_active = False  # the front-and-rear law starts afresh (Controller._front_rear_active)
            self.rear_steer_target_rad = e.delta_r_rad
        return mode

    def _locomotion(self, e: Estimate, d: inputs.Demand, front_steer_rad: float, dt_s: float) -> "LawOutput":
        """Eqs. (u_run), (K_P), the VEF of Eq. (V_by_DOB) and the steering-rate law; the governor's references."""
        g, c, gov = self.geometry, self.config, self.governor
        p1y, v_ox, v_ry, v_by = e.p1y_m, e.v_ox_mps, e.v_ry_mps, e.v_by_mps
        v_ox_gain = min(max(v_ox, 0.0), self.v_limit_mps)
        gains = locomotion.running_gains(g.omega_rps, v_ox_gain, g.l_m, g.l_f_m, *self.lambdas)
        v_byd_vef = 0.0
        if c.vef_enabled:
            model_dot = v_by_model_dot(g.omega_rps, p1y, self._p1yd_applied, v_ox, g.l_m, v_ry)
            if self.protected:
                # delta_f fed into the observer's model (control/closed_loop.py): the VEF then adapts to the
                # rider's weight shift and to real disturbances, not to the rider's own steering.
                model_dot += delta_f_model_dot(v_ox, g.l_m, g.l_f_m, front_steer_rad, self.delta_f_rate_rps)
            v_byd_vef = self.vef.step(v_by, model_dot, dt_s)
        if c.locomotion_law == "front_rear" and self._front_rear_active(e):
            return self._locomotion_front_rear(e, d, dt_s)
        v_limit = self.v_limit_mps
        if self.protected:
            if c.vef_enabled:  # the observer's disturbance less what P1yd accounts for (Eq. (V_by_DOB))
                gov.observe(-self.vef.v_by_dob_mps2 - g.omega_rps**2 * self._p1yd_applied, dt_s)
            request = np.array([max(-1.0, min(1.0, d.steer)) * c.drive.front_steer_max_rad, d.p1yd_request_m, v_byd_vef])
            x0 = np.array([p1y, v_by, v_ry, front_steer_rad])
            delta_f, p1yd, v_byd = (float(x) for x in gov.step(v_ox, x0, request, dt_s, self.road.bound_tilt_rad))
            if c.vef_enabled:
                self.vef.v_byd_mps = v_byd  # the VEF saturates at what the governor allows (no wind-up)
            v_limit = min(v_limit, gov.speed_limit_mps)
        else:  # the paper's inputs as they come
            delta_f, p1yd, v_byd = inputs.front_steer_from_grip(d.steer, c.drive), d.p1yd_request_m, v_byd_vef
        self._front_steer(delta_f, dt_s)
        u = locomotion.running_input(gains, p1y, p1yd, v_by, v_byd, v_ry)
        demand = self._rear_steer_and_fore_aft(u, e, d.tau_demand_nm, dt_s)
        # The speed limit acts on the rider's demand; the fore-aft perturbation (zero-mean, Sec. III-D)
        # rides on top, or a limiter holding V_ox at the limit would cancel it.
        tau = self._with_fore_aft(inputs.speed_limited(demand, v_ox, v_limit, c.drive))
        return LawOutput(u, v_byd, delta_f, p1yd, self._with_clamp_drive(tau, u, e))

    def _ramped_remote(self, remote: RemoteCommand, dt_s: float) -> RemoteCommand:
        """The remote's throttle (a speed request) moved toward its value at DriveConfig.remote_accel_mps2."""
        c = self.config.drive
        wanted = max(0.0, min(1.0, remote.throttle))
        step = c.remote_accel_mps2 * dt_s / c.remote_speed_max_mps
        self.remote_throttle = self.remote_throttle + max(-step, min(step, wanted - self.remote_throttle))
        if not remote.enabled:
            self.remote_throttle = 0.0
        return dataclasses.replace(remote, throttle=self.remote_throttle)

    def _with_fore_aft(self, tau_nm: float) -> float:
        """The fore-aft perturbation torque of Sec. III-D added, within the motor's torque."""
        lim = self.config.drive.tau_drive_max_nm
        return max(-lim, min(lim, tau_nm + self.tau_fore_aft_nm))

    def _front_steer(self, delta_f_rad: float, dt_s: float) -> None:
        """Remember the front steer commanded and its rate (the observer's delta_f terms)."""
        self.delta_f_rate_rps = (delta_f_rad - self.delta_f_rad) / dt_s if dt_s > 0 else 0.0
        self.delta_f_rad = delta_f_rad

    def _rear_steer_and_fore_aft(self, u_mps2: float, e: Estimate, tau_demand_nm: float, dt_s: float) -> float:
        """Both locomotion laws: V_ry_dot = u to the rear steer by the steering-rate equation (after
        Eq. (u_run)), clamped; the fore-aft perturbation torque of Sec. III-D while the legs move.
        Returns the rider's drive demand within what the rear steer's rate can cancel (feasibility)."""
        g, c = self.geometry, self.config
        rate = locomotion.steering_rate(
            u_mps2, g.r_r_m, e.omega_r_rps, self.wheel_accel_rps2, e.delta_r_rad,
            c.balance.min_rolling_speed_mps, c.balance.steer_rate_max_rps,
        )
        b = c.balance
        lim = b.locomotion_steer_max_rad
        self.rear_steer_target_rad = max(-lim, min(lim, self.rear_steer_target_rad + rate * dt_s))
        # At the clamp with the law pushing on into it: the drive takes over (_with_clamp_drive, protected).
        pushing = abs(self.rear_steer_target_rad) >= lim and rate * self.rear_steer_target_rad > 0.0
        self.at_clamp = self.protected and pushing
        self.tau_fore_aft_nm = (
            fore_aft.perturbation_torque(self.limbs.cpg.theta_rad, c.fore_aft.accel_amplitude_mps2, g.m_kg, g.r_r_m,
                                         self.limbs.duty_by_limb)
            if c.fore_aft.enabled and self.limbs.stepping()
            else 0.0
        )
        if not self.protected:
            return tau_demand_nm
        # The drive-rate feasibility (ours): the drive's own push on V_ry within what the steer's rate cancels.
        a_max = locomotion.feasible_forward_accel(e.v_ox_mps, e.delta_r_rad, c.balance.steer_rate_max_rps,
                                                  c.balance.drive_steer_rate_share, c.balance.min_rolling_speed_mps)
        tau_max = g.m_forward_kg * g.r_r_m * a_max
        return max(-tau_max, min(tau_max, tau_demand_nm))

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

    def _with_clamp_drive(self, tau_nm: float, u_mps2: float, e: Estimate) -> float:
        """The locomotion drive torque with the rear steer at its clamp and the law pushing on into it
        (ours, kept: docs/governor.md): the steer can turn no further, so Eq. (u_run)'s V_ry_dot comes
        from the wheel's own acceleration, R_r omega_r_dot sin(delta_r) (locomotion.clamp_drive_torque),
        in place of the rider's torque (above GovernorConfig.crawl_speed_mps, only where it drives
        less). Within the motor's torque."""
        c, g = self.config, self.geometry
        if self.at_clamp:
            self.governor.mark_limited("rear_steer")  # said in the state: the drive balances
            crawl = locomotion.clamp_drive_torque(u_mps2, e.delta_r_rad, g.m_lateral_rear_kg * g.r_r_m,
                                                  c.mode.transition_lateral_authority_min)
            # Faster than a crawl it may brake, never drive harder than the (speed-limited) rider:
            # speed grows the roll's response (Eq. (K_P)).
            tau_nm = crawl if e.v_ox_mps < c.governor.crawl_speed_mps else min(tau_nm, crawl)
        lim = c.drive.tau_drive_max_nm
        return max(-lim, min(lim, tau_nm))

    def _standstill_or_transition(self, e: Estimate, d: inputs.Demand, mode: str, dt_s: float) -> "LawOutput":
        """Eqs. (u_DCM), (tau_drive) with our support feedback; the transition's vectoring."""
        g, c, gov = self.geometry, self.config, self.governor
        p1y, delta_r = e.p1y_m, e.delta_r_rad
        self.tau_fore_aft_nm = 0.0
        spin = 0.0
        if self.protected:
            # Standstill balance assumes delta_f = 0 (paper, before Eq. (tau_drive)): with the front
            # wheel turned, the sideways-driven rear wheel spins the robot about its front contact.
            # The transition carries no lean request: P1yd returns to 0 while delta_r travels.
            delta_f, p1yd = gov.standstill(0.0 if mode == TRANSITION else d.p1yd_request_m, dt_s, self.road.bound_tilt_rad)
            spin = standstill.spin_share(e.yaw_rate_rps, p1yd, e.v_ry_mps, c.governor.standstill_spin_max_rps)
            if spin > 0.0:  # a lean request driving the spin gives way, and the support feedback comes back
                p1yd *= 1.0 - spin
                gov.v_applied[1] = p1yd
                gov.mark_limited("p1yd")
        else:
            delta_f, p1yd = inputs.front_steer_from_grip(d.steer, c.drive), d.p1yd_request_m
        self._front_steer(delta_f, dt_s)
        u = standstill.dcm_input(p1y, e.p1y_dot_mps, p1yd, self.k_xi, g.omega_rps)
        if self.protected:
            u += standstill.p1yd_feedforward(p1yd, g.omega_rps)
        if mode == TRANSITION:
            tau = self._transition(u, d.tau_demand_nm, e.v_ox_mps, e.omega_r_rps, delta_r, dt_s)
        else:
            # Standstill and support: Eq. (tau_drive), rear wheel held at +-pi/2; in the protected
            # controller the support brought to rest where it stood (standstill.support_feedback).
            self.rear_steer_target_rad = self.modes.standstill_goal(delta_r)
            if self.protected:
                u += self._support_feedback(e, p1yd, spin, self._standing_turn(d, mode, dt_s), dt_s)
            tau = standstill.standstill_drive_torque(u, delta_r, self.torque_per_accel)
        tau = max(-c.drive.tau_drive_max_nm, min(c.drive.tau_drive_max_nm, tau))
        return LawOutput(u, 0.0, delta_f, p1yd, tau)

    def _standing_turn(self, d: inputs.Demand, mode: str, dt_s: float) -> float:
        """The standing turn's yaw-rate request: the steer at standstill, ramped; none while a start is asked for."""
        b = self.config.balance
        steer = max(-1.0, min(1.0, d.steer))
        beyond = max(0.0, abs(steer) - b.standing_turn_deadband) / (1.0 - b.standing_turn_deadband)
        wanted = 0.0 if (d.wants_motion or mode != STANDSTILL) else math.copysign(beyond, steer) * b.standing_turn_rate_rps
        step = b.standing_turn_accel_rps2 * dt_s
        self.standing_turn_rps += max(-step, min(step, wanted - self.standing_turn_rps))
        return self.standing_turn_rps

    def _support_feedback(self, e: Estimate, p1yd: float, spin: float, turn_rps: float, dt_s: float) -> float:
        """standstill.support_feedback with its conditional integration; the disturbance held still.
        The support is brought to the standing turn's speed (0: to rest where it stood)."""
        g, b = self.geometry, self.config.balance
        # A remote lean (P1yd) held at standstill needs the support to keep accelerating
        # (u_ff = omega^2 P1yd): the support is brought to rest only when no lean is asked
        # for, or when the spin that lean drives has made it give way.
        hold = max(0.0, 1.0 - abs(p1yd) / b.standstill_p1yd_free_m, spin)
        v_support = (g.l_f_m / g.l_m) * e.v_ry_mps
        v_s = v_support - standstill.standing_turn_support_velocity(turn_rps, g.l_f_m)
        lim_x = b.standstill_support_position_max_m
        if turn_rps != 0.0 and self._x_before_turn_m is None:
            self._x_before_turn_m = self.support_x_m
        elif turn_rps == 0.0 and self._x_before_turn_m is not None and abs(v_support) / g.l_f_m < 0.25 * self.mode_config.start_yaw_rate_max_rps:
            # A turn's lag behind its ramp, and its run-out after the let-go, are no place to return
            # to: once the support turns the robot at under a quarter of the rate a start waits for,
            # the robot stands where the turn left it (integrated on, the run-out swung it back).
            self.support_x_m, self._x_before_turn_m = self._x_before_turn_m, None
        if abs(v_s) < b.standstill_support_integrate_below_mps:
            # Conditional integration (anti-windup): a shove that sends the support off fast
            # is not a lean to hold; integrating it dragged the robot back and made it swing.
            self.support_x_m = max(-lim_x, min(lim_x, self.support_x_m + hold * v_s * dt_s))
        # Held still, the body settles at P1y = -e: the lean the locomotion governor will meet.
        if hold == 1.0:
            self.governor.observe(-(g.omega_rps**2) * e.p1y_m, dt_s)
        return hold * standstill.support_feedback(v_s, self.support_x_m, b.standstill_support_velocity_gain_per_s,
                                                  b.standstill_support_position_gain_per_s2)

    # -- parts ----------------------------------------------------------------------------
    def _fallen_step(self, e: Estimate) -> Commands:
        """Fallen (ours, control/mode.py): drive torque 0, both wheels straight, limbs and neck at rest."""
        self.tau_fore_aft_nm = 0.0
        self.rear_steer_target_rad = 0.0
        if self.governor is not None:
            self.governor.reset()
        if self._joint_targets is not self._rest_targets:
            self.limbs.rest()
            self._joint_targets = self._rest_targets
        self._t = Telemetry(e.roll_rad, e.roll_rate_rps, e.yaw_rate_rps, e.p1y_m, e.p1y_dot_mps, self._p1yd_applied,
                            e.v_ox_mps, e.v_ry_mps, e.v_by_mps, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return Commands(0.0, 0.0, 0.0, self._joint_targets)

    def _transition(self, u: float, tau_demand: float, v_ox: float, omega_r: float, delta_r: float, dt_s: float) -> float:
        """delta_r travels by contact-acceleration vectoring (control/transition.py)."""
        g, c = self.geometry, self.config
        # N m of wheel torque per m/s^2 of rear-contact acceleration, along x and along y.
        mx_r, my_r = g.m_forward_kg * g.r_r_m, g.m_lateral_rear_kg * g.r_r_m
        if self.modes.direction == "start":
            # Starting: drive (capped) or coast; a brake request while starting is not a start.
            cap = c.mode.transition_forward_torque_max_nm
            a_x = max(0.0, min(cap, tau_demand)) / mx_r
        else:
            a_x = -c.mode.stop_brake_gain_nm_per_mps * v_ox / mx_r
        goal = self.modes.standstill_goal(self.rear_steer_target_rad)
        a_y = u * g.l_m / g.l_f_m  # support acceleration -> rear contact acceleration
        tau, rate = vectoring(
            a_x, a_y, g.r_r_m * omega_r, delta_r, goal, c.mode.transition_goal_gain_per_s,
            c.balance.min_rolling_speed_mps, c.balance.steer_rate_max_rps,
            mx_r, my_r, c.mode.transition_lateral_authority_min,
        )
        self.rear_steer_target_rad = max(-HALF_PI, min(HALF_PI, self.rear_steer_target_rad + rate * dt_s))
        return tau

    def _attitude(self, s: Sensors, dt_s: float) -> tuple[float, float] | None:
        """The complementary filter (control/attitude.py) on this tick's gyro and accelerometer."""
        if s.imu_accel_mps2 is None:
            return None
        g = self.geometry
        v_ox = locomotion.v_ox(g.r_r_m, s.rear_wheel_rps, s.rear_steer_rad)
        v_ox_dot = locomotion.v_ox_dot(g.r_r_m, s.rear_wheel_rps, self.wheel_accel_rps2, s.rear_steer_rad, self.rear_steer_rate_rps)
        v_ry = locomotion.v_ry(g.r_r_m, s.rear_wheel_rps, s.rear_steer_rad)
        v_oy = (g.l_f_m / g.l_m) * v_ry + ((g.l_m - g.l_f_m) / g.l_m) * v_ox * s.front_steer_rad
        v_oy += s.imu_gyro_rps[2] * g.imu_ahead_m  # at the IMU, not at the CoG: the yaw's share (rigid body)
        roll, pitch = self.attitude.step(s.imu_gyro_rps, s.imu_accel_mps2, v_ox, v_ox_dot, dt_s, v_oy)
        self.roll_est_rad = roll
        return roll, pitch

    def _pitch_measures_the_road(self, s: Sensors) -> bool:
        """On its wheels the chassis' pitch against the road is fixed, so the estimator's pitch measures
        the road (control/road.py): standing, or riding with the rear steer inside the governor's bound.
        Not in the transition's swing, nor in a crawl on the rear steer's clamp, where the pitch
        estimate was seen 0.02-0.04 rad off for seconds (the accelerometer's compensation fails there)."""
        if not self.attitude.levelled:
            return False
        if self.mode == STANDSTILL:
            return True
        return self.mode == LOCOMOTION and abs(s.rear_steer_rad) < self.config.governor.rear_steer_limit_rad

    def _ground_omega(self, e: Estimate) -> float:
        """omega_r as a wheel on the ground could have it (estimation.ground_wheel_speed), rad/s."""
        return e.omega_r_rps if self.ground_wheel_rps is None else self.ground_wheel_rps

    def _filter_wheel_accel(self, omega_r: float, delta_r: float, dt_s: float) -> None:
        """omega_r_dot and delta_r_dot from their sensors, low-passed (BalanceConfig.wheel_accel_filter_hz)."""
        if self.prev_wheel_rps is not None and dt_s > 0:
            raw = (omega_r - self.prev_wheel_rps) / dt_s
            if dt_s != self._alpha_dt:  # first-order low-pass coefficient, cached per dt
                self._alpha_dt = dt_s
                self._alpha = 1.0 - math.exp(-2.0 * math.pi * self.config.balance.wheel_accel_filter_hz * dt_s)
            alpha = self._alpha
            self.wheel_accel_rps2 += alpha * (raw - self.wheel_accel_rps2)
            self.rear_steer_rate_rps += alpha * ((delta_r - self.prev_rear_steer_rad) / dt_s - self.rear_steer_rate_rps)
        self.prev_wheel_rps, self.prev_rear_steer_rad = omega_r, delta_r

    def _limbs(self, dt_s: float, v_ox: float, roll: float, yaw_rate: float, support: bool) -> None:
        """CPG, gait, toe trajectories and IK at the limb rate (control/limbs.py)."""
        if self.limbs.step(dt_s, v_ox, roll, yaw_rate, support):
            self._update_joint_targets()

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
        """The controller's internal values for the state dict (all floats, SI units)."""
        out = self.t
        cpg = self.limbs.cpg
        out.update(
            mode=self.mode,
            start_wait=self.modes.start_wait,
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
