"""Rhythm generation: CPG phase, gait selection, per-limb phase lag (paper Sec. III-A).

Over a batch (control/arrays.py): each value is a float for one robot or an array over N robots;
gaits are indices into GAITS, so that they fit in an array.
"""

from __future__ import annotations

import math

from control.arrays import batch_namespace, namespace
from control.config import LIMBS, GaitConfig

# Table II: phase offsets Delta theta_j (rad) per gait, for LF, RF, LH, RH.
PHASE_OFFSETS_RAD = {
    "stop": {"LF": 0.0, "RF": 0.0, "LH": 0.0, "RH": 0.0},
    "trot": {"LF": 0.0, "RF": math.pi, "LH": math.pi, "RH": 0.0},
    "gallop": {"LF": math.pi, "RF": math.pi, "LH": 0.0, "RH": 0.0},
}
GAITS = ("stop", "trot", "gallop")
STOP, TROT, GALLOP = 0, 1, 2  # indices into GAITS
_OFFSETS_BY_GAIT = {j: tuple(PHASE_OFFSETS_RAD[g][j] for g in GAITS) for j in LIMBS}


def cpg_phase_rate(v_ox_mps, pi_over_w_traj_per_m: float = 3.5):
    """d theta_CPG / dt = (pi / w_traj) V_ox, rad/s. Paper Eq. (theta_CPG)."""
    return pi_over_w_traj_per_m * v_ox_mps


def gait_for_speed(v_ox_mps, eps_v_mps: float = 0.05, v_th_mps: float = 1.5):
    """Table II without memory, as an index into GAITS: stop below eps_v, trot up to v_th, gallop above."""
    xp = namespace(v_ox_mps)
    return xp.where(v_ox_mps < eps_v_mps, STOP, xp.where(v_ox_mps <= v_th_mps, TROT, GALLOP))


class GaitSelector:
    """Table II with hysteresis.

    Each threshold has a band of +-hysteresis around it (for the stop threshold
    at most half of epsilon_v, so that "stop" still means nearly still): the
    gait goes up when V_ox passes threshold + band and down when it falls below
    threshold - band. A V_ox dwelling at a threshold with noise smaller than
    the band therefore never chatters. On top of the band, a new gait must be
    asked for during `dwell_s` in a row before it is taken, so that noise
    spikes beyond the band are ignored too. With hysteresis = 0 and no dwell
    this is exactly ``gait_for_speed``.
    """

    def __init__(self, config: GaitConfig, n: int | None = None) -> None:
        self.config = config
        xp = batch_namespace(n)
        self.gait = xp.full(n, STOP)  # an index into GAITS, per robot
        self._candidate = xp.full(n, STOP)
        self._candidate_s = xp.full(n, 0.0)

    def update(self, v_ox_mps, dt_s: float = 0.0):
        """Feed one V_ox sample (m/s) taken dt_s after the previous one; return the gait."""
        xp = namespace(v_ox_mps)
        wanted = self._banded(v_ox_mps)
        same = wanted == self.gait
        fresh = same | (wanted != self._candidate)  # a new candidate (or none) starts its dwell afresh
        self._candidate = xp.where(fresh, wanted, self._candidate)
        dwell = xp.where(fresh, 0.0, self._candidate_s) + xp.where(same, 0.0, dt_s)
        taken = xp.logical_not(same) & (dwell + 1e-12 >= self.config.gait_dwell_s)
        self.gait = xp.where(taken, wanted, self.gait)
        self._candidate_s = xp.where(taken, 0.0, dwell)
        return self.gait

    def _banded(self, v_ox_mps):
        c = self.config
        xp = namespace(v_ox_mps)
        v = xp.abs(v_ox_mps)  # the limbs step the same way when reversing
        h_stop = min(c.hysteresis_mps, 0.5 * c.eps_v_mps)
        h_run = c.hysteresis_mps
        if h_stop == 0.0 and h_run == 0.0:
            return gait_for_speed(v, c.eps_v_mps, c.v_th_mps)
        g = self.gait
        g = xp.where((g == STOP) & (v >= c.eps_v_mps + h_stop), TROT, g)
        g = xp.where((g == TROT) & (v > c.v_th_mps + h_run), GALLOP, g)
        g = xp.where((g == GALLOP) & (v < c.v_th_mps - h_run), TROT, g)
        return xp.where((g == TROT) & (v < c.eps_v_mps - h_stop), STOP, g)


def desired_phases(theta_cpg_rad, gait) -> dict:
    """theta_jd = theta_CPG + Delta theta_j, by limb. Paper Eq. (theta_d) with Table II."""
    xp = namespace(gait)
    return {j: theta_cpg_rad + xp.take(_OFFSETS_BY_GAIT[j], gait) for j in LIMBS}


def lag_step(theta_rad, theta_d_rad, k_theta_per_s: float, dt_s: float):
    """One exact step of theta_dot = K_theta (theta - theta_d), theta_d held over dt.

    Paper, first-order lag after Eq. (theta_d); K_theta < 0.
    """
    return theta_d_rad + (theta_rad - theta_d_rad) * math.exp(k_theta_per_s * dt_s)


class Cpg:
    """The CPG phase and the four lagged limb phases.

    As printed, the lag acts on the whole phase: in steady running every limb
    trails theta_CPG by (pi/w_traj) V_ox / |K_theta| (7 rad at 1 m/s), and after
    a stop the limbs keep stepping until they converge, which is the paper's air
    stepping. The neck follows theta_CPG itself (Eq. neck pitch), so it leads
    the limbs by that lag; this is the paper's behaviour, kept as the default.
    """

    def __init__(self, config: GaitConfig, n: int | None = None) -> None:
        self.config = config
        self.selector = GaitSelector(config, n)
        xp = batch_namespace(n)
        self.theta_cpg_rad = xp.full(n, 0.0)
        self.theta_rad = {j: xp.full(n, 0.0) for j in LIMBS}
        self.theta_d_rad = {j: xp.full(n, 0.0) for j in LIMBS}
        self.phase_rate_rps = {j: xp.full(n, 0.0) for j in LIMBS}
        self._decay_dt, self._decay = None, 1.0

    @property
    def gait(self):
        """The gait, an index into GAITS (per robot)."""
        return self.selector.gait

    def step(self, v_ox_mps, dt_s: float) -> None:
        c = self.config
        gait = self.selector.update(v_ox_mps, dt_s)
        self.theta_cpg_rad = self.theta_cpg_rad + cpg_phase_rate(namespace(v_ox_mps).abs(v_ox_mps), c.pi_over_w_traj_per_m) * dt_s
        self.theta_d_rad = desired_phases(self.theta_cpg_rad, gait)
        if dt_s != self._decay_dt:  # exp(K_theta dt) of lag_step, cached per dt
            self._decay_dt, self._decay = dt_s, math.exp(c.k_theta_per_s * dt_s)
        for j in LIMBS:
            theta_d = self.theta_d_rad[j]
            new = theta_d + (self.theta_rad[j] - theta_d) * self._decay  # = lag_step(...)
            self.phase_rate_rps[j] = (new - self.theta_rad[j]) / dt_s
            self.theta_rad[j] = new
