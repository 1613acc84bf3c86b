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
    full_lean_d_mps2: float = 0.0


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
    # kv/kp = 0.04 s; the toe target is taken this far ahead in phase (controller._limbs).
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
    # Eq. (u_DCM) alone settles P1y at K_xi/(K_xi - omega^2) P1yd (about 2 P1yd
    # with these poles); adding u_ff = omega^2 P1yd, the support acceleration
    # that holds the mass at P1yd, makes P1y settle at P1yd. False = the paper's law.
    p1yd_feedforward: bool = True
    # Ours (standstill.support_feedback): u += K_s V_s + K_i X_s at standstill brings the support
    # (the sideways-rolling rear wheel) to rest where it stood; poles -3, -0.74 +- 0.39j, -0.81.
    standstill_support_velocity_gain_per_s: float = 0.7
    standstill_support_position_gain_per_s2: float = 0.19
    standstill_support_integrate_below_mps: float = 0.3  # X_s integrates only while |V_s| is below this
    standstill_support_position_max_m: float = 1.5  # anti-windup of X_s (a full 0.3 rad lean needs ~1.2 m)
    standstill_p1yd_free_m: float = 0.005  # ... faded out as |P1yd| grows to this
    # A lean request held at standstill spins the robot up without bound (standstill.spin_share,
    # ours): from half this yaw rate it gives way, wholly at it, and the support feedback takes the
    # spin back down. Above the 0.73 rad/s that the riderless scenario's +-0.05 m steps reach.
    standstill_spin_max_rps: float = 1.2
    lambda1: float = -4.0  # locomotion poles lambda1, lambda2 (lambda3 = -omega)
    lambda2: float = -5.0
    k_dob_per_s: float = 5.0  # K_DOB of Eq. (V_by_DOB)
    k_vef_per_s: float = 1.0  # K_VEF: pull of the desired state back to the regulated one
    v_limb_max_mps: float = 2.2  # paper: V_ox_limb = 2.2 m/s
    pole_zero_margin: float = 0.8  # speed never above this fraction of L_f omega
    steer_rate_max_rps: float = 6.0
    # Share of that rate the drive's own push on V_ry may use (locomotion.feasible_forward_accel, ours).
    drive_steer_rate_share: float = 0.5
    locomotion_steer_max_rad: float = 0.9
    # Ours (Controller._with_clamp_drive): with the rear steer at that clamp and the law asking for
    # more, the drive takes over. At a crawl it delivers Eq. (u_run)'s V_ry_dot
    # (locomotion.clamp_drive_torque) instead of the rider's torque; faster it brakes at least as a
    # full push of the grip (DriveConfig.tau_brake_max_nm); the crawl's share is whole below the
    # first speed and gone above the second. (A start handed over at 0.4 m/s with the wheel still
    # at 0.7-0.9 rad held the clamp for 1-2 s and rolled onto an outrigger; a turn at 1.5-2 m/s that
    # saturated the steer rolled over. control/README.md and docs/ROBUSTNESS.md give the figures.)
    clamp_drive: bool = True
    clamp_drive_full_below_mps: float = 0.4
    clamp_drive_none_above_mps: float = 0.6
    # Ours (Controller._clamp_crab, eleventh session): while the rear steer is at that clamp with the
    # law asking for more, the front wheel steers toward the rear wheel's side at the envelope's
    # servo rate (EnvelopeConfig.delta_f_rate_max_rps), over the rider's steer, and back after. Both
    # wheels turned one way move the support sideways without the yaw whose outward push a turned
    # rear wheel alone brings (V_oy = (L_f/L) V_ry + (L_r/L) V_ox delta_f, r = (V_ox delta_f - V_ry)/L).
    clamp_crab: bool = True
    # ... and the rider's steer away from the crab's side is held at 0 while it acts (ours, fifteenth
    # session): turned against the rear wheel, the front wheel moves the support back, V_oy's
    # (L_r/L) V_ox delta_f, and tightens the yaw. At a crawl the envelope allows the whole range
    # (V_ox^2/L is small): in aggressive #65 a full steer took the crab's -0.21 rad back to 0 in 1 s.
    clamp_crab_holds_steer: bool = True
    # Ours (Controller._rear_steer_and_fore_aft, fifteenth session): held at that clamp at a crawl,
    # the clamp widens at clamp_widen_rate_rps up to clamp_widen_max_rad more, and narrows at the
    # same rate when the law lets go or the robot is faster. The clamp drive holds such a crawl
    # near 0.55 m/s, where the rear wheel at 0.9 rad holds |omega xi + d| only to
    # V_ox (L_f omega - V_ox) tan(delta_r) / L: tan 1.1 / tan 0.9 = 1.6x more. A wider clamp at
    # once let a lean flipped at 0.5-0.8 m/s swing the wheel to 1.1 rad (aggressive 0-39: 38 -> 28).
    clamp_widen_max_rad: float = 0.2
    clamp_widen_rate_rps: float = 0.2
    clamp_widen_below_mps: float = 0.6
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
    p1yd_max_m: float = 0.08


@dataclasses.dataclass(frozen=True)
class EnvelopeConfig:
    """Envelope protection (ours, control/envelope.py): the roll budget and the front steer's rate."""

    enabled: bool = True
    # The governor keeps the predicted steady-state roll within this fraction of the
    # outrigger angle (0.088 rad -> 0.055 rad): the rest is for transients and noise. 0.68
    # (0.060 rad) until the seventeenth session: the aggressive rider's contacts were touches
    # (0.088-0.094 rad) of full leans released or flipped at 0.5-1.5 m/s (docs/ROBUSTNESS.md).
    roll_budget_fraction: float = 0.62
    delta_f_rate_max_rps: float = 0.6  # full grip steer (0.15 rad) in 0.25 s
    # ... and slower with speed (envelope.delta_f_rate_limit_rps, ours): the steer's rate term
    # (L_r/L) V_ox delta_f_dot pushes the pendulum like a lean; held to about half a full lean's
    # d = omega^2 e = 0.096 m/s^2. 0.6 rad/s up to 0.22 m/s, 0.15 rad/s at 0.9 m/s, 0.07 at 2 m/s.
    steer_rate_accel_max_mps2: float = 0.05
    # Time constant of the disturbance estimate the governor predicts with: 1/K_VEF,
    # the rate at which the VEF itself follows the disturbance.
    disturbance_filter_s: float = 1.0
    # The steady rear steer the governor allows: 0.55 of the locomotion law's 0.9 rad clamp, the
    # rest for transients (cos 0.5 = 0.88: the steering law stays well-conditioned). 0.6 until the
    # eighteenth session: most of the aggressive rider's last contacts were heavy riders at a crawl
    # flipping a full lean and full steer, and a turn held at 0.6 rad left 0.3 rad of the clamp for
    # the flip; the rear steer swung clamp to clamp (docs/ROBUSTNESS.md). Of the seventeenth
    # campaign's 11 failing aggressive rides 0.45 / 0.5 / 0.55 rad freed 7 / 9 / 8 (0.45 and 0.55
    # each with a new roll past 0.2 rad), and 0.5 rode aggressive 0-79 all contact-free (77 with 0.6).
    rear_steer_ss_max_rad: float = 0.5
    # The rider's (and the remote's) steer may bring the predicted steady roll to this share of the
    # budget (0.75 x 0.060 = 0.045 rad). A full-steer step overshoots its steady roll in MuJoCo by
    # 1.17-1.40x at 1.3-2.0 m/s (the linear model: a few percent), which took the whole budget to
    # 0.070-0.076 rad, 12 mrad from the outriggers; the share keeps the peak near the budget.
    steer_budget_share: float = 0.75
    # The roll brake (envelope.roll_brake_share, ours): above roll_brake_above_mps, a measured
    # |phi_b| past the roll budget that is still growing brakes, with the motor's whole torque by
    # roll_brake_full_share x the budget (0.078 rad, 10 mrad before the outriggers). The governor
    # bounds a predicted steady state; MuJoCo's roll under a held lean at speed creeps past it
    # (docs/ROBUSTNESS.md), and slowing down shrinks that response (1/(L_f omega - V_ox)). From the
    # budget, not below: full steer's steady turn rolls 1.1-1.15x its 0.75 share (0.050 rad) and a
    # brake from 0.6x the budget made such a turn surge (1.5 -> 0.6 -> 1.5 m/s every 3.6 s).
    # Not at a crawl: there the rear steer's clamp drive balances with the same motor.
    roll_brake_from_share: float = 1.0
    roll_brake_full_share: float = 1.3
    roll_brake_above_mps: float = 0.6
    # A held disturbance (a lean, a slope) may use this share of the budget at the speed limit
    # (Envelope.speed_allowance_mps, ours); the rest is room for the lean to be reversed, the
    # aggressive rider's habit: a full lean flipped to the other side at the limit is a step of
    # twice the lean. Full throttle, a full lean held 4 s and flipped (tests/test_lean_room.py):
    # peak |phi_b| 0.089 rad and 7 outrigger contacts with 0.8 (the held lean at 1.68 m/s), 0.088
    # with 0.6, 0.084 with 0.45, 0.064 with 0.35 (at 0.80 m/s). A third of a full lean still allows
    # 1.96 m/s, two thirds 1.31 m/s (docs/ROBUSTNESS.md, eighth session).
    held_disturbance_share: float = 0.35
    # Lean memory (Envelope.speed_allowance_mps, ours, eleventh session): the largest held
    # disturbance of the last lean_memory_s (peak-hold of its slow part, fading with that time
    # constant), thrown again at once from upright, may use this share of the budget at the speed
    # limit. A rider who throws full leans is slowed (full leans of 45-105 kg riders, d = 0.10-0.18
    # m/s^2 measured: 1.87-1.30 m/s); one who has not keeps the paper's 2.2 m/s. Full-lean steps at
    # 1.6-2.2 m/s were two thirds of the aggressive rider's first contacts (docs/ROBUSTNESS.md,
    # eleventh session).
    lean_memory_share: float = 1.0
    lean_memory_s: float = 30.0
    # The memory's prior (ours, fourteenth session): each ride begins as if the rider it was told of
    # had just held a full lean (this share of RobotGeometry.full_lean_d_mps2: 0.116 m/s^2 for the
    # nominal 70 kg rider), fading as any remembered lean does. A newcomer's first full lean thrown at
    # 1.6-2.2 m/s was all eleven of the thirteenth campaign's newcomer contacts, six in the first 11
    # s, while the memory had seen nothing: the top speed now rises from 1.76 m/s to the paper's
    # 2.2 m/s over the first ~20 s instead (docs/ROBUSTNESS.md, fourteenth session). 0: off.
    lean_memory_prior_share: float = 1.0
    # The remote's P1yd moves toward its target at this rate in locomotion (ours): full range
    # (0.065 m) in 1.3 s. A P1yd step is a step of the desired lean the steering law must first
    # steer away from to reach; at 0.7-1 m/s with the turn it asks for, the rear steer swung
    # across and the roll overshot the steady state by ~60 % to the outriggers (all five riderless
    # contacts of the fifteenth campaign, each a P1yd step with steer). With 0.25 (until the
    # fifteenth session) they touched; with 0.1 three still did; with 0.05 none, and the riderless
    # campaign went from 195 to 199 of 200 contact-free (docs/ROBUSTNESS.md, sixteenth session).
    # At standstill P1yd is not rate limited (Envelope.step_standstill): the DCM law of Eq. (u_DCM)
    # takes its steps.
    p1yd_rate_max_mps: float = 0.05
    # Feed delta_f into the observer's model (Eq. (V_by_DOB)), so the VEF does not
    # amplify the rider's own steering (False: the paper's footnote read literally).
    delta_f_feedforward: bool = True


@dataclasses.dataclass(frozen=True)
class FrontRearConfig:
    """The opt-in locomotion law with both steered wheels (ours, control/front_rear.py).

    The numbers were chosen on lean steps (0 -> 0.3 and -0.3 -> +0.3 rad) at 0.6-2.2 m/s with
    45-110 kg riders in MuJoCo (docs/ROBUSTNESS.md, fourth session), then checked on campaign rides.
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
    # ... or (ours, issue 15) above this speed with |delta_r| up to the locomotion clamp: a transition
    # that rolls fast with the wheel turned runs away (each turn throws the mass outward, the DCM law
    # turns the wheel further), and only the steering law models that coupling. From 0.4 m/s (the
    # fifth session's); from 0.2, the law's own lowest speed (twelfth session, the default since the
    # thirteenth): a start with a full lean then no longer builds roll between 0.2 and 0.4 m/s
    # (aggressive #10: 0.006 -> 0.020 rad in 0.2 s, then the clamp); the first 80 aggressive rides
    # went from 42 to 59 contact-free (docs/ROBUSTNESS.md, twelfth and thirteenth sessions).
    locomotion_on_fast_speed_mps: float = 0.2
    locomotion_on_fast_steer_rad: float = 0.9
    locomotion_off_speed_mps: float = 0.15  # below this with no throttle: go back to standstill
    # While delta_r travels, part of the forward torque pushes sideways; cap it so
    # that the balance torque dominates until the locomotion law takes over.
    transition_forward_torque_max_nm: float = 40.0
    # A start waits until |P1y| and the standstill DCM |P1y + P1y_dot/omega| are below this (ours): full throttle
    # the instant a hard stop reached standstill, still rolled 0.03 rad, carried that roll into the
    # start and onto an outrigger. Above a full lean's own offset of P1y (0.011 m).
    start_dcm_max_m: float = 0.015
    # ... and for the robot to have stopped spinning: a hard stop from a leaned turn can end at
    # standstill with the rear wheel still driving sideways at 2 m/s, the robot pirouetting about
    # its front contact at 1.3 rad/s (the DCM law balances that spin); a start then turns that
    # wheel speed into forward speed at once and the spin's centripetal pull r^2 L_r (1 m/s^2,
    # ten full leans) threw the robot over. r^2 L_r below a full lean's 0.096 m/s^2: r < 0.4 rad/s.
    # That bounds the spin at standstill; once rolling, the spin's pull is V_ox r, and the start
    # handed over at 0.4-0.5 m/s: V_ox r below a full lean there needs r < 0.2 rad/s (eighth
    # session: with 0.4 a start at 0.27 rad/s reached locomotion with the rear steer at its clamp).
    start_yaw_rate_max_rps: float = 0.2
    # ... and a start from inside a transition waits the same (ours, ninth session): going again
    # during a stop, and a stall in locomotion (on an outrigger, the lifted rear wheel reads as
    # one), bypassed the wait; all five capsizes of the eighth session's campaign started that way,
    # on an outrigger or spinning. Not upright or not still, a stall is a stop; a stop asked to go
    # again goes on to standstill. False: the eighth session's machine (ablations).
    restart_waits: bool = True
    # ... and until the rear wheel has turned within locomotion_on_steer_rad a start goes back to a
    # stop when the body stops being upright or still (ours, twelfth session): a lean thrown as the
    # throttle opens swung the wheel through delta_r = 0, where it has no lateral authority, and
    # the start handed over with the body already thrown (the first 40 aggressive rides: 31 -> 37
    # contact-free, at the cost of waiting: 4 -> 15 s per minute). The default since the thirteenth
    # session, with start_abort_margin below (docs/ROBUSTNESS.md).
    start_waits_until_turned: bool = True
    # ... and it goes back only when the body leaves this multiple of the wait's bounds (ours,
    # thirteenth session): at 1x a plain start's own motion crossed the DCM bound for a tick and
    # went back for 0.2 s, and on the cant the standing robot turned on while its start flickered.
    start_abort_margin: float = 2.0
    # The mode machine reads the rear wheel's speed slew-limited to this multiple
    # of the fastest a grounded wheel can change it, tau_max / (m_y R_r) (Table I; ours, tenth
    # session): a lifted wheel's speed is no speed over ground. 0: the raw speed (ablations).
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
    envelope: EnvelopeConfig = EnvelopeConfig()
    front_rear: FrontRearConfig = FrontRearConfig()
    # "paper": Eq. (u_run) with the VEF and the envelope governor; "front_rear": both steered wheels
    # balance above front_rear.active_above_mps (control/front_rear.py, ours).
    locomotion_law: str = "paper"
    # Where phi_b and pitch come from: "imu" (default: the IMU's own attitude output, MuJoCo's
    # orientation plus noise and bias) or "estimator" (our complementary filter of the gyro and the
    # accelerometer, control/attitude.py); the estimate is published either way. Not yet the default:
    # on the cant a start on the estimate turned the robot round (twin/README.md).
    attitude_source: str = "imu"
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
