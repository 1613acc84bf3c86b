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

Over a batch (control/arrays.py): the governor keeps N robots' references in arrays with a leading
robot axis and decides them together, each row product written out term by term so that a robot's
bits do not depend on the batch around it; a lone robot is a batch of one behind float arguments.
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
# What the status names as limited, in this order: the references P1yd, V_byd (the lean), delta_f (the
# steer), the speed, and the kept clamp drive (the rear steer, control/controller.py).
LIMIT_NAMES = ("p1yd", "lean", "steer", "speed", "rear_steer")
_REFERENCE_ORDER = ((1, "p1yd"), (2, "lean"), (0, "steer"))  # (column of v, name): the order they are moved in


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


def _dot(m_t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """m (..., rows, k), stored transposed as m_t (..., k, rows), times x (..., k): (..., rows), term by
    term over contiguous rows (no BLAS, whose kernels may sum in another order: the same bits in any batch)."""
    out = m_t[..., 0, :] * x[..., 0, None]
    for k in range(1, m_t.shape[-2]):
        out = out + m_t[..., k, :] * x[..., k, None]
    return out


def largest_step(base: np.ndarray, slope: np.ndarray, room: np.ndarray) -> np.ndarray:
    """The largest kappa in [0, 1] with |base + slope kappa| <= room on every row (base admissible); (..., rows) -> (...).
    A row moving up meets +room, one moving down -room; a row that does not move bounds nothing."""
    moves = np.abs(slope) > 1e-12
    kappa = np.where(moves, (np.where(slope > 0.0, room, -room) - base) / np.where(moves, slope, 1.0), np.inf).min(axis=-1)
    return np.maximum(0.0, np.minimum(1.0, kappa))


def excess(base: np.ndarray, room: np.ndarray) -> np.ndarray:
    """How far the worst row is outside its room (<= 0: admissible), in units of its limit."""
    return np.max(np.abs(base) - room, axis=-1)


def violation(base: np.ndarray, room: np.ndarray) -> np.ndarray:
    """The sum of every row's excess over its room (0: admissible). Outside the set the worst row is
    often the present one (t = 0), which no reference moves; the sum still sees the rows a move
    brings back in, so a reference is not held for want of a change in the worst row."""
    return np.sum(np.maximum(np.abs(base) - room, 0.0), axis=-1)


@dataclasses.dataclass
class GovernorStatus:
    """What the governor did this tick (published in the state as `envelope`): floats for a lone
    robot (limited: the names of LIMIT_NAMES that are), arrays over a batch (limited: (N, 5) flags)."""

    roll_budget_rad: float = 0.0
    steer_limit_rad: float = 0.0  # |delta_f| applied toward the rider's side (the wheel's range when free)
    limiting: bool = False
    limited: tuple = ()  # of LIMIT_NAMES
    predicted_roll_rad: float = 0.0  # the steady roll of the applied references
    predicted_yaw_rate_rps: float = 0.0
    speed_limit_mps: float = 0.0
    admissible: bool = True  # the present state and references inside the admissible set
    road_tilt_rad: float = 0.0  # the road's cross tilt c the roll is bounded from


class Governor:
    """The robust reference governor of the module docstring, for one robot or a batch of n.

    Args:
        omega_rps, l_m, l_f_m, l_eq_m: the nominal model (RobotGeometry).
        lambdas: the locomotion poles (Eq. (K_P)).
        lean_set_d_mps2: D, the disturbance set's bound.
        outrigger_rad: the roll at which the outriggers touch.
        front_steer_max_rad: the front wheel's range (a full steer asks for all of it).
        v_max_mps: the locomotion law's speed limit (the grid's top).
        rear_steer_rate_max_rps: the steering law's rate limit.
        cfg: GovernorConfig.
        n: robots in the batch; None: one robot, whose arguments and results are floats and 1-D arrays.
    """

    def __init__(self, omega_rps: float, l_m: float, l_f_m: float, l_eq_m: float, lambdas: tuple,
                 lean_set_d_mps2: float, outrigger_rad: float, front_steer_max_rad: float, v_max_mps: float,
                 rear_steer_rate_max_rps: float, cfg: GovernorConfig, n: int | None = None) -> None:
        self.omega, self.l, self.l_f, self.l_eq = omega_rps, l_m, l_f_m, l_eq_m
        self.cfg = cfg
        self.lone, self.n = n is None, 1 if n is None else n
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
        # Transposed copies (speed, column, row) for the decisions' products (_dot).
        self.free_t, self.ref_t = np.ascontiguousarray(self.free.transpose(0, 2, 1)), np.ascontiguousarray(self.ref.transpose(0, 2, 1))
        self.pair_free_t = np.ascontiguousarray(self.pair_free.transpose(0, 2, 1))
        self.pair_ref_t = np.ascontiguousarray(self.pair_ref.transpose(0, 2, 1))
        # The roll rows, per unit of the road's cross tilt (roll rows are the first n of each speed's).
        roll_rows = np.zeros(self.free.shape[1])
        roll_rows[:n] = 1.0 / roll_limit_rad
        self.tilt_rows, self.pair_tilt_rows = roll_rows, np.concatenate([roll_rows, roll_rows])
        # The steady roll and tan(delta_r) per reference and per d_c, in physical units (the status).
        ss_rows = [n - 1, 2 * n - 1]
        units = np.array([roll_limit_rad, math.tan(c.rear_steer_limit_rad)])
        self.ss_ref = self.ref[:, ss_rows] * units[None, :, None]
        self.ss_dist = self.dist[:, ss_rows] * units[None, :]

    def reset(self, which=True) -> None:
        """Back to the start (the robots in `which`: a batch's fallen robots)."""
        if which is not True:
            w = self._in(which).astype(bool)
            if w.all():
                return self.reset()
            old = (self._v, self._v_limit, self._since_s, self._d_slow, self._tilt, self._limited, dict(self._status))
            self.reset()
            self._v = np.where(w[:, None], self._v, old[0])
            self._v_limit, self._since_s = np.where(w, self._v_limit, old[1]), np.where(w, self._since_s, old[2])
            self._d_slow, self._tilt = np.where(w, self._d_slow, old[3]), np.where(w, self._tilt, old[4])
            self._limited = np.where(w[:, None], self._limited, old[5])
            self._status = {k: np.where(w, v, old[6][k]) for k, v in self._status.items()}
            return None
        n = self.n
        self._v = np.zeros((n, 3))  # [delta_f_cmd, P1yd, V_byd] as applied
        self._v_limit = np.full(n, np.nan)  # the speed limit as applied (rate limited); NaN: not yet in locomotion
        self._since_s = np.full(n, np.inf)  # since the last decision: the first step decides
        self._d_slow = np.zeros(n)
        self._tilt = np.zeros(n)  # the road's cross tilt c (control/road.py): the outriggers touch at |phi_b - c|
        self._limited = np.zeros((n, len(LIMIT_NAMES)), dtype=bool)
        self._status = dict(predicted_roll_rad=np.zeros(n), predicted_yaw_rate_rps=np.zeros(n),
                            speed_limit_mps=np.full(n, float(self.speeds_mps[-1])), admissible=np.ones(n, dtype=bool),
                            steer_limit_rad=np.full(n, self.front_steer_max_rad))

    # -- a lone robot's values (floats and 1-D arrays), a batch's (arrays over the robot axis) --------
    def _in(self, x, trailing: int = 0) -> np.ndarray:
        a = np.asarray(x, dtype=float)
        return a.reshape((1,) + a.shape) if self.lone else np.broadcast_to(a, (self.n,) + a.shape[a.ndim - trailing:])

    def _out(self, a):
        return a[0] if self.lone else a

    @property
    def v_applied(self) -> np.ndarray:
        """[delta_f_cmd, P1yd, V_byd] as applied: (3,) for a lone robot (a view: writes go to the state), (N, 3)."""
        return self._out(self._v)

    @v_applied.setter
    def v_applied(self, value) -> None:
        self._v[...] = value

    @property
    def d_slow_mps2(self):
        """The observer's held disturbance d_slow."""
        return float(self._d_slow[0]) if self.lone else self._d_slow

    @d_slow_mps2.setter
    def d_slow_mps2(self, value) -> None:
        self._d_slow[...] = value

    @property
    def v_limit_mps(self):
        """The speed limit as applied (rate limited); None (NaN in a batch) before locomotion."""
        if self.lone:
            v = float(self._v_limit[0])
            return None if math.isnan(v) else v
        return self._v_limit

    @property
    def speed_limit_mps(self):
        """The speed the drive may reach (the status' field, without building the status)."""
        v = self._status["speed_limit_mps"]
        return float(v[0]) if self.lone else v

    @property
    def status(self) -> GovernorStatus:
        s, lim = self._status, self._limited
        if not self.lone:
            return GovernorStatus(self.roll_limit_rad, s["steer_limit_rad"], lim.any(axis=1), lim.copy(), s["predicted_roll_rad"],
                                  s["predicted_yaw_rate_rps"], s["speed_limit_mps"], s["admissible"], self._tilt.copy())
        names = tuple(name for name, f in zip(LIMIT_NAMES, lim[0]) if f)
        return GovernorStatus(self.roll_limit_rad, float(s["steer_limit_rad"][0]), bool(names), names,
                              float(s["predicted_roll_rad"][0]), float(s["predicted_yaw_rate_rps"][0]),
                              float(s["speed_limit_mps"][0]), bool(s["admissible"][0]), float(self._tilt[0]))

    def set_status(self, which, limited=(), **fields) -> None:
        """Write this tick's status for the robots in `which` (a law that governs itself: control/front_rear.py)."""
        w = self._in(which).astype(bool)
        for k, name in enumerate(LIMIT_NAMES):
            self._limited[:, k] = np.where(w, name in limited, self._limited[:, k])
        for key, value in fields.items():
            self._status[key] = np.where(w, self._in(value), self._status[key])

    def held_center_mps2(self) -> np.ndarray:
        """d_c: the part of the held disturbance no lean within the set explains (a slope), per robot."""
        d, lim = self._d_slow, self.lean_set_d_mps2
        return d - np.minimum(np.maximum(d, -lim), lim)

    def bin_of(self, v_ox_mps):
        """The grid speed at or just above V_ox; the predictions use it and the one below."""
        i = np.ceil((np.asarray(v_ox_mps, dtype=float) - self.cfg.v_min_mps) / self.cfg.v_step_mps - 1e-9).astype(int)
        i = np.minimum(np.maximum(i, 0), len(self.speeds_mps) - 1)
        return int(i) if i.ndim == 0 else i

    # -- one tick ---------------------------------------------------------------------------
    def observe(self, d_hat_mps2, dt_s: float, which=True) -> None:
        """The observer's disturbance estimate (Eq. (V_by_DOB)), low-passed: the held part d_slow."""
        new = self._d_slow + (d_hat_mps2 - self._d_slow) * min(1.0, dt_s / self.cfg.disturbance_filter_s)
        self._d_slow = new if which is True else np.where(self._in(which).astype(bool), new, self._d_slow)

    def step(self, v_ox_mps, x0, request, dt_s: float, road_tilt_rad=0.0, which=True) -> np.ndarray:
        """The references [delta_f_cmd, P1yd, V_byd] for this tick, and the speed limit in status.

        The governor decides every GovernorConfig.period_s; between, the references are held
        (kappa = 0, which keeps the state inside the set).

        Args:
            v_ox_mps: V_ox. x0: [P1y, V_by, V_ry, delta_f] now (from the sensors).
            request: [delta_f the rider (or remote) asks for, P1yd asked for, V_byd of the VEF].
            road_tilt_rad: the road's cross tilt c (control/road.py): the roll is bounded as |phi_b - c|,
                the outriggers' clearance from the road, not from gravity's vertical.
            which: the robots in locomotion (a batch's others keep their state).
        Each a float or 1-D array for a lone robot, with a leading robot axis for a batch.
        """
        if which is True:  # every robot (a lone robot's case): no masks to apply
            self._tilt[:] = road_tilt_rad  # used from the next decision on
            self._since_s += dt_s
            if self.lone and self._since_s[0] + 1e-9 < self.cfg.period_s:  # between decisions: held
                return self._v[0].copy()
            due = self._since_s + 1e-9 >= self.cfg.period_s
        else:
            w = self._in(which).astype(bool)
            self._tilt = np.where(w, self._in(road_tilt_rad), self._tilt)
            self._since_s = np.where(w, self._since_s + dt_s, self._since_s)
            due = w & (self._since_s + 1e-9 >= self.cfg.period_s)
        if due.any():
            r = np.flatnonzero(due)
            elapsed = np.minimum(self._since_s[r], self.cfg.period_s)
            self._since_s[r] = 0.0
            self._decide(r, self._in(v_ox_mps)[r], self._in(x0, 1)[r], self._in(request, 1)[r], elapsed)
        return self._out(self._v).copy()

    def _decide(self, r: np.ndarray, v_ox: np.ndarray, x0: np.ndarray, wanted: np.ndarray, dt_s: np.ndarray) -> None:
        """One decision for the robots r (indices), dt_s after each one's last. Arrays over r."""
        dc = self.held_center_mps2()[r]
        tilt = self._tilt[r]
        i = self.bin_of(v_ox)
        i = np.atleast_1d(i)
        ref, room = self.pair_ref_t[i], self.pair_room[i]  # (R, 3, rows), (R, rows)
        v = self._v[r].copy()
        # The servo's rate limits the steer request before the governor (the model's servo is faster).
        step_f = self.cfg.front_steer_rate_rps * dt_s
        target = wanted.copy()
        target[:, 0] = v[:, 0] + np.minimum(np.maximum(wanted[:, 0] - v[:, 0], -step_f), step_f)
        base = self._pair_rows(i, x0, v, dc, tilt, ref)
        admissible = excess(base, room) <= 0.0
        out = np.flatnonzero(~admissible)  # the robots outside the set (the model's mismatch)
        limited = np.zeros((len(r), len(LIMIT_NAMES)), dtype=bool)
        for j, _ in _REFERENCE_ORDER:
            move = target[:, j] - v[:, j]
            col = ref[:, j]
            new = v[:, j] + largest_step(base, col * move[:, None], room) * move
            if len(out):  # outside the set: the least-violating move
                new[out] = self._least_excess(base[out], col[out], room[out], v[out, j], target[out, j])
            new = np.where(move != 0.0, new, v[:, j])
            base = base + col * (new - v[:, j])[:, None]
            v[:, j] = new
        # Short of the request (beyond sensor noise) toward it, or on the other side of 0.
        short = (np.abs(v - wanted) > LIMITED_TOLERANCE) & ((np.abs(wanted) > np.abs(v)) | (v * wanted < 0.0))
        limited[:, :3] = short[:, [1, 2, 0]]  # in LIMIT_NAMES order: p1yd, lean, steer
        self._v[r] = v
        v_limit = self._speed_limit(i, v_ox, x0, v, dc, tilt, admissible)
        steer = limited[:, LIMIT_NAMES.index("steer")]
        st = np.flatnonzero(steer)
        if len(st):  # the steer before the speed: slow down to where the asked steer fits
            v_limit[st] = np.minimum(v_limit[st], self._speed_for_steer(x0[st], v[st], wanted[st, 0], dc[st], tilt[st]))
        last = self._v_limit[r]
        last = np.where(np.isnan(last), v_limit, last)
        step_v = self.cfg.speed_limit_rate_mps2 * dt_s
        v_limit = last + np.minimum(np.maximum(v_limit - last, -step_v), step_v)
        self._v_limit[r] = v_limit
        limited[:, LIMIT_NAMES.index("speed")] = (v_limit < self.speeds_mps[-1] - 1e-9) & (v_ox > v_limit - self.cfg.v_step_mps)
        self._limited[r] = limited
        # The steady [phi_b, tan delta_r] at this speed.
        ss_ref = self.ss_ref[i]  # (R, 2, 3)
        ss = ss_ref[:, :, 0] * v[:, None, 0] + ss_ref[:, :, 1] * v[:, None, 1] + ss_ref[:, :, 2] * v[:, None, 2] + self.ss_dist[i] * dc[:, None]
        vv = np.maximum(v_ox, self.cfg.v_min_mps)
        s = self._status
        s["steer_limit_rad"][r] = np.where(steer, np.abs(v[:, 0]), self.front_steer_max_rad)
        s["predicted_roll_rad"][r] = ss[:, 0]
        s["predicted_yaw_rate_rps"][r] = vv * (v[:, 0] - ss[:, 1]) / self.l
        s["speed_limit_mps"][r] = v_limit
        s["admissible"][r] = admissible

    def _least_excess(self, base, col, room, vj, rj) -> np.ndarray:
        """Outside the set: hold the reference, or take it toward 0 (toward the request only where that
        is toward 0 too), whichever least violates the set, summed over the rows (violation). Never a
        larger reference outside it."""
        best, best_v = violation(base, room), vj
        toward_zero = (np.abs(rj) < np.abs(vj)) & (rj * vj >= 0.0)
        for cand, allowed in ((0.5 * vj, True), (0.0 * vj, True), (rj, toward_zero)):
            e = violation(base + col * (cand - vj)[:, None], room)
            better = allowed & (e < best - 1e-9)
            best, best_v = np.where(better, e, best), np.where(better, cand, best_v)
        return best_v

    def _speed_for_steer(self, x0, v, delta_f_rad, dc, tilt) -> np.ndarray:
        """The grid speed at which the asked steer turns tightest inside the set (the other references as
        applied, from x0): the steer the set admits there, and the steady yaw rate it gives. Per robot."""
        base = _dot(self.free_t, x0[:, None]) + _dot(self.ref_t, v[:, None]) + self.dist * dc[:, None, None] \
            - self.tilt_rows * tilt[:, None, None]  # (R, speeds, rows)
        move = delta_f_rad - v[:, 0]
        kappa = largest_step(base, self.ref_t[:, 0] * move[:, None, None], self.room)
        kappa = np.where(excess(base, self.room) > 0.0, 0.0, kappa)  # outside the set there: no steer
        steer = v[:, :1] + kappa * move[:, None]  # (R, speeds)
        tan_r = (self.ss_ref[:, 1, 0] * steer + self.ss_ref[:, 1, 1] * v[:, 1:2] + self.ss_ref[:, 1, 2] * v[:, 2:3]
                 + self.ss_dist[:, 1] * dc[:, None])
        yaw = self.speeds_mps * (steer - tan_r) / self.l
        return self.speeds_mps[np.argmax(np.abs(yaw), axis=1)]

    def _pair_rows(self, i, x0, v, dc, tilt, ref_t=None) -> np.ndarray:
        """The rows of the two grid speeds around bin i (the model is frozen at a grid speed), scaled by
        their limits, the road's tilt off the roll rows. (R, rows). ref_t: pair_ref_t[i], if gathered."""
        ref_t = self.pair_ref_t[i] if ref_t is None else ref_t
        return (_dot(self.pair_free_t[i], x0) + _dot(ref_t, v) + self.pair_dist[i] * dc[:, None]
                - self.pair_tilt_rows * tilt[:, None])

    def _speed_limit(self, i, v_ox, x0, v, dc, tilt, admissible) -> np.ndarray:
        """The drive's speed limit: the next grid speed up if (x0, v) is admissible there too, else
        this one; outside the set here, the neighbouring grid speed that brings it back the most (down
        when the roll binds, its response falling with V_ox, Eq. (K_P); up at a crawl, where the rear
        steer binds); neither: hold the speed. Never a brake into the crawl."""
        top = len(self.speeds_mps) - 1
        up = np.minimum(i + 1, top)
        up_rows = _dot(self.free_t[up], x0) + _dot(self.ref_t[up], v) + self.dist[up] * dc[:, None] - self.tilt_rows * tilt[:, None]
        inside = np.where((i < top) & (excess(up_rows, self.room[up]) <= 0.0), up, i)
        if admissible.all():
            return self.speeds_mps[inside]
        best, best_k = excess(self._pair_rows(i, x0, v, dc, tilt), self.pair_room[i]), i
        for k, allowed in ((i - 2, np.ones(len(i), dtype=bool)), (i + 1, v_ox < self.cfg.crawl_speed_mps)):
            ok = allowed & (k >= 0) & (k <= top)
            kk = np.minimum(np.maximum(k, 0), top)
            e = excess(self._pair_rows(kk, x0, v, dc, tilt), self.pair_room[kk])
            better = ok & (e < best - 1e-9)
            best, best_k = np.where(better, e, best), np.where(better, kk, best_k)
        return self.speeds_mps[np.where(admissible, inside, best_k)]

    # -- outside locomotion -------------------------------------------------------------------
    def limit_p1yd(self, p1yd_m):
        """At standstill P1y settles at P1yd (Eq. (u_DCM) with the feed-forward): the roll it gives,
        -P1yd / l_eq, within the roll bound of the road's tilt, |phi_b - c| <= roll_limit."""
        out = self._limit_p1yd(self._in(p1yd_m), self._tilt)
        return float(out[0]) if self.lone else out

    def _limit_p1yd(self, p1yd_m: np.ndarray, tilt: np.ndarray) -> np.ndarray:
        lo = -self.l_eq * np.sin(self.roll_limit_rad + tilt)
        hi = self.l_eq * np.sin(self.roll_limit_rad - tilt)
        return np.where(lo <= hi, np.minimum(np.maximum(p1yd_m, lo), hi), 0.5 * (lo + hi))

    def standstill(self, p1yd_m, dt_s: float, road_tilt_rad=0.0, which=True):
        """Outside locomotion: delta_f back to 0 (standstill balance assumes it, paper before
        Eq. (tau_drive)) at the servo's rate, P1yd within the roll bound. Returns (delta_f, P1yd)."""
        w = self._in(which).astype(bool)
        tilt = self._tilt = np.where(w, self._in(road_tilt_rad), self._tilt)
        asked = self._in(p1yd_m)
        p1yd = self._limit_p1yd(asked, tilt)
        step = self.cfg.front_steer_rate_rps * dt_s
        df = self._v[:, 0]
        df = df + np.minimum(np.maximum(-df, -step), step)
        self._v = np.where(w[:, None], np.stack([df, p1yd, np.zeros(self.n)], axis=1), self._v)
        self._v_limit = np.where(w, np.nan, self._v_limit)  # locomotion starts from the governed limit, not from the last one
        self._since_s = np.where(w, np.inf, self._since_s)
        limited = np.zeros((self.n, len(LIMIT_NAMES)), dtype=bool)
        limited[:, 0] = p1yd != asked
        self._limited = np.where(w[:, None], limited, self._limited)
        s = self._status
        s["steer_limit_rad"] = np.where(w, 0.0, s["steer_limit_rad"])
        s["predicted_roll_rad"] = np.where(w, -np.arcsin(np.minimum(np.maximum(p1yd / self.l_eq, -1.0), 1.0)), s["predicted_roll_rad"])
        s["predicted_yaw_rate_rps"] = np.where(w, 0.0, s["predicted_yaw_rate_rps"])
        s["speed_limit_mps"] = np.where(w, float(self.speeds_mps[-1]), s["speed_limit_mps"])
        s["admissible"] = np.where(w, True, s["admissible"])
        return self._out(df), self._out(p1yd)

    def give_way_p1yd(self, p1yd_m, which=True) -> None:
        """At standstill, the lean request given way to the spin it drives (standstill.spin_share): applied, and said."""
        w = self._in(which).astype(bool)
        self._v[:, 1] = np.where(w, self._in(p1yd_m), self._v[:, 1])
        self._limited[:, 0] |= w

    def mark_limited(self, what: str, which=True) -> None:
        """Name `what` in this tick's status as limited (the kept clamp drive, the standstill spin share)."""
        k = LIMIT_NAMES.index(what)
        self._limited[:, k] |= self._in(which).astype(bool)
