"""Plots of scenario runs, analogous to the paper's result figures (matplotlib, Agg)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from control.config import LIMBS, OUTRIGGER_LIMIT_RAD  # noqa: E402

MODE_COLOURS = {"standstill": "#dfe8f5", "transition": "#fbe9c8", "locomotion": "#ffffff", "support": "#e3f1dd"}
GAIT_COLOURS = {"stop": "#eeeeee", "trot": "#d8ecd5", "gallop": "#f5d6d0"}
LIMB_COLOURS = {"LF": "#1f77b4", "RF": "#ff7f0e", "LH": "#2ca02c", "RH": "#d62728"}


def _spans(t: np.ndarray, labels: np.ndarray):
    """(start, end, label) runs of a label series."""
    if len(t) == 0:
        return
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or labels[i] != labels[start]:
            yield t[start], t[min(i, len(t) - 1)], labels[start]
            start = i


def _shade(ax, t, labels, colours):
    for a, b, lab in _spans(t, labels):
        ax.axvspan(a, b, color=colours.get(str(lab), "#ffffff"), lw=0, zorder=0)


def _markers(ax, markers, top: bool):
    for tm, label in markers:
        ax.axvline(tm, color="0.45", lw=0.7, ls=":", zorder=1)
        if top:
            ax.text(tm, 1.02, label, transform=ax.get_xaxis_transform(), fontsize=7, rotation=30, ha="left", va="bottom")


def body_dynamics(series: dict, markers: list, path: Path, title: str, compare: dict | None = None, compare_label: str = "") -> Path:
    """phi_b, delta_r, V_ox, tau_drive over time, shaded by mode (paper Figs. plot1, bump)."""
    t = series["t"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 8.5), sharex=True, constrained_layout=True)
    fig.suptitle(title)
    lim = OUTRIGGER_LIMIT_RAD
    rows = [
        ("roll", r"$\phi_b$ [rad]"), ("delta_r", r"$\delta_r$ [rad]"), ("v_ox", r"$V_{ox}$ [m/s]"), ("tau", r"$\tau_{drive}$ [N m]"),
    ]
    for ax, (key, label) in zip(axes, rows):
        _shade(ax, t, series["mode"], MODE_COLOURS)
        main_label = "VEF on" if compare is not None else None
        ax.plot(t, series[key], lw=1.1, color="C0", label=main_label, zorder=3)
        if compare is not None:
            ax.plot(compare["t"], compare[key], lw=1.0, color="C3", alpha=0.8, label=compare_label, zorder=2)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].axhline(lim, color="r", ls="--", lw=0.9)
    axes[0].axhline(-lim, color="r", ls="--", lw=0.9, label=f"outrigger contact $\\pm${lim} rad")
    top = max(lim * 1.15, float(np.max(np.abs(series["roll"]))) * 1.1)
    axes[0].set_ylim(-top, top)
    for v in (math.pi / 2, -math.pi / 2):
        axes[1].axhline(v, color="0.5", ls=":", lw=0.8)
    axes[1].set_yticks([-math.pi / 2, -math.pi / 4, 0, math.pi / 4, math.pi / 2])
    axes[1].set_yticklabels([r"$-\pi/2$", r"$-\pi/4$", "0", r"$\pi/4$", r"$\pi/2$"])
    axes[2].axhline(1.5, color="0.4", ls="--", lw=0.8, label="$v_{th}$ = 1.5 m/s (trot/gallop)")
    axes[2].axhline(2.2, color="r", ls="--", lw=0.8, label="limb limit 2.2 m/s")
    if "tau_fa" in series:
        axes[3].plot(t, series["tau_fa"], lw=0.7, color="C2", label="fore-aft perturbation part", zorder=3)
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    _markers(axes[0], markers, top=True)
    for ax in axes[1:]:
        _markers(ax, markers, top=False)
    axes[-1].set_xlabel("time [s]  (background: standstill blue, transition amber, locomotion white)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def limbs_and_neck(series: dict, markers: list, path: Path, title: str) -> Path:
    """Neck angles, limb joint angles and the footfall pattern, shaded by gait (paper Fig. plot3)."""
    t = series["t"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 8.5), sharex=True, constrained_layout=True,
                             gridspec_kw={"height_ratios": [1, 1.2, 1.2, 0.9]})
    fig.suptitle(title)
    for ax in axes:
        _shade(ax, t, series["gait"], GAIT_COLOURS)
        ax.grid(alpha=0.3)
    axes[0].plot(t, series["neck_pitch"], label="neck pitch", lw=1)
    axes[0].plot(t, series["neck_yaw"], label="neck yaw", lw=1)
    axes[0].set_ylabel("neck [rad]")
    for name, c in (("lf_shoulder", "C0"), ("lf_elbow", "C1"), ("lf_foot", "C2"), ("rf_shoulder", "C3")):
        axes[1].plot(t, series[name], label=name, lw=0.9, color=c)
    axes[1].set_ylabel("forelimb [rad]")
    for name, c in (("lh_hip", "C0"), ("lh_knee", "C1"), ("rh_hip", "C3")):
        axes[2].plot(t, series[name], label=name, lw=0.9, color=c)
    axes[2].set_ylabel("hindlimb [rad]")
    for k, j in enumerate(LIMBS):
        st = series[f"stance_{j}"].astype(bool)
        spans = [(a, b - a) for a, b, lab in _spans(t, st) if lab]
        axes[3].broken_barh(spans, (3 - k - 0.4, 0.8), color=LIMB_COLOURS[j])
    axes[3].set_yticks([3, 2, 1, 0])
    axes[3].set_yticklabels(list(LIMBS))
    axes[3].set_ylabel("stance")
    for ax in axes[:3]:
        ax.legend(loc="upper right", fontsize=7, ncol=4, framealpha=0.8)
    _markers(axes[0], markers, top=True)
    axes[-1].set_xlabel("time [s]  (background: trot green, gallop red, stop grey)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def trajectory(series: dict, path: Path, title: str, ramp_x_m: float | None = None) -> Path:
    """Top view of the trunk's path coloured by V_ox (paper Fig. tra)."""
    fig, ax = plt.subplots(figsize=(7, 6), constrained_layout=True)
    x, y = series["x"], series["y"]
    sc = ax.scatter(x, y, c=series["v_ox"], s=3, cmap="viridis")
    fig.colorbar(sc, ax=ax, label=r"$V_{ox}$ [m/s]")
    ax.plot(x[0], y[0], "go", label="start")
    ax.plot(x[-1], y[-1], "rs", label="end")
    if ramp_x_m is not None:
        ax.axvspan(ramp_x_m - 0.15, ramp_x_m + 0.15, color="gold", alpha=0.6, label="cable ramp")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_plots(result, out_dir: Path) -> list[Path]:
    """All plots of one scenario result into out_dir; returns the files."""
    out_dir.mkdir(parents=True, exist_ok=True)
    s, name = result.series, result.name
    paths = []
    if name == "turns":
        return []  # a table (twin-scenario prints it), no time series
    if name == "cant":
        from twin.scenarios.cant import cant_figure

        return [cant_figure(result, out_dir / "cant_comparison.png")]
    if name == "slope":
        return [body_dynamics(run, [], out_dir / f"slope_{which}_body.png", f"slope: 3 deg {which}: start, the rider asks for 1.0 m/s, stop")
                for which, run in result.extra["runs"].items()]
    if name == "onset":
        paths.append(body_dynamics(s, result.markers, out_dir / f"{name}_body.png",
                                   "Onset of locomotion: VEF on vs off", compare=result.extra["no_vef_series"], compare_label="VEF off"))
    else:
        paths.append(body_dynamics(s, result.markers, out_dir / f"{name}_body.png", f"{name}: body dynamics"))
    paths.append(limbs_and_neck(s, result.markers, out_dir / f"{name}_limbs.png", f"{name}: neck, limbs and footfalls"))
    ramp = 5.0 if name == "bump" else None
    paths.append(trajectory(s, out_dir / f"{name}_trajectory.png", f"{name}: trajectory (top view)", ramp))
    return paths
