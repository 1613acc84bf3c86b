"""Record a twin's state at a fixed rate into numpy series for metrics and plots."""

from __future__ import annotations

import math

import numpy as np

from control.config import LIMBS

LIMB_PLOT_JOINTS = ("lf_shoulder", "lf_elbow", "lf_foot", "rf_shoulder", "lh_hip", "lh_knee", "rh_hip")


class Recorder:
    """Step a twin in `dt_s` chunks, keeping the fields the plots and metrics need."""

    def __init__(self, twin, dt_s: float = 0.01) -> None:
        self.twin = twin
        self.dt_s = dt_s
        self.rows: list[dict] = []
        self.markers: list[tuple[float, str]] = []

    def mark(self, label: str) -> None:
        self.markers.append((self.twin.data.time, label))

    def run(self, seconds: float, rider=None) -> None:
        """Advance `seconds`; `rider(state) -> None` may set inputs before each chunk."""
        n = int(round(seconds / self.dt_s))
        state = self.twin.state()
        for _ in range(n):
            if rider is not None:
                rider(state)
            state = self.twin.step(self.dt_s)
            self._keep(state)

    def _keep(self, s: dict) -> None:
        row = {
            "t": s["t"], "roll": s["roll_rad"], "roll_est": s["roll_est_rad"] if s.get("roll_est_rad") is not None else float("nan"), "delta_r": s["delta_r_rad"], "delta_f": s["delta_f_rad"],
            "v_ox": s["v_ox_mps"], "tau": s["tau_drive_nm"], "tau_fa": s["tau_fore_aft_nm"],
            "p1y": s["p1y_m"], "p1yd": s["p1yd_m"], "v_by": s["v_by_mps"], "v_byd": s["v_byd_mps"],
            "yaw": s["yaw_rad"], "yaw_rate": s["yaw_rate_rps"], "x": s["base"]["pos_m"][0], "y": s["base"]["pos_m"][1],
            "lean": s["rider"]["lean_rad"], "mode": s["mode"], "gait": s["gait"],
            "outrigger": s["outrigger_contact"], "neck_pitch": s["neck"]["pitch_rad"], "neck_yaw": s["neck"]["yaw_rad"],
            "theta_cpg": s["theta_cpg_rad"],
        }
        for j in LIMBS:
            row[f"phase_{j}"] = s["limbs"][j]["phase_rad"]
            row[f"stance_{j}"] = s["limbs"][j]["stance"]
        for name in LIMB_PLOT_JOINTS:
            row[name] = s["joints"][name]
        self.rows.append(row)

    def series(self) -> dict:
        """Column arrays (strings stay as object arrays)."""
        if not self.rows:
            return {}
        return {k: np.array([r[k] for r in self.rows]) for k in self.rows[0]}


def wrap(a):
    return np.arctan2(np.sin(a), np.cos(a))


def window(series: dict, t0: float, t1: float) -> np.ndarray:
    """Boolean mask of samples with t0 <= t < t1."""
    t = series["t"]
    return (t >= t0) & (t < t1)


def settle_time(t: np.ndarray, x: np.ndarray, t_start: float, threshold: float, t_end: float = math.inf) -> float:
    """Time after t_start until |x| stays below threshold up to t_end (inf if never)."""
    after = (t >= t_start) & (t < t_end)
    above = np.where(after & (np.abs(x) >= threshold))[0]
    if len(above) == 0:
        return 0.0
    last = above[-1]
    if last + 1 >= len(t) or t[last + 1] >= t_end:
        return math.inf
    return float(t[last + 1] - t_start)
