"""Envelope protection: keep the closed loop's roll inside a budget for any rider input.

Our addition to the paper (control/README.md, "Envelope protection").

The analysis. The paper leaves delta_f out of Eq. (state_eq_run) (its
footnote) and lets the disturbance observer of Eq. (V_by_DOB) absorb it.
Kinematics of the two steered wheels put it back: the yaw rate is
r = (V_ox delta_f - V_ry) / L, the support under the CoG moves at
V_oy = (L_f/L) V_ry + (L_r/L) V_ox delta_f, and in the heading frame the
pendulum sees the support's acceleration plus the centripetal V_ox r, so with
W = P1y_dot + (L_f/L) V_ry (the paper's V_by as the controller computes it)

    P1y_dot = W - (L_f/L) V_ry
    W_dot   = omega^2 P1y + (V_ox/L) V_ry - (V_ox^2/L) delta_f - (L_r/L) V_ox delta_f_dot + d

which is Eq. (state_eq_run) plus the delta_f terms and a disturbance d
(rider lean: omega^2 times the lean's shift of the mass; slope; limbs).
Closed with Eq. (u_run), the steady state is (det = -omega lambda1 lambda2,
independent of V_ox; c = K_V L_f/L + K_ry):

    P1y  = [(V_ox/L)(K_P P1yd + K_V V_byd) - c ((V_ox^2/L) delta_f - d)] / det
    V_ry = [K_P ((V_ox^2/L) delta_f - d) - omega^2 (K_P P1yd + K_V V_byd)] / det

With the VEF as the paper's footnote reads it, the observer takes
-(V_ox^2/L) delta_f for a disturbance and the VEF turns it into
V_byd = d_hat / K_VEF, which multiplies the front steer's effect ~3.5x at
2 m/s (18 rad/s of yaw rate per rad of delta_f): the capsizes of issue 15.

The design, from that analysis:
1. delta_f is fed forward into the observer's model (both of its terms), so the
   VEF adapts the desired state to the rider's weight shift and to real
   disturbances, not to the rider's own steering. The steady state to
   delta_f is then the base loop's, VEF on or off, and the transient peak
   is within a few percent of it above 1 m/s (docs/envelope.md).
2. A governor bounds the predicted steady state: the roll, |phi_ss| <= roll_budget =
   margin x outrigger angle, and the rear steer, |V_ry_ss| <= V_ox tan(delta_r,ss max)
   (at a crawl the rear wheel cannot steer the turn a lean asks for). In order: the remote's
   P1yd, then V_byd (the VEF saturates, and may counteract a lean whose own
   effect exceeds the budget), then delta_f (the rider's steer is clipped to
   what is left of steer_budget_share x the budget, never reversed). Full steer
   therefore turns exactly as tightly as that share allows at every speed (the
   rest is room for its transient, which MuJoCo shows 1.2-1.4x the steady roll),
   and weight shift keeps priority: it is the main way to turn at speed, as in the paper.
3. delta_f is rate limited, so the rate term above stays small: at most the steering servo's
   0.6 rad/s, and slower with speed so that (L_r/L) V_ox delta_f_dot stays within half a full
   lean's d (a full steer reversal at 0.9 m/s peaked at 0.063 rad with 0.6 rad/s, 0.029 with 0.15).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from control.locomotion import running_gains


class SteadyState(typing.NamedTuple):
    """Steady-state response of the locomotion loop (per unit of each input, or totals)."""

    p1y_m: float
    v_ry_mps: float
    yaw_rate_rps: float


def steady_state(
    omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float, lambda1: float, lambda2: float,
    delta_f_rad: float = 0.0, d_mps2: float = 0.0, v_byd_mps: float = 0.0, p1yd_m: float = 0.0,
) -> SteadyState:
    """The closed loop's steady state for constant inputs, Eqs. (state_eq_run), (u_run), (K_P) with delta_f.

    Args:
        delta_f_rad: front steer. d_mps2: disturbance acceleration on V_by (Eq. (V_by_DOB)'s d).
        v_byd_mps: desired V_by from the VEF. p1yd_m: desired P1y.
    """
    k = running_gains(omega_rps, v_ox_mps, l_m, l_f_m, lambda1, lambda2)
    c = k.k_v * l_f_m / l_m + k.k_ry
    det = -omega_rps * lambda1 * lambda2
    reg = k.k_p * p1yd_m + k.k_v * v_byd_mps  # what Eq. (u_run) is regulated to
    drive = (v_ox_mps**2 / l_m) * delta_f_rad - d_mps2  # what the steer and d ask of the pendulum
    p1y = ((v_ox_mps / l_m) * reg - c * drive) / det
    v_ry = (k.k_p * drive - omega_rps**2 * reg) / det
    return SteadyState(p1y, v_ry, (v_ox_mps * delta_f_rad - v_ry) / l_m)


def closed_loop(omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float, lambda1: float, lambda2: float,
                k_dob_per_s: float, k_vef_per_s: float, vef: bool, delta_f_feedforward: bool,
                steer_servo_s: float = 0.03) -> tuple[np.ndarray, np.ndarray]:
    """The linear closed loop for the analysis (docs/envelope.md), as A, B with x_dot = A x + B w.

    x = [P1y, W, V_ry, delta_f, d_hat, V_byd]: Eq. (state_eq_run) with the delta_f terms of the
    module docstring, Eq. (u_run) with the gains of Eq. (K_P), a first-order front steering
    servo (delta_f follows its command with `steer_servo_s`), the observer of Eq. (V_by_DOB)
    (d_hat, with delta_f fed into its model or not) and the VEF (V_byd_dot = d_hat - K_VEF V_byd).
    w = [delta_f command, d]. Without the VEF, d_hat and V_byd are decoupled stable states.
    """
    k = running_gains(omega_rps, v_ox_mps, l_m, l_f_m, lambda1, lambda2)
    v, l, lr = v_ox_mps, l_m, l_m - l_f_m
    a, b = np.zeros((6, 6)), np.zeros((6, 2))
    a[0, 1], a[0, 2] = 1.0, -l_f_m / l
    a[3, 3], b[3, 0] = -1.0 / steer_servo_s, 1.0 / steer_servo_s
    # W_dot = omega^2 P1y + (V/L) V_ry - (V^2/L) delta_f - (L_r/L) V delta_f_dot + d
    w_row = np.zeros(6)
    w_row[0], w_row[2], w_row[3] = omega_rps**2, v / l, -(v**2) / l
    w_row -= (lr / l) * v * a[3]
    w_b = -(lr / l) * v * b[3] + np.array([0.0, 1.0])
    a[1], b[1] = w_row, w_b
    a[2, 0], a[2, 1], a[2, 2] = k.k_p, k.k_v, k.k_ry  # u = V_ry_dot, Eq. (u_run) ...
    if vef:
        a[2, 5] = -k.k_v  # ... regulated to V_byd
        # d_hat_dot = K_DOB (W_dot - model_dot - d_hat), model_dot = omega^2 P1y + (V/L) V_ry (+ delta_f terms)
        resid, resid_b = w_row.copy(), w_b.copy()
        resid[0] -= omega_rps**2
        resid[2] -= v / l
        if delta_f_feedforward:
            resid[3] += v**2 / l
            resid += (lr / l) * v * a[3]
            resid_b += (lr / l) * v * b[3]
        a[4], b[4] = k_dob_per_s * resid, k_dob_per_s * resid_b
        a[4, 4] -= k_dob_per_s
        a[5, 4], a[5, 5] = 1.0, -k_vef_per_s
    else:
        a[4, 4] = a[5, 5] = -1.0
    return a, b


def steady_gains(a: np.ndarray, b: np.ndarray, v_ox_mps: float, l_m: float, l_eq_m: float) -> dict:
    """Steady-state yaw rate, roll and delta_r per unit delta_f command and per unit d (from closed_loop)."""
    xs = -np.linalg.solve(a, b)
    out = {}
    for j, name in enumerate(("delta_f", "d")):
        p1y, v_ry, df = xs[0, j], xs[2, j], xs[3, j]
        out[name] = {"yaw_rate": (v_ox_mps * df - v_ry) / l_m, "roll": -p1y / l_eq_m,
                     "delta_r": v_ry / max(v_ox_mps, 1e-9)}
    return out


def unit_responses(omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float, lambda1: float, lambda2: float):
    """steady_state()'s (P1y, V_ry) per unit P1yd, V_byd, delta_f and d, as four 2-vectors (one gain evaluation)."""
    k = running_gains(omega_rps, v_ox_mps, l_m, l_f_m, lambda1, lambda2)
    c = k.k_v * l_f_m / l_m + k.k_ry
    det = -omega_rps * lambda1 * lambda2
    vl, v2l, w2 = v_ox_mps / l_m, v_ox_mps**2 / l_m, omega_rps**2
    return (np.array([vl * k.k_p, -w2 * k.k_p]) / det, np.array([vl * k.k_v, -w2 * k.k_v]) / det,
            np.array([-c * v2l, k.k_p * v2l]) / det, np.array([c, -k.k_p]) / det)


def delta_f_model_dot(v_ox_mps: float, l_m: float, l_f_m: float, delta_f_rad: float, delta_f_rate_rps: float) -> float:
    """The front steer's part of V_by_dot, m/s^2: -(V_ox^2/L) delta_f - (L_r/L) V_ox delta_f_dot.

    Added to Eq. (V_by_DOB)'s V_by_model_dot (our feedforward; see the module docstring).
    """
    return -(v_ox_mps**2 / l_m) * delta_f_rad - ((l_m - l_f_m) / l_m) * v_ox_mps * delta_f_rate_rps


def interval_for(rest_m: float, gain_m_per_unit: float, limit_m: float) -> tuple[float, float]:
    """Values x with |rest + gain x| <= limit, as (lo, hi); the whole line if gain is ~0."""
    if abs(gain_m_per_unit) < 1e-12:
        return -math.inf, math.inf
    a, b = (-limit_m - rest_m) / gain_m_per_unit, (limit_m - rest_m) / gain_m_per_unit
    return (a, b) if a <= b else (b, a)


def allowed(rest, unit, limits) -> tuple[float, float]:
    """Values x with |rest_i + unit_i x| <= limits_i for every bound i (intersection of intervals).

    If the bounds cannot all hold (rest alone violates one), the interval of the most
    violated bound is used, so that x does the most it can to bring it back.
    """
    lo, hi = -math.inf, math.inf
    worst, worst_excess = None, 0.0
    for r, h, lim in zip(rest, unit, limits):
        a, b = interval_for(float(r), float(h), float(lim))
        lo, hi = max(lo, a), min(hi, b)
        excess = abs(r) - lim
        if excess > worst_excess:
            worst, worst_excess = (a, b), excess
    if lo > hi:
        return worst if worst is not None else (0.5 * (lo + hi), 0.5 * (lo + hi))
    return lo, hi


def clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def roll_brake_share(roll_rad: float, roll_budget_rad: float, from_share: float, full_share: float) -> float:
    """How hard the roll brake acts, 0..1 (ours): 0 below from_share x the roll budget, 1 from
    full_share x the budget, linear between. The governor bounds the steady state that
    Eqs. (state_eq_run), (u_run) predict; this acts on the measured roll when a transient, or a
    response MuJoCo shows larger than the model's, carries it toward the outriggers."""
    lo, hi = from_share * roll_budget_rad, full_share * roll_budget_rad
    if hi <= lo:
        return 0.0
    return clip((abs(roll_rad) - lo) / (hi - lo), 0.0, 1.0)


@dataclasses.dataclass
class EnvelopeStatus:
    """What the envelope did this tick (published in the state as `envelope`)."""

    roll_budget_rad: float = 0.0
    steer_limit_rad: float = 0.0  # |delta_f| allowed now in the rider's direction (front wheel range when not limiting)
    limiting: bool = False
    limited: tuple = ()  # which inputs were limited: "steer", "lean", "p1yd"
    predicted_roll_rad: float = 0.0
    predicted_yaw_rate_rps: float = 0.0


class Envelope:
    """The governor of the module docstring. One per controller; call step() every balance tick."""

    def __init__(self, omega_rps: float, l_m: float, l_f_m: float, l_eq_m: float, lambda1: float, lambda2: float,
                 roll_budget_rad: float, front_steer_max_rad: float, delta_f_rate_max_rps: float,
                 disturbance_filter_s: float, min_speed_mps: float, p1yd_rate_max_mps: float,
                 rear_steer_ss_max_rad: float, steer_budget_share: float = 1.0,
                 steer_rate_accel_max_mps2: float = math.inf, *, held_disturbance_share: float,
                 lean_memory_share: float = 0.0, lean_memory_s: float = 0.0,
                 lean_memory_prior_mps2: float = 0.0) -> None:
        self.omega, self.l, self.l_f, self.l_eq = omega_rps, l_m, l_f_m, l_eq_m
        self.lambda1, self.lambda2 = lambda1, lambda2
        self.roll_budget_rad = roll_budget_rad
        self.p1y_limit_m = l_eq_m * math.sin(roll_budget_rad)  # P1y = -l_eq sin(phi_b)
        self.front_steer_max_rad = front_steer_max_rad
        self.delta_f_rate_max_rps = delta_f_rate_max_rps
        self.disturbance_filter_s = disturbance_filter_s
        # The governor's gains are taken at no less than the locomotion law's lowest speed: the
        # response to V_byd vanishes with V_ox, and an unbounded V_byd at a crawl blew up.
        self.min_speed_mps = min_speed_mps
        self.p1yd_rate_max_mps = p1yd_rate_max_mps
        self.rear_steer_ss_max_rad = rear_steer_ss_max_rad
        self.steer_budget_share = steer_budget_share  # EnvelopeConfig.steer_budget_share
        self.steer_rate_accel_max_mps2 = steer_rate_accel_max_mps2  # EnvelopeConfig.steer_rate_accel_max_mps2
        self.held_disturbance_share = held_disturbance_share  # EnvelopeConfig.held_disturbance_share
        self.lean_memory_share, self.lean_memory_s = lean_memory_share, lean_memory_s  # EnvelopeConfig (0: off)
        self.lean_memory_prior_mps2 = lean_memory_prior_mps2  # where the memory starts (EnvelopeConfig.lean_memory_prior_share)
        self.reset()

    def reset(self) -> None:
        self.delta_f_rad = 0.0
        self.delta_f_rate_rps = 0.0
        self.d_slow_mps2 = 0.0
        self.d_peak_mps2 = self.lean_memory_prior_mps2  # remember_disturbance; a ride begins with its prior
        self._fade_dt, self._fade = None, 0.0  # its per-tick fade, cached per dt
        self.p1yd_m = 0.0
        self.status = EnvelopeStatus(self.roll_budget_rad, self.front_steer_max_rad)

    def set_gains(self, poles: tuple[float, float], roll_budget_rad: float) -> None:
        """Live tuning (control/gains.py): the locomotion poles and the roll budget."""
        self.lambda1, self.lambda2 = poles
        self.roll_budget_rad = roll_budget_rad
        self.p1y_limit_m = self.l_eq * math.sin(roll_budget_rad)
        self.status.roll_budget_rad = roll_budget_rad

    def limit_p1yd(self, p1yd_m: float) -> float:
        """At standstill P1y settles at P1yd: |P1yd| within the budget (Eq. (u_DCM) with the feed-forward)."""
        return clip(p1yd_m, -self.p1y_limit_m, self.p1y_limit_m)

    def rate_limited_p1yd(self, p1yd_m: float, dt_s: float) -> float:
        """P1yd moves toward its target at p1yd_rate_max: a stick flicked to full lean is a lean, not a shove."""
        step = self.p1yd_rate_max_mps * dt_s
        self.p1yd_m += clip(p1yd_m - self.p1yd_m, -step, step)
        return self.p1yd_m

    def speed_allowance_mps(self, v_max_mps: float) -> float:
        """The highest speed (<= v_max) at which the slow disturbance alone (a held lean, a slope)
        uses at most held_disturbance_share of the roll budget: the loop's
        response to it grows steeply with V_ox (Eq. (K_P)'s 1/(L_f omega - V_ox)), so a held full
        lean at top speed is slowed down. The share leaves room for the lean to be reversed.
        Nor faster than the speed at which the largest held disturbance remembered
        (remember_disturbance), thrown again from upright, uses lean_memory_share of it (ours).
        """
        v_held = self._speed_for(abs(self.d_slow_mps2), self.held_disturbance_share, v_max_mps)
        if self.lean_memory_share <= 0.0:
            return v_held
        return min(v_held, self._speed_for(self.d_peak_mps2, self.lean_memory_share, v_max_mps))

    def _speed_for(self, d_mps2: float, share: float, v_max_mps: float) -> float:
        """The highest speed (<= v_max) at which the steady |P1y| to a disturbance d of Eqs.
        (state_eq_run), (u_run) is share x the budget's limit.

        Closed form: |P1y| = c d / |det| with c = (omega-l1)(omega-l2) L_f/(L_f omega - V) + K_ry.
        """
        if d_mps2 < 1e-9:
            return v_max_mps
        w, l1, l2 = self.omega, self.lambda1, self.lambda2
        c_max = share * self.p1y_limit_m * abs(w * l1 * l2) / d_mps2
        k_ry = l1 + l2 - w
        a = (w - l1) * (w - l2) * self.l_f
        if c_max - k_ry <= 0.0:
            return self.min_speed_mps
        return clip(self.l_f * w - a / (c_max - k_ry), self.min_speed_mps, v_max_mps)

    def remember_disturbance(self, dt_s: float) -> None:
        """The lean memory (ours): a peak-hold of |d_slow| that fades with lean_memory_s."""
        if dt_s != self._fade_dt:  # once per tick length, not an exp() at every balance tick
            self._fade_dt = dt_s
            self._fade = math.exp(-dt_s / self.lean_memory_s) if self.lean_memory_s > 0.0 else 0.0
        self.d_peak_mps2 = max(abs(self.d_slow_mps2), self.d_peak_mps2 * self._fade)

    def speed_limit_mps(self, v_max_mps: float, v_ox_mps: float) -> float:
        """speed_allowance_mps, and "speed" in this tick's status while it holds the robot back."""
        v_limit = self.speed_allowance_mps(v_max_mps)
        if v_limit < v_max_mps - 1e-6 and v_ox_mps > v_limit:
            self.mark_limited("speed")
        return v_limit

    def mark_limited(self, what: str) -> None:
        """Name `what` in this tick's status (once) as limited by the envelope's additions."""
        if what not in self.status.limited:
            self.status.limited, self.status.limiting = self.status.limited + (what,), True

    def delta_f_rate_limit_rps(self, v_ox_mps: float) -> float:
        """|delta_f_dot| allowed at this speed: the rate term (L_r/L) V_ox delta_f_dot of the module
        docstring's W_dot pushes the pendulum like a disturbance d, for as long as the steer moves;
        it is held to steer_rate_accel_max (ours), within the steering servo's delta_f_rate_max."""
        push = ((self.l - self.l_f) / self.l) * max(v_ox_mps, 0.0)  # m/s^2 per rad/s of delta_f_dot
        if push * self.delta_f_rate_max_rps <= self.steer_rate_accel_max_mps2:
            return self.delta_f_rate_max_rps
        return self.steer_rate_accel_max_mps2 / push

    def steer_allowance_rad(self, v_ox_mps: float) -> float:
        """|delta_f| that alone brings the predicted roll to the budget at this speed (<= the wheel's range)."""
        v = clip(v_ox_mps, 0.0, 0.9 * self.l_f * self.omega)
        h_f = steady_state(self.omega, v, self.l, self.l_f, self.lambda1, self.lambda2, delta_f_rad=1.0).p1y_m
        if abs(h_f) < 1e-12:
            return self.front_steer_max_rad
        return min(self.front_steer_max_rad, self.steer_budget_share * self.p1y_limit_m / abs(h_f))

    def full_steer_steady_state(self, v_ox_mps: float) -> SteadyState:
        """The steady turn that full steer asks for at this speed with no lean (steer_allowance_rad):
        the roll is steer_budget_share x the budget, Eqs. (state_eq_run), (u_run), (K_P) with delta_f."""
        return steady_state(self.omega, v_ox_mps, self.l, self.l_f, self.lambda1, self.lambda2,
                            delta_f_rad=self.steer_allowance_rad(v_ox_mps))

    def step_standstill(self, p1yd_m: float, dt_s: float) -> tuple[float, float]:
        """Outside locomotion: delta_f back to 0 (standstill balance assumes it, paper before
        Eq. (tau_drive)), P1yd within the static budget. Returns (delta_f, P1yd)."""
        p1yd = self.limit_p1yd(p1yd_m)
        limited = ("p1yd",) if p1yd != p1yd_m else ()
        self.p1yd_m = p1yd  # the DCM law takes P1yd steps (the riderless scenario); no rate limit here
        step_max = self.delta_f_rate_max_rps * dt_s
        new = self.delta_f_rad + clip(-self.delta_f_rad, -step_max, step_max)
        self.delta_f_rate_rps = (new - self.delta_f_rad) / dt_s if dt_s > 0 else 0.0
        self.delta_f_rad = new
        self.status = EnvelopeStatus(self.roll_budget_rad, 0.0, bool(limited), limited,
                                     -math.asin(clip(p1yd / self.l_eq, -1.0, 1.0)), 0.0)
        return new, p1yd

    def observe_standstill_disturbance(self, d_mps2: float, dt_s: float) -> None:
        """At standstill the body settles at P1y = -e, so d = -omega^2 P1y is the held lean: the
        governor starts locomotion knowing it (it met the lean 1 s late before, at a crawl, where
        the turn a lean asks for saturates the rear steer)."""
        self.d_slow_mps2 += (d_mps2 - self.d_slow_mps2) * min(1.0, dt_s / self.disturbance_filter_s)
        self.remember_disturbance(dt_s)

    def step(self, v_ox_mps: float, steer_norm: float, p1yd_m: float, v_byd_mps: float | None,
             d_ext_mps2: float, dt_s: float, rider_lean_input: bool = True) -> tuple[float, float, float | None]:
        """Return (delta_f, P1yd, V_byd) inside the envelope; V_byd None when the VEF is off.

        Args:
            v_ox_mps: the controller's V_ox (Eq. (V_ry) family, from the rear wheel).
            steer_norm: the grip bar's (or the remote's) steer in [-1, 1]. Full steer asks for
                the speed's allowance (steer_allowance_rad), so it turns as tightly as the budget allows.
            d_ext_mps2: the observer's disturbance estimate less what P1yd accounts for
                (Eq. (V_by_DOB) counts omega^2 P1yd as a disturbance).
            rider_lean_input: name the VEF's limit "lean" (rider) or "p1yd" (remote).
        """
        limited = []
        # Eq. (K_P) is singular at L_f omega; the locomotion law never runs that fast (speed limit).
        v = clip(v_ox_mps, self.min_speed_mps, 0.9 * self.l_f * self.omega)
        # Two bounds on the predicted steady state: the roll budget on P1y, and the rear
        # steer's feasibility on V_ry (a turn the rear wheel cannot hold at this speed is no turn).
        limits = np.array([self.p1y_limit_m, v * math.tan(self.rear_steer_ss_max_rad)])
        p1yd = self.limit_p1yd(p1yd_m)
        if p1yd != p1yd_m:
            limited.append("p1yd")
        p1yd = self.rate_limited_p1yd(p1yd, dt_s)
        gains = (self.omega, v, self.l, self.l_f, self.lambda1, self.lambda2)
        h_p, h_b, h_f, h_d = unit_responses(*gains)
        # The governor predicts a steady state: it uses the disturbance's slow part. (The raw
        # estimate moves with every transient, and a limit that follows it closes a fast loop
        # through the steering that oscillated at ~2 Hz at 2 m/s in MuJoCo.)
        self.d_slow_mps2 += (d_ext_mps2 - self.d_slow_mps2) * min(1.0, dt_s / self.disturbance_filter_s)
        self.remember_disturbance(dt_s)
        rest = h_d * self.d_slow_mps2
        if p1yd != 0.0:  # the remote's lean request first (inside the budget on its own)
            lo, hi = allowed(rest, h_p, limits)
            clipped = clip(p1yd, min(lo, 0.0), max(hi, 0.0))
            if clipped != p1yd:
                limited.append("p1yd")
            p1yd = clipped
            self.p1yd_m = p1yd
        rest = rest + h_p * p1yd
        if v_byd_mps is not None:  # the VEF saturates; it may counteract an over-large disturbance
            lo, hi = allowed(rest, h_b, limits)
            clipped = clip(v_byd_mps, lo, hi)
            if clipped != v_byd_mps:
                limited.append("lean" if rider_lean_input else "p1yd")
            v_byd_mps = clipped
            rest = rest + h_b * v_byd_mps
        # The front steer: full steer asks for what the budget leaves in its direction (at most the
        # wheel's range), so it turns as tightly as the budget allows; never reversed; rate limited.
        rng = self.front_steer_max_rad
        steer_limits = np.array([self.steer_budget_share * limits[0], limits[1]])  # the rest: transient room
        lo, hi = allowed(rest, h_f, steer_limits)
        lo, hi = min(lo, 0.0), max(hi, 0.0)
        steer = clip(steer_norm, -1.0, 1.0)
        allowance = min(rng, hi if steer >= 0 else -lo)
        if allowance < rng - 1e-9 and abs(steer) > 1e-3:
            limited.append("steer")  # less than the wheel's range is allowed this way at this speed
        target = steer * allowance
        step_max = self.delta_f_rate_limit_rps(v) * dt_s
        new = self.delta_f_rad + clip(target - self.delta_f_rad, -step_max, step_max)
        new = clip(new, lo, hi)  # the allowed range can shrink faster than the rate limit
        self.delta_f_rate_rps = (new - self.delta_f_rad) / dt_s if dt_s > 0 else 0.0
        self.delta_f_rad = new
        total = rest + h_f * new
        ss = steady_state(*gains, delta_f_rad=new, d_mps2=self.d_slow_mps2, v_byd_mps=v_byd_mps or 0.0, p1yd_m=p1yd)
        self.status = EnvelopeStatus(
            roll_budget_rad=self.roll_budget_rad,
            steer_limit_rad=allowance,
            limiting=bool(limited),
            limited=tuple(dict.fromkeys(limited)),
            predicted_roll_rad=-math.asin(clip(float(total[0]) / self.l_eq, -1.0, 1.0)),
            predicted_yaw_rate_rps=ss.yaw_rate_rps,
        )
        return new, p1yd, v_byd_mps
