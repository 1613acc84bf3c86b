"""report.png of a campaign: peak-|phi_b| histograms, contact-free fractions, the worst rides' traces."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from twin.campaign.ride import FALL_ROLL_RAD  # noqa: E402
from twin.twin import nominal_geometry  # noqa: E402


def write_report(records: list, summary: dict, path: Path, worst: int = 6) -> Path:
    outrigger_rad = nominal_geometry(True, 70.0).outrigger_rad  # Table I, for the reference lines
    names = list(summary["profiles"])
    fig = plt.figure(figsize=(13, 8.5), constrained_layout=True)
    grid = fig.add_gridspec(2, 2)
    ax_h = fig.add_subplot(grid[0, 0])
    bins = np.linspace(0.0, max(0.3, max((r["peak_roll_rad"] for r in records), default=0.1)), 40)
    for name in names:
        peaks = [min(r["peak_roll_rad"], bins[-1]) for r in records if r["profile"] == name]
        ax_h.hist(peaks, bins=bins, histtype="step", linewidth=1.6, label=f"{name} ({len(peaks)})")
    ax_h.axvline(outrigger_rad, color="k", linestyle="--", linewidth=1)
    ax_h.text(outrigger_rad, ax_h.get_ylim()[1] * 0.95, " outriggers", va="top")
    ax_h.axvline(FALL_ROLL_RAD, color="r", linestyle=":", linewidth=1)
    ax_h.text(FALL_ROLL_RAD, ax_h.get_ylim()[1] * 0.80, " fallen", va="top", color="r")
    ax_h.set_xlabel("peak |φ_b| of a ride, rad")
    ax_h.set_ylabel("rides")
    ax_h.set_title("Peak roll per ride")
    ax_h.legend(fontsize=8)

    ax_b = fig.add_subplot(grid[0, 1])
    fr = [summary["profiles"][n]["contact_free_fraction"] * 100 for n in names]
    cap = [summary["profiles"][n]["capsized"] for n in names]
    bars = ax_b.bar(names, fr, color=["#2ca02c" if c == 0 else "#d62728" for c in cap])
    for b, f, c, n in zip(bars, fr, cap, names):
        ax_b.text(b.get_x() + b.get_width() / 2, f + 1, f"{f:.1f} %\n{c} capsized", ha="center", fontsize=8)
    ax_b.axhline(99, color="k", linestyle="--", linewidth=0.8)
    ax_b.axhline(97, color="gray", linestyle=":", linewidth=0.8)
    ax_b.set_ylim(0, 115)
    ax_b.set_ylabel("rides with no outrigger contact, %")
    ax_b.set_title("Contact-free rides (green: no capsize; dashed 99 %, dotted 97 %)")
    ax_b.tick_params(axis="x", labelsize=8)

    ax_t = fig.add_subplot(grid[1, :])
    traced = [r for r in records if "roll_10hz_rad" in r]  # (records read back from rides.jsonl carry none)
    for r in sorted(traced, key=lambda r: -r["peak_roll_rad"])[:worst]:
        y = np.array(r["roll_10hz_rad"])
        ax_t.plot(np.arange(1, len(y) + 1) * 0.1, y, linewidth=1,
                  label=f"{r['profile']} #{r['index']} seed {r['seed']} (peak {r['peak_roll_rad']:.3f} rad)")
    for s in (1, -1):
        ax_t.axhline(s * outrigger_rad, color="k", linestyle="--", linewidth=0.8)
    ax_t.set_xlabel("t, s")
    ax_t.set_ylabel("φ_b, rad")
    ax_t.set_title(f"The {worst} rides with the largest peak roll")
    ax_t.legend(fontsize=7, loc="upper left", ncol=2)
    rides = summary.get("rides_per_profile")
    fig.suptitle(f"Robustness campaign: {rides} rides x {summary.get('seconds_per_ride')} s per profile, "
                 f"plant variations {'on' if summary.get('plant_variations') else 'off'}")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)
