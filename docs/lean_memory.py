"""The speed limit a remembered lean sets, against the one a held lean sets (docs/ROBUSTNESS.md,
eleventh session; control/envelope.py, Envelope.speed_allowance_mps).

    .venv/bin/python docs/lean_memory.py    # writes docs/lean_memory.png

Both are the closed form of Eqs. (state_eq_run), (u_run), (K_P): the steady |P1y| to a
disturbance d grows as 1/(L_f omega - V_ox). A lean held now may use held_disturbance_share of the
roll budget (room for its reversal); the largest lean held in the last lean_memory_s, thrown again
from upright, may use lean_memory_share of it. The dots are full 0.3 rad leans held at standstill
in MuJoCo (d_slow after 11 s), per rider mass. The right panel is the fourteenth session's prior:
a ride begins remembering a full lean of the rider the controller was told of (70 kg), so the top
speed of a rider who has not leaned yet rises to 2.2 m/s as it fades.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from control.config import ControlConfig  # noqa: E402
from control.controller import Controller  # noqa: E402
from twin.twin import nominal_geometry  # noqa: E402

FULL_LEANS = {45: 0.102, 64: 0.133, 85: 0.184, 105: 0.148}  # rider kg -> d_slow, m/s^2 (measured)


def curves(d_grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(speed limit with d held now, speed limit with d remembered and the rider upright), m/s."""
    c = ControlConfig()
    ctl = Controller(nominal_geometry(True, 70.0), c)
    env, v_max = ctl.envelope, ctl.v_limit_mps
    held, remembered = [], []
    for d in d_grid:
        env.d_slow_mps2, env.d_peak_mps2 = d, d
        held.append(env.speed_allowance_mps(v_max))
        env.d_slow_mps2 = 0.0
        remembered.append(env.speed_allowance_mps(v_max))
    return np.array(held), np.array(remembered)


def first_seconds(t_s: np.ndarray, control: ControlConfig) -> np.ndarray:
    """The speed limit over a ride's first seconds for a rider who does not lean, m/s."""
    ctl = Controller(nominal_geometry(True, 70.0), control)
    env, v_max, dt = ctl.envelope, ctl.v_limit_mps, 0.002
    out, t = [], 0.0
    for target in t_s:
        while t < target - 1e-9:
            env.remember_disturbance(dt)
            t += dt
        out.append(env.speed_allowance_mps(v_max))
    return np.array(out)


def _speed_axes(ax, xlabel: str, x_max: float, legend_loc: str, title: str) -> None:
    """A speed-limit panel's axes (0-2.4 m/s), one per panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel("speed limit, m/s")
    ax.set_ylim(0.0, 2.4)
    ax.set_xlim(0.0, x_max)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc=legend_loc)
    ax.set_title(title, fontsize=10)


def main(out: Path = Path(__file__).with_name("lean_memory.png")) -> Path:
    d = np.linspace(0.0, 0.22, 221)
    held, remembered = curves(d)
    fig, (ax, ax_t) = plt.subplots(1, 2, figsize=(11.5, 4.2), dpi=110, gridspec_kw={"width_ratios": [1.6, 1.0]})
    ax.plot(d, remembered, color="tab:blue", lw=2, label="a lean remembered, rider upright now (lean memory, ours)")
    ax.plot(d, held, color="tab:red", lw=2, ls="--", label="the lean held now (0.35 of the budget, eighth session)")
    for kg, dk in FULL_LEANS.items():
        v = float(np.interp(dk, d, remembered))
        ax.plot([dk], [v], "o", color="tab:blue")
        ax.annotate(f"{kg} kg, full lean", (dk, v), textcoords="offset points", xytext=(6, 6), fontsize=8)
    ax.axhline(ControlConfig().gait.v_th_mps, color="0.5", lw=0.8, ls=":")
    ax.text(0.003, ControlConfig().gait.v_th_mps + 0.03, "trot / gallop, v_th = 1.5 m/s", fontsize=8, color="0.35")
    _speed_axes(ax, "disturbance d (slow part of the observer's estimate), m/s²", 0.22, "upper right",
                "The speed the envelope allows (paper top speed 2.2 m/s)")
    prior = ControlConfig().envelope.lean_memory_prior_share * nominal_geometry(True, 70.0).full_lean_d_mps2
    ax.axvline(prior, color="tab:green", lw=1, ls="-.")
    ax.text(prior + 0.002, 0.15, f"prior: 70 kg full lean\n(g dy / h = {prior:.3f})", fontsize=8, color="tab:green")
    t = np.linspace(0.0, 40.0, 81)
    c = ControlConfig()
    without = dataclasses.replace(c, envelope=dataclasses.replace(c.envelope, lean_memory_prior_share=0.0))
    ax_t.plot(t, first_seconds(t, c), color="tab:green", lw=2, label="with the prior (fourteenth session)")
    ax_t.plot(t, first_seconds(t, without), color="tab:blue", lw=2, ls="--", label="memory starting at 0 (eleventh)")
    ax_t.axhline(c.gait.v_th_mps, color="0.5", lw=0.8, ls=":")
    _speed_axes(ax_t, "time since the ride began, no lean, s", 40.0, "lower right", "A ride's first seconds, before any lean")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


if __name__ == "__main__":
    print(main())
