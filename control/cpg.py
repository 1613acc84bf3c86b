"""Rhythm generation: CPG phase, gait selection, per-limb phase lag (paper Sec. III-A)."""

from __future__ import annotations

import math


from control.config import LIMBS, GaitConfig

# Table II: phase offsets Delta theta_j (rad) per gait, for LF, RF, LH, RH.
PHASE_OFFSETS_RAD = {
    "stop": {"LF": 0.0, "RF": 0.0, "LH": 0.0, "RH": 0.0},
    "trot": {"LF": 0.0, "RF": math.pi, "LH": math.pi, "RH": 0.0},
    "gallop": {"LF": math.pi, "RF": math.pi, "LH": 0.0, "RH": 0.0},
}
GAITS = ("stop", "trot", "gallop")


def cpg_phase_rate(v_ox_mps: float, pi_over_w_traj_per_m: float = 3.5) -> float:
    """d theta_CPG / dt = (pi / w_traj) V_ox, rad/s. Paper Eq. (theta_CPG)."""
    return pi_over_w_traj_per_m * v_ox_mps


def gait_for_speed(v_ox_mps: float, eps_v_mps: float = 0.05, v_th_mps: float = 1.5) -> str:
    """Table II without memory: stop below eps_v, trot up to v_th, gallop above."""
    if v_ox_mps < eps_v_mps:
        return "stop"
    if v_ox_mps <= v_th_mps:
        return "trot"
    return "gallop"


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

    def __init__(self, config: GaitConfig, gait: str = "stop") -> None:
        self.config = config
        self.gait = gait
        self._candidate = gait
        self._candidate_s = 0.0

    def update(self, v_ox_mps: float, dt_s: float = 0.0) -> str:
        """Feed one V_ox sample (m/s) taken dt_s after the previous one; return the gait."""
        wanted = self._banded(v_ox_mps)
        if wanted == self.gait:
            self._candidate, self._candidate_s = wanted, 0.0
            return self.gait
        if wanted != self._candidate:
            self._candidate, self._candidate_s = wanted, 0.0
        self._candidate_s += dt_s
        if self._candidate_s + 1e-12 >= self.config.gait_dwell_s:
            self.gait = wanted
            self._candidate_s = 0.0
        return self.gait

    def _banded(self, v_ox_mps: float) -> str:
        c = self.config
        v = abs(v_ox_mps)  # the limbs step the same way when reversing
        h_stop = min(c.hysteresis_mps, 0.5 * c.eps_v_mps)
        h_run = c.hysteresis_mps
        g = self.gait
        if g == "stop" and v >= c.eps_v_mps + h_stop:
            g = "trot"
        if g == "trot" and v > c.v_th_mps + h_run:
            g = "gallop"
        if g == "gallop" and v < c.v_th_mps - h_run:
            g = "trot"
        if g == "trot" and v < c.eps_v_mps - h_stop:
            g = "stop"
        if h_stop == 0.0 and h_run == 0.0:
            g = gait_for_speed(v, c.eps_v_mps, c.v_th_mps)
        return g


def desired_phases(theta_cpg_rad: float, gait: str) -> dict:
    """theta_jd = theta_CPG + Delta theta_j. Paper Eq. (theta_d) with Table II."""
    return {j: theta_cpg_rad + PHASE_OFFSETS_RAD[gait][j] for j in LIMBS}


def lag_step(theta_rad: float, theta_d_rad: float, k_theta_per_s: float, dt_s: float) -> float:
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

    def __init__(self, config: GaitConfig) -> None:
        self.config = config
        self.selector = GaitSelector(config)
        self.theta_cpg_rad = 0.0
        self.theta_rad = {j: 0.0 for j in LIMBS}
        self.theta_d_rad = {j: 0.0 for j in LIMBS}
        self.phase_rate_rps = {j: 0.0 for j in LIMBS}
        self._decay_dt, self._decay = None, 1.0

    @property
    def gait(self) -> str:
        return self.selector.gait

    def step(self, v_ox_mps: float, dt_s: float) -> None:
        c = self.config
        gait = self.selector.update(v_ox_mps, dt_s)
        self.theta_cpg_rad += cpg_phase_rate(abs(v_ox_mps), c.pi_over_w_traj_per_m) * dt_s
        self.theta_d_rad = desired_phases(self.theta_cpg_rad, gait)
        if dt_s != self._decay_dt:  # exp(K_theta dt) of lag_step, cached per dt
            self._decay_dt, self._decay = dt_s, math.exp(c.k_theta_per_s * dt_s)
        for j in LIMBS:
            theta_d = self.theta_d_rad[j]
            new = theta_d + (self.theta_rad[j] - theta_d) * self._decay  # = lag_step(...)
            self.phase_rate_rps[j] = (new - self.theta_rad[j]) / dt_s
            self.theta_rad[j] = new
