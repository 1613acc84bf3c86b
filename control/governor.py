"""The protection layer: a robust reference governor on the running model (docs/governor.md).

Ours, not the paper's. It sits between the inputs (the rider's grip and lean, the remote) and
the paper's locomotion law, and decides the references that law gets: the front steer delta_f,
the remote's P1yd, the VEF's V_byd, and the speed the drive may reach. It is the scalar
reference governor of Gilbert and Kolmanovsky (surveyed by Garone, Di Cairano and
Kolmanovsky, Automatica 2017), made robust to a bounded disturbance by constraint tightening.

The model (per speed V on a grid; V is frozen over the prediction): Eq. (state_eq_run) with the
front steer's terms, closed by Eq. (u_run) with the gains of Eq. (K_P), and a first-order
front steering servo,

    P1y_dot   = W - (L_f/L) V_ry
    W_dot     = omega^2 P1y + (V/L) V_ry - (V^2/L) delta_f - (L_r/L) V delta_f_dot + d
    V_ry_dot  = u = K_P (P1y - P1yd) + K_V (W - V_byd) + K_ry V_ry
    delta_f_dot = (delta_f_cmd - delta_f) / tau_servo

with x = [P1y, W, V_ry, delta_f] (W is the paper's V_by), references v = [delta_f_cmd, P1yd,
V_byd] and the disturbance d on W (the rider's lean, a slope, the limbs). The outputs bounded are

    roll       phi_b      = -P1y / l_eq                       |phi_b - c|  <= roll_limit
                 (c: the road's cross tilt, control/road.py; the outriggers touch the road)
    rear steer tan delta_r = V_ry / V                         |tan delta_r| <= tan(rear_steer_limit)
    steer rate delta_r_dot = u / V  (Eq. (V_ry) with omega_r_dot = 0)   |delta_r_dot| <= rate_limit

The disturbance set: d(t) = d_c + e(t) with |e(t)| <= D at every instant, in any time course
(so a full lean flipped to the other side at any moment is in it); D is the full lean of the
heaviest rider admitted (RobotGeometry.lean_set_d_mps2) and d_c is the part of the observer's
held disturbance that no lean can explain (a slope): d_c = d_slow - sat_D(d_slow).

For a reference v held constant from now, the output at time t is
    y(t) = C Phi(t) x0 + S(t) v + S_d(t) d_c + (response to e),  |response to e| <= D gamma(t),
with gamma(t) = int_0^t |C e^{A s} B_d| ds. The admissible set is every (x0, v) with
|C Phi(t) x0 + S(t) v + S_d(t) d_c| <= y_max - D gamma(t) at the sample times and at t = inf
(the steady state). Each tick the governor moves each reference from its last applied value
toward its request by the largest step kappa in [0, 1] that keeps (x0, v) admissible, in the
order P1yd, V_byd, delta_f. kappa = 0 is always admissible if the last step was (the tail of an
admissible prediction is admissible), which is the governor's guarantee on its model. The
speed is governed the same way: the drive may speed up to the highest grid speed at which the
present state and references are admissible.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from control.config import GovernorConfig
from control.locomotion import running_gains

N_OUT = 3  # roll, tan(delta_r), delta_r_dot
# A reference is reported limited when it is this far short of its request (rad, m, m/s): below, sensor noise.
LIMITED_TOLERANCE = (0.005, 0.001, 0.005)


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of the Taylor series (numpy only; A is small and stable)."""
    norm = float(np.linalg.norm(a, 1))
    s = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    x = a / 2.0**s
    out, term = np.eye(len(a)), np.eye(len(a))
    for k in range(1, 18):
        term = term @ x / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def running_model(omega_rps: float, v_ox_mps: float, l_m: float, l_f_m: float, lambda1: float, lambda2: float,
                  steer_servo_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B (references [delta_f_cmd, P1yd, V_byd]), B_d (d) and C, D_v of the module docstring.

    Eqs. (state_eq_run), (u_run), (K_P) with the front steer's terms and servo. C, D_v give the
    outputs [phi_b, tan delta_r, delta_r_dot] = C x + D_v v (l_eq is applied by the caller).
    """
    k = running_gains(omega_rps, v_ox_mps, l_m, l_f_m, lambda1, lambda2)
    v, lr = v_ox_mps, l_m - l_f_m
    a, b, bd = np.zeros((4, 4)), np.zeros((4, 3)), np.zeros(4)
    a[0, 1], a[0, 2] = 1.0, -l_f_m / l_m
    a[3, 3], b[3, 0] = -1.0 / steer_servo_s, 1.0 / steer_servo_s
    a[1, 0], a[1, 2], a[1, 3] = omega_rps**2, v / l_m, -(v**2) / l_m
    a[1] -= (lr / l_m) * v * a[3]  # the rate term -(L_r/L) V delta_f_dot, through the servo
    b[1] -= (lr / l_m) * v * b[3]
    bd[1] = 1.0
    a[2, 0], a[2, 1], a[2, 2] = k.k_p, k.k_v, k.k_ry
    b[2, 1], b[2, 2] = -k.k_p, -k.k_v
    c, dv = np.zeros((N_OUT, 4)), np.zeros((N_OUT, 3))
    c[0, 0] = -1.0  # -P1y; divided by l_eq in predictions()
    c[1, 2] = 1.0 / v
    c[2], dv[2] = a[2] / v, b[2] / v
    return a, b, bd, c, dv


def sample_times_s(cfg: GovernorConfig) -> np.ndarray:
    """Prediction instants: fine while the steering transients act, coarser after (docs/governor.md)."""
    fine = np.arange(0.0, 0.2, 0.01)
    return np.concatenate([fine, np.arange(0.2, cfg.horizon_s + 1e-9, cfg.sample_s)])


class Predictions(NamedTuple):
    """Stacked prediction rows of one speed, outputs scaled by their limits (|row| <= 1 is admissible).

    Rows are [output 0 at every sample time, then at t = inf; output 1 ...; output 2 ...], after a
    leading speed axis. free: rows x 4 (per x0), ref: rows x 3 (per v), dist: rows (per d_c),
    tight: rows (gamma, per unit of D).
    """

    free: np.ndarray
    ref: np.ndarray
    dist: np.ndarray
    tight: np.ndarray


def predictions(omega_rps: float, speeds_mps, l_m: float, l_f_m: float, l_eq_m: float, lambdas: tuple,
                cfg: GovernorConfig, limits: np.ndarray) -> Predictions:
    """The prediction rows of the module docstring at each speed, each output divided by its limit.

    All speeds are stepped together (stacked 4x4 products): rebuilding the sets for new gains takes
    tens of milliseconds, between two balance ticks of a live twin. Arrays have a leading speed axis.
    """
    speeds = np.atleast_1d(np.asarray(speeds_mps, dtype=float))
    models = [running_model(omega_rps, float(v), l_m, l_f_m, *lambdas, cfg.steer_servo_s) for v in speeds]
    a = np.stack([m[0] for m in models])
    b = np.stack([m[1] for m in models])
    bd = np.stack([m[2] for m in models])
    c = np.stack([m[3] for m in models])
    dv = np.stack([m[4] for m in models])
    c[:, 0] /= l_eq_m
    times = sample_times_s(cfg)
    h = 0.002  # integration step of gamma(t) (the servo's 0.03 s is the fastest time constant)
    k, n = len(speeds), 4
    # One exponential of the augmented matrix gives Phi(h) and the input integrals over h.
    aug = np.zeros((k, n + 4, n + 4))
    aug[:, :n, :n], aug[:, :n, n:n + 3], aug[:, :n, n + 3] = a * h, b * h, bd * h
    e = np.stack([expm(x) for x in aug])
    phi_h, gam_h = e[:, :n, :n], e[:, :n, n:]
    steps = int(round(times[-1] / h))
    phi, gam = np.repeat(np.eye(n)[None], k, axis=0), np.zeros((k, n, 4))
    z = bd[..., None]  # Phi(t) B_d, for |C e^{A t} B_d|
    prev_abs = np.abs(c @ z)[..., 0]
    abs_int = np.zeros((k, N_OUT))
    wanted = {int(round(t / h)): i for i, t in enumerate(times)}
    rows_free = np.zeros((k, N_OUT, len(times) + 1, n))
    rows_ref = np.zeros((k, N_OUT, len(times) + 1, 3))
    rows_dist = np.zeros((k, N_OUT, len(times) + 1))
    rows_tight = np.zeros((k, N_OUT, len(times) + 1))
    for step in range(steps + 1):
        if step in wanted:
            i = wanted[step]
            rows_free[:, :, i] = c @ phi
            rows_ref[:, :, i] = c @ gam[:, :, :3] + dv
            rows_dist[:, :, i] = (c @ gam[:, :, 3:])[..., 0]
            rows_tight[:, :, i] = abs_int
        gam = phi_h @ gam + gam_h
        phi = phi_h @ phi
        z = phi_h @ z
        now_abs = np.abs(c @ z)[..., 0]  # |C e^{A t} B_d| at the new step (trapezoid)
        abs_int = abs_int + 0.5 * h * (prev_abs + now_abs)
        prev_abs = now_abs
    # The steady state (t = inf) and gamma(inf): by the horizon the loop has settled (docs/governor.md).
    xs = -np.linalg.solve(a, np.concatenate([b, bd[..., None]], axis=2))
    rows_ref[:, :, -1] = c @ xs[:, :, :3] + dv
    rows_dist[:, :, -1] = (c @ xs[:, :, 3:])[..., 0]
    rows_tight[:, :, -1] = abs_int
    scale = (1.0 / limits)[None, :, None]
    return Predictions((rows_free * scale[..., None]).reshape(k, -1, n), (rows_ref * scale[..., None]).reshape(k, -1, 3),
                       (rows_dist * scale).reshape(k, -1), (rows_tight * scale).reshape(k, -1))


def largest_step(base: np.ndarray, slope: np.ndarray, room: np.ndarray) -> float:
    """The largest kappa in [0, 1] with |base + slope kappa| <= room on every row (base admissible)."""
    kappa = 1.0
    up = slope > 1e-12
    if up.any():
        kappa = min(kappa, float(np.min((room[up] - base[up]) / slope[up])))
    down = slope < -1e-12
    if down.any():
        kappa = min(kappa, float(np.min((-room[down] - base[down]) / slope[down])))
    return max(0.0, kappa)


def excess(base: np.ndarray, room: np.ndarray) -> float:
    """How far the worst row is outside its room (<= 0: admissible), in units of its limit."""
    return float(np.max(np.abs(base) - room))


def violation(base: np.ndarray, room: np.ndarray) -> float:
    """The sum of every row's excess over its room (0: admissible). Outside the set the worst row is
    often the present one (t = 0), which no reference moves; the sum still sees the rows a move
    brings back in, so a reference is not held for want of a change in the worst row."""
    return float(np.sum(np.maximum(np.abs(base) - room, 0.0)))


@dataclasses.dataclass
class GovernorStatus:
    """What the governor did this tick (published in the state as `envelope`)."""

    roll_budget_rad: float = 0.0
    steer_limit_rad: float = 0.0  # |delta_f| applied toward the rider's side (the wheel's range when free)
    limiting: bool = False
    limited: tuple = ()  # "steer", "lean", "p1yd", "speed"
    predicted_roll_rad: float = 0.0  # the steady roll of the applied references
    predicted_yaw_rate_rps: float = 0.0
    speed_limit_mps: float = 0.0
    admissible: bool = True  # the present state and references inside the admissible set
    road_tilt_rad: float = 0.0  # the road's cross tilt c the roll is bounded from


class Governor:
    """The robust reference governor of the module docstring. One per controller.

    Args:
        omega_rps, l_m, l_f_m, l_eq_m: the nominal model (RobotGeometry).
        lambdas: the locomotion poles (Eq. (K_P)).
        lean_set_d_mps2: D, the disturbance set's bound.
        outrigger_rad: the roll at which the outriggers touch.
        front_steer_max_rad: the front wheel's range (a full steer asks for all of it).
        v_max_mps: the locomotion law's speed limit (the grid's top).
        rear_steer_rate_max_rps: the steering law's rate limit.
        cfg: GovernorConfig.
    """

    def __init__(self, omega_rps: float, l_m: float, l_f_m: float, l_eq_m: float, lambdas: tuple,
                 lean_set_d_mps2: float, outrigger_rad: float, front_steer_max_rad: float, v_max_mps: float,
                 rear_steer_rate_max_rps: float, cfg: GovernorConfig) -> None:
        self.omega, self.l, self.l_f, self.l_eq = omega_rps, l_m, l_f_m, l_eq_m
        self.cfg = cfg
        self.lean_set_d_mps2 = lean_set_d_mps2
        self.outrigger_rad = outrigger_rad
        self.front_steer_max_rad = front_steer_max_rad
        self.rear_steer_rate_max_rps = rear_steer_rate_max_rps
        self.speeds_mps = np.arange(cfg.v_min_mps, v_max_mps + 1e-9, cfg.v_step_mps)
        if self.speeds_mps[-1] < v_max_mps - 1e-9:
            self.speeds_mps = np.append(self.speeds_mps, v_max_mps)
        self.set_gains(lambdas, cfg.roll_limit_fraction * outrigger_rad)
        self.reset()

    # -- the sets ---------------------------------------------------------------------------
    def set_gains(self, lambdas: tuple, roll_limit_rad: float) -> None:
        """(Re)build the prediction rows for new poles or a new roll bound (live tuning, control/gains.py)."""
        self.lambdas = tuple(lambdas)
        self.roll_limit_rad = roll_limit_rad
        self.p1y_limit_m = self.l_eq * math.sin(roll_limit_rad)
        c = self.cfg
        limits = np.array([roll_limit_rad, math.tan(c.rear_steer_limit_rad), c.rear_steer_rate_share * self.rear_steer_rate_max_rps])
        p = predictions(self.omega, self.speeds_mps, self.l, self.l_f, self.l_eq, self.lambdas, c, limits)
        self.free, self.ref, self.dist = p.free, p.ref, p.dist  # (speeds, rows, 4), (speeds, rows, 3), (speeds, rows)
        self.room = 1.0 - self.lean_set_d_mps2 * p.tight  # (speeds, rows)
        n = self.free.shape[1] // N_OUT
        lo = [max(0, k - 1) for k in range(len(self.speeds_mps))]
        self.pair_free = np.concatenate([self.free[lo], self.free], axis=1)
        self.pair_ref = np.concatenate([self.ref[lo], self.ref], axis=1)
        self.pair_dist = np.concatenate([self.dist[lo], self.dist], axis=1)
        self.pair_room = np.concatenate([self.room[lo], self.room], axis=1)
        # The roll rows, per unit of the road's cross tilt (roll rows are the first n of each speed's).
        roll_rows = np.zeros(self.free.shape[1])
        roll_rows[:n] = 1.0 / roll_limit_rad
        self.tilt_rows, self.pair_tilt_rows = roll_rows, np.concatenate([roll_rows, roll_rows])
        # The steady roll and tan(delta_r) per reference and per d_c, in physical units (the status).
        ss_rows = [n - 1, 2 * n - 1]
        units = np.array([roll_limit_rad, math.tan(c.rear_steer_limit_rad)])
        self.ss_ref = self.ref[:, ss_rows] * units[None, :, None]
        self.ss_dist = self.dist[:, ss_rows] * units[None, :]

    def reset(self) -> None:
        self.v_applied = np.zeros(3)  # [delta_f_cmd, P1yd, V_byd]
        self.v_limit_mps: float | None = None  # the speed limit as applied (rate limited); None: not yet in locomotion
        self._since_s = math.inf  # since the last decision: the first step decides
        self.d_slow_mps2 = 0.0
        self.tilt_rad = 0.0  # the road's cross tilt c (control/road.py): the outriggers touch at |phi_b - c|
        self.status = GovernorStatus(self.roll_limit_rad, self.front_steer_max_rad, speed_limit_mps=float(self.speeds_mps[-1]))

    def held_center_mps2(self) -> float:
        """d_c: the part of the held disturbance no lean within the set explains (a slope)."""
        d, lim = self.d_slow_mps2, self.lean_set_d_mps2
        return d - max(-lim, min(lim, d))

    def bin_of(self, v_ox_mps: float) -> int:
        """The grid speed at or just above V_ox; the predictions use it and the one below."""
        i = int(math.ceil((v_ox_mps - self.cfg.v_min_mps) / self.cfg.v_step_mps - 1e-9))
        return max(0, min(len(self.speeds_mps) - 1, i))

    # -- one tick ---------------------------------------------------------------------------
    def observe(self, d_hat_mps2: float, dt_s: float) -> None:
        """The observer's disturbance estimate (Eq. (V_by_DOB)), low-passed: the held part d_slow."""
        self.d_slow_mps2 += (d_hat_mps2 - self.d_slow_mps2) * min(1.0, dt_s / self.cfg.disturbance_filter_s)

    def step(self, v_ox_mps: float, x0: np.ndarray, request: np.ndarray, dt_s: float,
             road_tilt_rad: float = 0.0) -> np.ndarray:
        """The references [delta_f_cmd, P1yd, V_byd] for this tick, and the speed limit in status.

        The governor decides every GovernorConfig.period_s; between, the references are held
        (kappa = 0, which keeps the state inside the set).

        Args:
            v_ox_mps: V_ox. x0: [P1y, V_by, V_ry, delta_f] now (from the sensors).
            request: [delta_f the rider (or remote) asks for, P1yd asked for, V_byd of the VEF].
            road_tilt_rad: the road's cross tilt c (control/road.py): the roll is bounded as |phi_b - c|,
                the outriggers' clearance from the road, not from gravity's vertical.
        """
        self.tilt_rad = self.status.road_tilt_rad = road_tilt_rad  # used from the next decision on
        self._since_s += dt_s
        if self._since_s + 1e-9 >= self.cfg.period_s:
            elapsed, self._since_s = min(self._since_s, self.cfg.period_s), 0.0
            self._decide(v_ox_mps, x0, request, elapsed)
        return self.v_applied

    def _decide(self, v_ox_mps: float, x0: np.ndarray, request: np.ndarray, dt_s: float) -> None:
        """One decision of the governor (step), dt_s after the last."""
        dc = self.held_center_mps2()
        i = self.bin_of(v_ox_mps)
        ref, room = self.pair_ref[i], self.pair_room[i]
        v = self.v_applied.copy()
        wanted = np.asarray(request, dtype=float)
        # The servo's rate limits the steer request before the governor (the model's servo is faster).
        step_f = self.cfg.front_steer_rate_rps * dt_s
        target = wanted.copy()
        target[0] = v[0] + max(-step_f, min(step_f, wanted[0] - v[0]))
        base = self._pair_rows(i, x0, v, dc)
        admissible = excess(base, room) <= 0.0
        limited = []
        for j, name in ((1, "p1yd"), (2, "lean"), (0, "steer")):
            move = target[j] - v[j]
            if move != 0.0:
                col = ref[:, j]
                if admissible:
                    kappa = largest_step(base, col * move, room)
                    new = v[j] + kappa * move
                else:  # outside the set (the model's mismatch): the least-violating move
                    new = self._least_excess(base, col, room, v[j], target[j])
                base = base + col * (new - v[j])
                v[j] = new
            if abs(v[j] - wanted[j]) > LIMITED_TOLERANCE[j] and (abs(wanted[j]) > abs(v[j]) or v[j] * wanted[j] < 0.0):
                limited.append(name)
        self.v_applied = v
        v_limit = self._speed_limit(i, v_ox_mps, x0, v, dc, admissible)
        if "steer" in limited:  # the steer before the speed: slow down to where the asked steer fits
            v_limit = min(v_limit, self._speed_for_steer(x0, v, wanted[0], dc))
        if self.v_limit_mps is None:
            self.v_limit_mps = v_limit
        step_v = self.cfg.speed_limit_rate_mps2 * dt_s
        self.v_limit_mps = v_limit = self.v_limit_mps + max(-step_v, min(step_v, v_limit - self.v_limit_mps))
        if v_limit < self.speeds_mps[-1] - 1e-9 and v_ox_mps > v_limit - self.cfg.v_step_mps:
            limited.append("speed")
        ss = self.ss_ref[i] @ v + self.ss_dist[i] * dc  # steady [phi_b, tan delta_r] at this speed
        vv = max(v_ox_mps, self.cfg.v_min_mps)
        self.status = GovernorStatus(
            roll_budget_rad=self.roll_limit_rad,
            steer_limit_rad=abs(v[0]) if "steer" in limited else self.front_steer_max_rad,
            limiting=bool(limited), limited=tuple(limited),
            predicted_roll_rad=float(ss[0]),
            predicted_yaw_rate_rps=float(vv * (v[0] - ss[1]) / self.l),
            speed_limit_mps=v_limit, admissible=bool(admissible), road_tilt_rad=self.tilt_rad,
        )

    def _least_excess(self, base, col, room, vj, rj) -> float:
        """Outside the set: hold the reference, or take it toward 0 (toward the request only where that
        is toward 0 too), whichever least violates the set, summed over the rows (violation). Never a
        larger reference outside it."""
        best, best_v = violation(base, room), vj
        cands = [0.5 * vj, 0.0]
        if abs(rj) < abs(vj) and rj * vj >= 0.0:
            cands.append(rj)
        for cand in cands:
            e = violation(base + col * (cand - vj), room)
            if e < best - 1e-9:
                best, best_v = e, cand
        return best_v

    def _speed_for_steer(self, x0: np.ndarray, v: np.ndarray, delta_f_rad: float, dc: float) -> float:
        """The grid speed at which the asked steer turns tightest inside the set (the other references as
        applied, from x0): the steer the set admits there, and the steady yaw rate it gives."""
        base = self._rows(slice(None), x0, v, dc)  # (speeds, rows)
        move = delta_f_rad - v[0]
        slope = self.ref[:, :, 0] * move
        room = self.room
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(slope > 1e-12, (room - base) / slope, np.inf)
            down = np.where(slope < -1e-12, (-room - base) / slope, np.inf)
        kappa = np.clip(np.minimum(up.min(axis=1), down.min(axis=1)), 0.0, 1.0)
        kappa[np.max(np.abs(base) - room, axis=1) > 0.0] = 0.0  # outside the set there: no steer
        steer = v[0] + kappa * move
        applied = v[None, :].repeat(len(self.speeds_mps), axis=0)
        applied[:, 0] = steer
        tan_r = np.einsum("kj,kj->k", self.ss_ref[:, 1], applied) + self.ss_dist[:, 1] * dc
        yaw = self.speeds_mps * (steer - tan_r) / self.l
        return float(self.speeds_mps[int(np.argmax(np.abs(yaw)))])

    def _rows(self, k, x0: np.ndarray, v: np.ndarray, dc: float) -> np.ndarray:
        """The predicted rows at grid speed(s) k, scaled by their limits, the road's tilt off the roll rows."""
        return self.free[k] @ x0 + self.ref[k] @ v + self.dist[k] * dc - self.tilt_rows * self.tilt_rad

    def _pair_rows(self, i: int, x0: np.ndarray, v: np.ndarray, dc: float) -> np.ndarray:
        """The rows of the two grid speeds around bin i (the model is frozen at a grid speed)."""
        return self.pair_free[i] @ x0 + self.pair_ref[i] @ v + self.pair_dist[i] * dc - self.pair_tilt_rows * self.tilt_rad

    def _admissible_at(self, k: int, x0: np.ndarray, v: np.ndarray, dc: float) -> float:
        return excess(self._rows(k, x0, v, dc), self.room[k])

    def _speed_limit(self, i: int, v_ox_mps: float, x0: np.ndarray, v: np.ndarray, dc: float, admissible: bool) -> float:
        """The drive's speed limit: the next grid speed up if (x0, v) is admissible there too, else
        this one; outside the set here, the highest admissible grid speed below (the drive brakes)."""
        top = len(self.speeds_mps) - 1
        if admissible:
            if i < top and self._admissible_at(i + 1, x0, v, dc) <= 0.0:
                return float(self.speeds_mps[i + 1])
            return float(self.speeds_mps[i])
        # Outside the set here: the neighbouring grid speed that brings it back the most (down when
        # the roll binds, its response falling with V_ox, Eq. (K_P); up at a crawl, where the rear
        # steer binds); neither: hold the speed. Never a brake into the crawl.
        here = excess(self._pair_rows(i, x0, v, dc), self.pair_room[i])
        best, best_k = here, i
        for k in (i - 2, i + 1) if v_ox_mps < self.cfg.crawl_speed_mps else (i - 2,):
            if 0 <= k <= top:
                e = excess(self._pair_rows(k, x0, v, dc), self.pair_room[k])
                if e < best - 1e-9:
                    best, best_k = e, k
        return float(self.speeds_mps[best_k])

    # -- outside locomotion -------------------------------------------------------------------
    def limit_p1yd(self, p1yd_m: float) -> float:
        """At standstill P1y settles at P1yd (Eq. (u_DCM) with the feed-forward): the roll it gives,
        -P1yd / l_eq, within the roll bound of the road's tilt, |phi_b - c| <= roll_limit."""
        lo = -self.l_eq * math.sin(self.roll_limit_rad + self.tilt_rad)
        hi = self.l_eq * math.sin(self.roll_limit_rad - self.tilt_rad)
        return max(lo, min(hi, p1yd_m)) if lo <= hi else 0.5 * (lo + hi)

    def standstill(self, p1yd_m: float, dt_s: float, road_tilt_rad: float = 0.0) -> tuple[float, float]:
        """Outside locomotion: delta_f back to 0 (standstill balance assumes it, paper before
        Eq. (tau_drive)) at the servo's rate, P1yd within the roll bound. Returns (delta_f, P1yd)."""
        self.tilt_rad = road_tilt_rad
        p1yd = self.limit_p1yd(p1yd_m)
        step = self.cfg.front_steer_rate_rps * dt_s
        df = self.v_applied[0]
        df += max(-step, min(step, -df))
        self.v_applied = np.array([df, p1yd, 0.0])
        self.v_limit_mps = None  # locomotion starts from the governed limit, not from the last one
        self._since_s = math.inf
        limited = ("p1yd",) if p1yd != p1yd_m else ()
        self.status = GovernorStatus(self.roll_limit_rad, 0.0, bool(limited), limited,
                                     -math.asin(max(-1.0, min(1.0, p1yd / self.l_eq))), 0.0,
                                     float(self.speeds_mps[-1]), True)
        return df, p1yd

    def mark_limited(self, what: str) -> None:
        """Name `what` in this tick's status as limited (the kept clamp drive, the standstill spin share)."""
        if what not in self.status.limited:
            self.status.limited, self.status.limiting = self.status.limited + (what,), True
