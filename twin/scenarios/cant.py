"""Scenarios on inclined roads (issue 12, item 4): the cant the paper names, and slopes.

`cant`: straight at 1.5 m/s for 20 s on a road tilted 0.035 rad (2 deg) sideways, no steer and no
lean, for the paper's base model with the VEF, the same without the VEF, and our front_rear law
(control/front_rear.py); the same on the flat road for reference. Reported per controller: rear
steer activity (RMS delta_r and delta_r_dot), lateral drift from the straight line, heading
drift, outrigger contacts.

`slope`: start, ride at 1.0 m/s and stop on 3 deg up and 3 deg down.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from control.config import ControlConfig
from twin.scenarios.library import ScenarioResult, SpeedRider, _outrigger_events
from twin.scenarios.recorder import Recorder
from twin.twin import Twin

CANT_RAD = 0.035
CANT_SPEED_MPS = 1.5
CANT_WINDOW_S = 20.0
# The cant compares the paper's own claim (its law of Eq. (u_run) with the VEF, and without) and
# our front_rear law, each on the controller asked for (front_rear: on the protected one). The
# paper's controller as published does not start on the cant: its standstill law never brings the
# sideways-rolling support to rest there, and the start waits for the robot to be still.
CONTROLLERS = {  # label: (vef, locomotion law)
    "base model + VEF (paper)": (True, "paper"),
    "base model, no VEF": (False, "paper"),
    "front_rear (ours)": (True, "front_rear"),
}


def _cant_run(vef: bool, law: str, controller: str, terrain: str, angle: float, seed: int) -> dict:
    tw = Twin(rider=True, vef=vef, seed=seed, terrain=terrain, terrain_angle_rad=angle,
              control=ControlConfig(locomotion_law=law, controller=controller))
    rec = Recorder(tw)
    rider = SpeedRider(tw)
    rec.run(4.0, rider)  # stand on the road first: the keyframe is upright to the road, not to gravity
    rider.v_target = CANT_SPEED_MPS
    rec.run(8.0, rider)  # start and settle at speed
    t0 = tw.time_s
    pose0 = tw.state()["base"]
    yaw0 = tw.state()["yaw_rad"]
    rec.run(CANT_WINDOW_S, rider)
    s = rec.series()
    w = s["t"] >= t0
    t, dr = s["t"][w], s["delta_r"][w]
    x, y = s["x"][w] - pose0["pos_m"][0], s["y"][w] - pose0["pos_m"][1]
    # Lateral drift: distance from the line the robot was on at t0 (its heading then).
    lateral = -math.sin(yaw0) * x + math.cos(yaw0) * y
    heading = np.unwrap(s["yaw"][w]) - yaw0
    return {
        "full_series": s,
        "series": {"t": t - t0, "delta_r": dr, "lateral": lateral, "heading": heading, "roll": s["roll"][w]},
        "rms_delta_r_rad": float(np.sqrt(np.mean(dr**2))),
        "rms_delta_r_rate_rps": float(np.sqrt(np.mean(np.gradient(dr, t) ** 2))),
        "lateral_drift_m": float(lateral[-1]),
        "heading_drift_rad": float(heading[-1]),
        "mean_roll_rad": float(np.mean(s["roll"][w])),
        "outrigger_events": _outrigger_events(tw),
        "final_mode": s["mode"][-1],
    }


def cant(seed: int = 0, controller: str = "protected") -> ScenarioResult:
    """Straight at 1.5 m/s, 20 s, on a 2 deg cant and on the flat, for three controllers."""
    runs, metrics = {}, {}
    for label, (vef, law) in CONTROLLERS.items():
        ctrl = "protected" if law == "front_rear" else controller
        for terrain, angle in (("cross_slope", CANT_RAD), ("flat", 0.0)):
            r = _cant_run(vef, law, ctrl, terrain, angle, seed)
            runs[(label, terrain)] = r
            metrics[f"{label} | {terrain}"] = {k: v for k, v in r.items() if k not in ("series", "full_series")}
    paper, no_vef = metrics["base model + VEF (paper) | cross_slope"], metrics["base model, no VEF | cross_slope"]
    checks = {
        "every_run_stays_in_locomotion": all(m["final_mode"] == "locomotion" for m in metrics.values()),
        "no_outrigger_contact_with_the_vef": paper["outrigger_events"] == 0,
    }
    metrics["vef_rear_steer_rms_ratio"] = paper["rms_delta_r_rad"] / max(no_vef["rms_delta_r_rad"], 1e-9)
    metrics["vef_holds_the_line_better"] = abs(paper["lateral_drift_m"]) < abs(no_vef["lateral_drift_m"])
    main = runs[("base model + VEF (paper)", "cross_slope")]["full_series"]
    return ScenarioResult("cant", metrics, checks, main, [], extra={"runs": runs})


def slope(seed: int = 0, controller: str = "protected", angle_rad: float = math.radians(3.0)) -> ScenarioResult:
    """Start, ride at 1.0 m/s for 10 s and stop, 3 deg uphill and 3 deg downhill."""
    metrics, runs = {}, {}
    for name, a in (("uphill", angle_rad), ("downhill", -angle_rad)):
        tw = Twin(rider=True, seed=seed, terrain="slope", terrain_angle_rad=a, controller=controller)
        rec = Recorder(tw)
        rider = SpeedRider(tw)
        rec.run(2.0, rider)
        rider.v_target = 1.0
        rec.run(12.0, rider)
        v_ride = float(np.mean(rec.series()["v_ox"][-300:]))
        rider.v_target, rider.brake = 0.0, -0.6
        rec.run(8.0, rider)
        rider.brake = 0.0
        rec.run(4.0, rider)
        s = rec.series()
        runs[name] = s
        metrics[name] = {
            "mean_v_ox_riding_mps": v_ride,
            "peak_abs_roll_rad": float(np.max(np.abs(s["roll"]))),
            "v_ox_4s_after_stop_mps": float(s["v_ox"][-1]),
            "final_mode": s["mode"][-1],
            "outrigger_events": _outrigger_events(tw),
        }
    checks = {f"{n}_no_outrigger_contact": m["outrigger_events"] == 0 for n, m in metrics.items()}
    checks.update({f"{n}_stops_and_stands": m["final_mode"] == "standstill" and abs(m["v_ox_4s_after_stop_mps"]) < 0.05
                   for n, m in metrics.items()})
    return ScenarioResult("slope", metrics, checks, runs["uphill"], [], extra={"runs": runs})


def cant_figure(result: ScenarioResult, path: Path) -> Path:
    """Rear steer, lateral drift and heading against time, per controller (the paper's figure style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(9, 9.5), sharex=True)
    colours = dict(zip(CONTROLLERS, ("#1f5fa8", "#c0392b", "#2e7d32")))
    for (label, terrain), r in result.extra["runs"].items():
        s, style = r["series"], ("-" if terrain == "cross_slope" else ":")
        kw = dict(color=colours[label], ls=style, lw=1.3 if terrain == "cross_slope" else 1.0,
                  label=f"{label}, {'2 deg cant' if terrain == 'cross_slope' else 'flat'}")
        axes[0].plot(s["t"], s["delta_r"], **kw)
        axes[1].plot(s["t"], s["roll"], **kw)
        axes[2].plot(s["t"], s["lateral"], **kw)
        axes[3].plot(s["t"], s["heading"], **kw)
    for ax, lab in zip(axes, ("δr, rad", "φ_b (road), rad", "lateral drift, m", "heading drift, rad")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2, loc="upper right")
    axes[-1].set_xlabel("t, s (after 4 s standing and 8 s to start and settle at 1.5 m/s)")
    fig.suptitle("Straight at 1.5 m/s, no steer, no lean: a road tilted 0.035 rad sideways (solid) against the flat (dotted)",
                 fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["cant", "slope", "cant_figure"]
