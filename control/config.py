"""Typed configuration of the controller, with units. One place for every constant.

Paper constants are the defaults (cited); our own choices say why. Robot
geometry is *not* defaulted here: it comes from the robot (for the twin,
``twin.model.table1`` computes it from the compiled model).
"""

from __future__ import annotations

import dataclasses
import math

LIMBS = ("LF", "RF", "LH", "RH")  # the limb names and their order, everywhere
LOCOMOTION_LAWS = ("paper", "front_rear")  # ControlConfig.locomotion_law
CONTROLLERS = ("protected", "paper")  # ControlConfig.controller
OUTRIGGER_LIMIT_RAD = 0.088  # paper: the outriggers keep |phi_b| <= 0.088 rad (Table I measures the model's)
FORELIMBS = ("LF", "RF")
HINDLIMBS = ("LH", "RH")


@dataclasses.dataclass(frozen=True)
class PlanarChain:
    """A sagittal limb: link vectors (x forward, z up) in the zero pose, joint limits.

    Attributes:
        links_m: vector from each joint to the next (the last one to P_a), metres.
        lower_rad, upper_rad: joint limits, rad.
    """

    links_m: tuple
    lower_rad: tuple
    upper_rad: tuple


@dataclasses.dataclass(frozen=True)
class RobotGeometry:
    """What the controller must know of the robot (paper Table I and the limbs).

    Attributes:
        m_kg: total mass m. h_m: CoG height h. l_eq_m: E2PMD-LIP length.
        omega_rps: E2PMD-LIP natural frequency omega.
        l_m, l_f_m: wheelbase L and front-contact-to-CoG L_f.
        r_r_m: rear wheel radius R_r.
        l_h_m: shoulder / hip height above the ground per limb (l_h_j).
        l_w_m: lateral offset of the shoulders / hips (l_w).
        forelimb, hindlimb: the sagittal chains.
        outrigger_rad: roll at which the outriggers touch.
        m_lateral_rear_kg: effective mass for a lateral force at the rear contact.
        m_forward_kg: effective mass for the forward drive.
        full_lean_d_mps2: the running model's disturbance d (Eq. (state_eq_run)) of the rider's full
            lean held still, g dy / h with dy the CoG's lateral shift (0 riderless).
        lean_set_d_mps2: the governor's disturbance bound D (control/governor.py): the full lean of
            the heaviest rider admitted (0 riderless).
    """

    m_kg: float
    h_m: float
    l_eq_m: float
    omega_rps: float
    l_m: float
    l_f_m: float
    r_r_m: float
    l_h_m: dict
    l_w_m: float
    forelimb: PlanarChain
    hindlimb: PlanarChain
    m_lateral_rear_kg: float
    m_forward_kg: float
    outrigger_rad: float = OUTRIGGER_LIMIT_RAD
    imu_height_m: float = 0.0  # the IMU above the wheels' contact line (for the attitude estimator)
    imu_ahead_m: float = 0.0  # the IMU ahead of the CoG along x: in a turn its lateral velocity is V_oy + r x this
    full_lean_d_mps2: float = 0.0
    lean_set_d_mps2: float = 0.0


@dataclasses.dataclass(frozen=True)
class GaitConfig:
    """CPG and gait selection, paper Sec. III-A and Table II."""

    pi_over_w_traj_per_m: float = 3.5  # paper: pi / w_traj set to 3.5
    eps_v_mps: float = 0.05  # Table II stop threshold epsilon_v
    v_th_mps: float = 1.5  # Table II trot / gallop threshold v_th
    # Hysteresis half-band around each threshold, so that a V_ox dwelling at a
    # threshold with sensor noise (~0.01 m/s here) cannot make the gait chatter.
    hysteresis_mps: float = 0.04
    gait_dwell_s: float = 0.2  # a new gait must be wanted this long before it is taken
    k_theta_per_s: float = -0.5  # paper: K_theta = -0.5
    limb_rate_hz: float = 200.0  # on average: every 2nd or 3rd balance tick at 500 Hz


@dataclasses.dataclass(frozen=True)
class TrajectoryConfig:
    """Toe trajectories (paper Sec. III-B); the paper's figure is missing, these are ours."""

    # Stance strokes (toe travel relative to the limb root). Eq. (theta_CPG) with pi/w_traj = 3.5
    # advances a cycle per 2 pi / 3.5 = 1.80 m of ground, so a toe that stands still on the
    # ground needs stroke = stance fraction x 1.80 m; the paper's 50 % stance would need 0.90 m,
    # beyond these legs (reach at the stance depth with the sole level: fore -0.16..0.48 m, less
    # in front with the toe-down touchdown pitch at the fore ankle's 1.2 rad limit; hind +-0.34 m).
    # So the strokes are what the legs reach with margin (tests/test_control_limbs.py; a longer fore
    # stroke straightens the low-side elbow in a rolled turn and its sole strikes the ground), and
    # each limb's stance fraction follows from its stroke (trajectory.stance_fraction): 0.23 fore,
    # 0.32 hind. Hind longer, as the paper's.
    w_traj_fore_m: float = 0.42
    w_traj_hind_m: float = 0.58
    x_center_fore_m: float = 0.12  # stroke centre ahead of the shoulder
    x_center_hind_m: float = 0.0
    swing_height_fore_m: float = 0.10
    # The swing leaves and meets the stance at this fraction of the stance toe velocity (trajectory.py):
    # at 0 the limb's momentum jumps at every lift-off and touch-down, which shakes the trunk and hides
    # the fore-aft perturbation (ride scenario: correlation 0.26); at 0.5 the overshoot past the stroke
    # and the swing's reversal rock the gallop over a 110 kg rider (measured). 0.3: correlation 0.37-0.41
    # for 45-110 kg riders, an overshoot of 0.074 x the stroke (3-4 cm).
    swing_end_speed_fraction: float = 0.3
    # The limb servos' nominal spec (kp 1500 N m/rad, kv 60 N m s/rad) lags a moving target by
    # kv/kp = 0.04 s; the toe target is taken this far ahead in phase (control/limbs.py).
    servo_lead_s: float = 0.04
    swing_height_hind_m: float = 0.12
    # Hind swing rises early (heel-first walkers, paper refs toe_traj1/2): the
    # swing time is warped so that the sine's peak comes at this fraction.
    hind_swing_peak_fraction: float = 0.3
    l_clr_m: float = -0.05  # paper: l_clr = -0.05 m (sole 0.05 m above the ground)
    sole_pitch_touchdown_rad: float = 0.30  # toe-down before contact: toe-first forelimbs
    sole_pitch_liftoff_rad: float = -0.25  # heel-up at lift-off
    # Support posture: feet 2 mm into the ground (they hover 0.05 m above it in stance), carrying
    # about a quarter of the weight while the tyres keep enough load for the balance law.
    support_depth_extra_m: float = 0.052


@dataclasses.dataclass(frozen=True)
class NeckConfig:
    """Neck motion, paper Sec. III-C; yaw is our expressive choice."""

    g_neck_rad: float = 0.035  # paper: G_neck = 0.035 rad
    yaw_gain_s: float = 0.35  # neck yaw per yaw rate: the head looks into the turn
    yaw_limit_rad: float = 0.4


@dataclasses.dataclass(frozen=True)
class ForeAftConfig:
    """Fore-aft perturbation, paper Sec. III-D (Winter's AP ground reaction force)."""

    accel_amplitude_mps2: float = 0.25  # peak per-limb acceleration command
    enabled: bool = True


@dataclasses.dataclass(frozen=True)
class BalanceConfig:
    """Gains of the two balance laws (paper Sec. IV); poles are our choice."""

    standstill_dcm_pole: float = -3.0  # DCM pole omega - K_xi/omega, so K_xi = omega (omega - pole)
    # The completions of the standstill law in the protected controller (ours, derived;
    # control/standstill.py): the P1yd feed-forward omega^2 P1yd, without which Eq. (u_DCM) settles P1y
    # at K_xi/(K_xi - omega^2) P1yd, and the support feedback u += K_s V_s + K_i X_s, which brings the
    # sideways-rolling rear wheel to rest where it stood (poles -3, -0.74 +- 0.39j, -0.81).
    standstill_support_velocity_gain_per_s: float = 0.7
    standstill_support_position_gain_per_s2: float = 0.19
    standstill_support_integrate_below_mps: float = 0.3  # X_s integrates only while |V_s| is below this
    standstill_support_position_max_m: float = 1.5  # anti-windup of X_s (a full 0.3 rad lean needs ~1.2 m)
    standstill_p1yd_free_m: float = 0.005  # the support feedback fades out as |P1yd| grows to this
    # The standing turn (ours, control/standstill.py): at standstill the grip's (or the remote's) steer
    # turns the robot in place, the support feedback tracking standstill.standing_turn_support_velocity.
    standing_turn_rate_rps: float = 0.35  # full steer: a U-turn in 9 s, within the start's 0.2 rad/s in 0.3 s
    standing_turn_accel_rps2: float = 0.5  # the request's ramp: the support speeds up without a lurch
    standing_turn_deadband: float = 0.05  # of the steer: 5x the grip sensor's noise, so a resting hand does not turn
    lambda1: float = -4.0  # locomotion poles lambda1, lambda2 (lambda3 = -omega)
    lambda2: float = -5.0
    k_dob_per_s: float = 5.0  # K_DOB of Eq. (V_by_DOB)
    k_vef_per_s: float = 1.0  # K_VEF: pull of the desired state back to the regulated one
    v_limb_max_mps: float = 2.2  # paper: V_ox_limb = 2.2 m/s
    pole_zero_margin: float = 0.8  # speed never above this fraction of L_f omega
    steer_rate_max_rps: float = 6.0
    # Share of that rate the drive's own push on V_ry may use (locomotion.feasible_forward_accel, ours;
    # protected controller only).
    drive_steer_rate_share: float = 0.5
    locomotion_steer_max_rad: float = 0.9
    min_rolling_speed_mps: float = 0.15  # |R_r omega_r cos delta_r| floor in the steering law
    wheel_accel_filter_hz: float = 20.0  # low-pass for omega_r dot


@dataclasses.dataclass(frozen=True)
class DriveConfig:
    """Rider and remote inputs (paper Sec. II)."""

    tau_drive_max_nm: float = 200.0  # rear motor limit
    tau_rider_max_nm: float = 60.0  # full grip-bar pull
    tau_brake_max_nm: float = 90.0  # full push
    coast_drag_nm_per_mps: float = 12.0  # grip at rest: about 0.3 m/s^2 of drag at 1.5 m/s
    front_steer_max_rad: float = 0.3  # front wheel range
    front_steer_gain_rad: float = 0.15  # delta_f per unit steering torque: small, as the paper says
    speed_limit_gain_nm_per_mps: float = 400.0  # torque cut above the speed limit
    remote_speed_max_mps: float = 1.5  # remote throttle 1.0 = this speed
    remote_speed_gain_nm_per_mps: float = 150.0
    # The remote's speed request moves at most this fast (a wireless controller's ramp): a throttle let
    # go at 1 m/s braked at 2 m/s^2 with full steer held, faster than the governor's frozen-speed model.
    remote_accel_mps2: float = 0.5
    p1yd_max_m: float = 0.08


@dataclasses.dataclass(frozen=True)
class GovernorConfig:
    """The protection layer's constants (ours, control/governor.py, docs/governor.md): all of them."""

    # The model's roll bound as a share of the outrigger angle (0.088 rad -> 0.048 rad): the other
    # 0.040 rad is the model-mismatch margin for the rider's reaction to a thrown lean
    # (docs/governor_margin.py; 0.010 rad short at the top speed, docs/governor.md).
    roll_limit_fraction: float = 0.545
    # The model's rear steer bound, 0.3 rad inside the steering law's 0.9 rad clamp: the rear steer's
    # departure from the model under thrown leans (docs/governor_margin.py) stays off the clamp.
    rear_steer_limit_rad: float = 0.6
    # Share of the steering law's rate limit the prediction may use; the rest follows omega_r_dot's term.
    rear_steer_rate_share: float = 0.6
    # The disturbance set: any lean of the heaviest rider admitted within this share of the lean's
    # range, in any time course (1.0: a full lean thrown to the other side at any instant).
    lean_set_share: float = 1.0
    horizon_s: float = 4.0  # past the slowest closed-loop pole's settling (-omega: e^-12 by 4 s)
    sample_s: float = 0.05  # prediction spacing after the first 0.2 s (which is sampled every 0.01 s)
    steer_servo_s: float = 0.03  # the front steering servo's time constant in the model
    front_steer_rate_rps: float = 0.6  # the front steer command's rate: full grip steer (0.15 rad) in 0.25 s
    v_min_mps: float = 0.2  # the grid's lowest speed: the locomotion law's lowest (ModeConfig.locomotion_on_speed_mps)
    v_step_mps: float = 0.1  # the speed grid's spacing; the frozen-speed model holds across one step
    disturbance_filter_s: float = 1.0  # d_slow follows the observer at 1/K_VEF, the VEF's own pace
    # Below this speed a full lean saturates the rear steer before it rolls the robot far (Eq. (K_P)'s
    # response to d: delta_r grows as V_ox falls, phi_b as it rises): there, outside the set, the speed
    # limit may rise and the drive at the rear steer's clamp may accelerate; above it neither.
    crawl_speed_mps: float = 0.5
    # The speed limit moves toward the governed grid speed no faster than this: a limit stepping between
    # grid speeds at every tick made the drive torque chatter by +-50 N m at the top speed.
    speed_limit_rate_mps2: float = 0.5
    period_s: float = 0.02  # the governor decides at 50 Hz, inside its predictions' 0.01-0.05 s spacing
    # A remote lean held at standstill spins the robot up without bound; from half this yaw rate it gives way (standstill.spin_share).
    standstill_spin_max_rps: float = 1.2


@dataclasses.dataclass(frozen=True)
class RoadConfig:
    """The road-tilt filter (ours, control/road.py): the cross slope the protected controller's roll bound takes off."""

    tilt_prior_rad: float = 0.035  # the road's gradient before the robot has turned: the 2 deg cant the twin is ridden on
    pitch_prior_rad: float = 0.01  # the chassis' own pitch on the road (IMU mounting, tyres): small, and learned
    pitch_noise_rad: float = 0.005  # the pitch estimate's error per sample: 0.001 rad typical, 0.006 peaks for a second after a hard swing
    memory_s: float = 20.0  # the road changes over this (about 20 m at 1 m/s); a gyro bias turns the frame slowly
    update_s: float = 0.5  # a pitch sample twice per the attitude filter's time constant: closer samples share their errors


@dataclasses.dataclass(frozen=True)
class FrontRearConfig:
    """The opt-in locomotion law with both steered wheels (ours, control/front_rear.py).

    The numbers were chosen on lean steps (0 -> 0.3 and -0.3 -> +0.3 rad) at 0.6-2.2 m/s with
    45-110 kg riders in MuJoCo (control/README.md).
    """

    active_above_mps: float = 0.45  # the law takes over from the paper's above this speed ...
    inactive_below_mps: float = 0.3  # ... and hands back below this (hysteresis)
    # LQR weights, per unit of each state and input squared (P1y in m, W and V_ry in m/s, delta_f in rad, q in m s).
    w_p1y: float = 400.0
    w_w: float = 1.0
    w_v_ry: float = 100.0  # at speed a steady turn is the front wheel's, the rear stays near straight
    w_delta_f: float = 1.0
    w_q: float = 400.0
    r_u_r: float = 1.0
    r_u_f: float = 1.0
    # Below full_authority_speed the integral's weight falls and the front's input weight rises as
    # (V/full_authority_speed)^authority_exponent: the front's authority is V^2/L.
    full_authority_speed_mps: float = 2.0
    authority_exponent: float = 6.0
    rear_straight_speed_mps: float = 3.0  # w_v_ry fades in as (V/this)^2: at a crawl the rear balances
    grid_min_mps: float = 0.2
    grid_max_mps: float = 2.4
    grid_step_mps: float = 0.05
    front_steer_rate_max_rps: float = 3.0
    integral_max_ms: float = 0.05
    target_filter_s: float = 0.3  # P1y* follows the steer with this lag
    # The steady turn's share of the front wheel's 0.3 rad (the rest is for balancing), faded in
    # between these speeds: below, a lean is carried by the body, not turned.
    turn_steer_max_rad: float = 0.1
    turn_ramp_start_mps: float = 1.2
    turn_ramp_end_mps: float = 1.6
    steer_turn_max_rad: float = 0.2  # the rider's steer may turn the front wheel this far in a steady turn, at any speed
    stand_up_horizon_s: float = 1.0  # braking: the turn is sized for the speed this much later
    brake_lean_full_rad: float = 0.02  # full brake below this roll ...
    brake_lean_min_rad: float = 0.05  # ... brake_share_min of it above this
    brake_share_min: float = 0.3


@dataclasses.dataclass(frozen=True)
class ModeConfig:
    """The mode state machine (ours: the paper's Fig. 5 is missing)."""

    throttle_start: float = 0.05  # throttle that starts the standstill -> locomotion transition
    locomotion_on_speed_mps: float = 0.2  # enter the locomotion law above this
    locomotion_on_steer_rad: float = 0.6  # ... and with |delta_r| below this (cos 0.83: the law is well-conditioned)
    # ... or above this speed with |delta_r| up to the locomotion clamp: a transition rolling with the
    # wheel turned runs away (each turn throws the mass outward), and only the steering law models that.
    locomotion_on_fast_speed_mps: float = 0.2
    locomotion_on_fast_steer_rad: float = 0.9
    locomotion_off_speed_mps: float = 0.15  # below this with no throttle: go back to standstill
    # While delta_r travels, part of the forward torque pushes sideways: capped so the balance torque dominates.
    transition_forward_torque_max_nm: float = 40.0
    # A start waits for |P1y| and the DCM |P1y + P1y_dot/omega| below this: a roll carried into a start
    # is carried onto an outrigger. Above a full lean's own offset of P1y (0.011 m).
    start_dcm_max_m: float = 0.015
    # ... and for the spin to be slow: once rolling at the hand-over's 0.4-0.5 m/s its pull V_ox r must
    # stay below a full lean's 0.096 m/s^2.
    start_yaw_rate_max_rps: float = 0.2
    # ... and a start from inside a transition (going again during a stop, a stall) waits the same.
    restart_waits: bool = True
    # ... and until the wheel has turned within locomotion_on_steer_rad a start goes back to a stop when
    # the body stops being upright or still: swung through delta_r = 0 the wheel has no lateral authority.
    start_waits_until_turned: bool = True
    # ... past this multiple of the wait's bounds only: a plain start's own motion crosses them for a tick.
    start_abort_margin: float = 2.0
    # The mode machine reads the rear wheel's speed slew-limited to this multiple of the fastest a
    # grounded wheel can change it, tau_max / (m_y R_r): a wheel lifted on an outrigger is no speed over ground.
    ground_wheel_accel_margin: float = 2.0
    transition_goal_gain_per_s: float = 1.5  # weak pull of delta_r toward the mode's goal angle
    stop_brake_gain_nm_per_mps: float = 120.0
    standstill_steer_tolerance_rad: float = 0.03
    # Locomotion that has stalled (V_ox below this though the rider drives) goes back to the
    # transition: the steering law has no authority without rolling speed.
    locomotion_stall_speed_mps: float = 0.08
    transition_lateral_authority_min: float = 0.5  # |sin delta_r| down to which the torque keeps full lateral authority
    # Fallen (ours): well past the 0.088 rad outriggers, where the robot rolls onto its side.
    fallen_roll_rad: float = 0.25
    fallen_outrigger_rad: float = 0.12  # past the outriggers (they touch at 0.088 rad) ...
    fallen_capture_roll_rad: float = 0.40  # ... and rolling over so fast that phi + phi_dot/omega is past this


@dataclasses.dataclass(frozen=True)
class ControlConfig:
    """Everything the controller is configured with."""

    gait: GaitConfig = GaitConfig()
    trajectory: TrajectoryConfig = TrajectoryConfig()
    neck: NeckConfig = NeckConfig()
    fore_aft: ForeAftConfig = ForeAftConfig()
    balance: BalanceConfig = BalanceConfig()
    drive: DriveConfig = DriveConfig()
    mode: ModeConfig = ModeConfig()
    governor: GovernorConfig = GovernorConfig()
    road: RoadConfig = RoadConfig()
    front_rear: FrontRearConfig = FrontRearConfig()
    # "protected": the paper's laws with the protection layer (control/governor.py); "paper": the
    # paper's laws as published, with only its gaps filled (the mode machine, fallen).
    controller: str = "protected"
    # "paper": Eq. (u_run) with the VEF; "front_rear": both steered wheels balance above
    # front_rear.active_above_mps (control/front_rear.py, ours; with the protected controller only).
    locomotion_law: str = "paper"
    # Where phi_b and pitch come from: "estimator" (our complementary filter of the gyro and the
    # accelerometer, control/attitude.py) or "imu" (the IMU's own attitude output, for comparison).
    attitude_source: str = "estimator"
    attitude_filter_s: float = 1.0
    vef_enabled: bool = True
    balance_rate_hz: float = 500.0  # the twin samples sensors and runs balance at this rate

    def replace(self, **changes) -> "ControlConfig":
        return dataclasses.replace(self, **changes)


def speed_limit_mps(geometry: RobotGeometry, balance: BalanceConfig) -> float:
    """min(2.2 m/s, margin x L_f omega): the speed the locomotion law may run at."""
    return min(balance.v_limb_max_mps, balance.pole_zero_margin * geometry.l_f_m * geometry.omega_rps)


def wrap_pi(angle_rad: float) -> float:
    """Wrap to (-pi, pi]."""
    return math.atan2(math.sin(angle_rad), math.cos(angle_rad))
