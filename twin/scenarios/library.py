"""The six scenarios and their pass bars (issue: the closed-loop twin).

A scenario builds a Twin, drives it with a scripted rider (or wireless
controller), records it, and returns metrics plus named boolean checks. The
scripted rider is a person: it reads the simulator's truth (what a rider
feels), never the controller's internals.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from control.config import CONTROLLERS, OUTRIGGER_LIMIT_RAD
from twin.model.loader import CABLE_RAMP_X_M
from twin.scenarios.recorder import Recorder, settle_time, window, wrap
from twin.twin import Twin

PUSH_N, PUSH_S = 300.0, 0.1  # a 30 N s lateral push
OUTRIGGER_RAD = OUTRIGGER_LIMIT_RAD


@dataclasses.dataclass
class ScenarioResult:
    name: str
    metrics: dict
    checks: dict
    series: dict
    markers: list
    extra: dict = dataclasses.field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(self.checks.values())

    def summary(self) -> dict:
        return {"scenario": self.name, "passed": self.passed, "metrics": self.metrics, "checks": self.checks}


class SpeedRider:
    """A rider holding a target speed with the grip bar; leans and steers on a schedule."""

    def __init__(self, twin: Twin, gain_per_mps: float = 1.2) -> None:
        self.twin = twin
        self.gain = gain_per_mps
        self.v_target = 0.0
        self.lean_target = 0.0
        self.lean = 0.0
        self.steer = 0.0
        self.brake = None  # throttle used when stopping

    def __call__(self, state: dict) -> None:
        dt = 0.01
        # A person leans at finite speed: 0.3 rad/s.
        self.lean += max(-0.3 * dt, min(0.3 * dt, self.lean_target - self.lean))
        if self.brake is not None:
            throttle = self.brake if state["v_ox_mps"] > 0.05 else 0.0
        elif self.v_target <= 0.0:
            throttle = 0.0
        else:
            throttle = max(-1.0, min(1.0, 0.08 + self.gain * (self.v_target - state["v_ox_mps"])))
        self.twin.set_rider(lean_rad=self.lean, throttle=throttle, steer=self.steer)


def _outrigger_events(tw: Twin) -> int:
    return int(tw.outrigger_events)


def _result(name, rec, metrics, checks, **extra) -> ScenarioResult:
    return ScenarioResult(name, metrics, {k: bool(v) for k, v in checks.items()}, rec.series(), rec.markers, extra)


# -- 1. standstill ----------------------------------------------------------------------------
def standstill(seed: int = 0, controller: str = "protected") -> ScenarioResult:
    """20 s at standstill with a rider, lateral pushes of 30 N s at three times."""
    tw = Twin(rider=True, seed=seed, controller=controller)
    rec = Recorder(tw)
    push_times = (4.0, 10.0, 16.0)
    signs = (1.0, -1.0, 1.0)
    t = 0.0
    for tp, sgn in zip(push_times, signs):
        rec.run(tp - t)
        rec.mark(f"push {'+' if sgn > 0 else '-'}y")
        tw.push((0.0, sgn * PUSH_N, 0.0), PUSH_S)
        t = tp
    rec.run(20.0 - t)
    s = rec.series()
    recover = [settle_time(s["t"], s["roll"], tp, 0.01) for tp in push_times]
    metrics = {
        "duration_s": float(s["t"][-1]),
        "max_abs_roll_rad": float(np.max(np.abs(s["roll"]))),
        "recovery_s": recover,
        "outrigger_events": _outrigger_events(tw),
        "min_abs_delta_r_rad": float(np.min(np.abs(s["delta_r"]))),
        "push_impulse_ns": PUSH_N * PUSH_S,
    }
    checks = {
        "no_outrigger_contact": metrics["outrigger_events"] == 0,
        "roll_back_under_0.01_within_3s": all(r <= 3.0 for r in recover),
        "delta_r_stays_at_pi_over_2": abs(metrics["min_abs_delta_r_rad"] - math.pi / 2) < 0.05,
        "mode_stays_standstill": bool(np.all(s["mode"] == "standstill")),
    }
    return _result("standstill", rec, metrics, checks)


# -- 2. lean ---------------------------------------------------------------------------------
def lean(seed: int = 0, controller: str = "protected") -> ScenarioResult:
    """The rider leans +0.15 rad, then -0.15 rad, at standstill: the robot moves toward the lean."""
    tw = Twin(rider=True, seed=seed, controller=controller)
    rec = Recorder(tw)
    rider = SpeedRider(tw)
    rec.run(2.0, rider)
    y0 = tw.data.qpos[1]
    rec.mark("lean +0.15")
    rider.lean_target = 0.15
    rec.run(5.0, rider)
    y_after_left = tw.data.qpos[1]
    vy_left = float(tw.data.qvel[1])
    rec.mark("lean -0.15")
    rider.lean_target = -0.15
    rec.run(9.0, rider)
    vy_right = float(tw.data.qvel[1])
    rec.mark("upright")
    rider.lean_target = 0.0
    rec.run(2.0, rider)
    s = rec.series()
    metrics = {
        "lateral_displacement_left_lean_m": float(y_after_left - y0),
        "lateral_velocity_end_left_lean_mps": vy_left,
        "lateral_velocity_end_right_lean_mps": vy_right,
        "max_abs_roll_rad": float(np.max(np.abs(s["roll"]))),
        "outrigger_events": _outrigger_events(tw),
    }
    checks = {
        "moves_left_when_leaning_left": metrics["lateral_displacement_left_lean_m"] > 0.05 and vy_left > 0.0,
        "moves_right_when_leaning_right": vy_right < 0.0,
        "keeps_balance": metrics["outrigger_events"] == 0 and metrics["max_abs_roll_rad"] < 0.05,
        "stays_in_standstill_mode": bool(np.all(s["mode"] == "standstill")),
    }
    return _result("lean", rec, metrics, checks)


# -- 3. ride ---------------------------------------------------------------------------------
def _phase_relations(s: dict, mask: np.ndarray) -> dict:
    """Mean wrapped phase differences (rad) over the samples in mask."""
    def mean_diff(a, b):
        d = wrap(s[f"phase_{a}"][mask] - s[f"phase_{b}"][mask])
        return float(np.angle(np.mean(np.exp(1j * d))))

    return {
        "LF-RH": mean_diff("LF", "RH"), "RF-LH": mean_diff("RF", "LH"), "RF-LF": mean_diff("RF", "LF"),
        "LF-RF": mean_diff("LF", "RF"), "LH-RH": mean_diff("LH", "RH"), "LF-LH": mean_diff("LF", "LH"),
    }


def ride(seed: int = 0, controller: str = "protected", rider_mass_kg: float | None = None, cog_height_offset_m: float = 0.0,
         inertia_scale: float = 1.0) -> ScenarioResult:
    """The outdoor course: 2.0 m/s asked (a gallop), trot at 1.0 m/s, a weight-shift turn, stop.

    The paper's controller gallops at 2.0 m/s. The protected one holds the governor's top speed
    with a rider (about 1 m/s: where a full lean of the heaviest rider thrown at any instant still
    fits the roll bound, docs/governor.md) and trots there.
    rider_mass_kg, cog_height_offset_m: a plant the controller is not told about (it keeps
    believing the nominal 70 kg rider and CoG: twin/README.md).
    """
    variation = {} if rider_mass_kg is None else {"rider_mass_kg": rider_mass_kg}
    tw = Twin(rider=True, seed=seed, controller=controller, cog_height_offset_m=cog_height_offset_m, inertia_scale=inertia_scale, **variation)
    rec = Recorder(tw)
    rider = SpeedRider(tw)
    rec.run(2.0, rider)
    rec.mark("2.0 m/s")
    rider.v_target = 2.0
    rec.run(12.0, rider)
    gallop_window = (rec.twin.data.time - 3.0, rec.twin.data.time)
    rec.mark("1.0 m/s")
    rider.v_target = 1.0
    rec.run(9.0, rider)
    trot_window = (rec.twin.data.time - 3.0, rec.twin.data.time)
    rec.mark("lean right")
    rider.lean_target = -0.12
    rec.run(5.0, rider)
    lean_turn_window = (rec.twin.data.time - 3.0, rec.twin.data.time)
    rec.mark("steer left")
    rider.lean_target = 0.0
    rider.steer = 0.5
    rec.run(4.0, rider)
    rider.steer = 0.0
    rec.run(2.0, rider)
    rec.mark("brake")
    rider.v_target = 0.0
    rider.brake = -0.6
    rec.run(8.0, rider)
    s = rec.series()
    g = window(s, *gallop_window)
    tr = window(s, *trot_window)
    lt = window(s, *lean_turn_window)
    rel_g, rel_t = _phase_relations(s, g), _phase_relations(s, tr)
    # Fore-aft perturbation visible in V_ox: V_ox's derivative follows the perturbation torque. Where
    # the rider rides below the speed limit: at the 2.0 m/s gallop with the paper's controller, at the
    # 1.0 m/s trot with the protected one (at its top speed the limiter holds V_ox and masks the ripple).
    fa = g if controller == "paper" else tr
    dv = np.gradient(s["v_ox"][fa], s["t"][fa])
    corr = float(np.corrcoef(dv, s["tau_fa"][fa])[0, 1]) if np.std(s["tau_fa"][fa]) > 0 else 0.0
    v_detr = s["v_ox"][fa] - np.convolve(s["v_ox"][fa], np.ones(51) / 51, mode="same")
    lean_mean = float(np.mean(s["lean"][lt]))
    yaw_rate_mean = float(np.mean(s["yaw_rate"][lt]))
    metrics = {
        "max_v_ox_mps": float(np.max(s["v_ox"])),
        "v_ox_gallop_mps": float(np.mean(s["v_ox"][g])),
        "v_ox_trot_mps": float(np.mean(s["v_ox"][tr])),
        "gait_at_2mps": str(s["gait"][g][-1]),
        "gait_at_1mps": str(s["gait"][tr][-1]),
        "phase_relations_gallop_rad": rel_g,
        "phase_relations_trot_rad": rel_t,
        "fore_aft_v_ox_ripple_mps": float(np.std(v_detr[30:-30])),
        "fore_aft_corr_dv_tau": corr,
        "lean_turn_lean_rad": lean_mean,
        "lean_turn_yaw_rate_rps": yaw_rate_mean,
        "max_abs_roll_rad": float(np.max(np.abs(s["roll"]))),
        "outrigger_events": _outrigger_events(tw),
        "final_mode": str(s["mode"][-1]),
        "final_delta_r_rad": float(s["delta_r"][-1]),
        "distance_m": float(np.sum(np.hypot(np.diff(s["x"]), np.diff(s["y"])))),
    }
    tol = 0.15
    checks = {
        "no_outrigger_contact": metrics["outrigger_events"] == 0,
        "v_ox_never_above_2.2": metrics["max_v_ox_mps"] <= 2.2,
        "trot_at_1mps": metrics["gait_at_1mps"] == "trot" and abs(metrics["v_ox_trot_mps"] - 1.0) < 0.15,
        "trot_phases_LF=RH_RF=LH_pairs_pi": abs(rel_t["LF-RH"]) < tol and abs(rel_t["RF-LH"]) < tol and abs(abs(rel_t["RF-LF"]) - math.pi) < tol,
        "fore_aft_visible_in_v_ox": metrics["fore_aft_v_ox_ripple_mps"] > 0.002 and corr > 0.3,
        "lean_turn_is_counter_intuitive": lean_mean < -0.05 and yaw_rate_mean > 0.02,
        "returns_to_standstill": metrics["final_mode"] == "standstill" and abs(abs(metrics["final_delta_r_rad"]) - math.pi / 2) < 0.05,
    }
    if controller == "paper":  # the paper's gallop at 2.0 m/s
        checks["gallop_at_2mps"] = metrics["gait_at_2mps"] == "gallop" and abs(metrics["v_ox_gallop_mps"] - 2.0) < 0.15
        checks["gallop_phases_LF=RF_LH=RH_fore_hind_pi"] = (abs(rel_g["LF-RF"]) < tol and abs(rel_g["LH-RH"]) < tol
                                                           and abs(abs(rel_g["LF-LH"]) - math.pi) < tol)
    else:  # the governor's top speed with a rider: no faster than the set allows at rest (docs/governor.md)
        checks["held_at_the_governors_top_speed"] = metrics["v_ox_gallop_mps"] < 1.3
    return _result("ride", rec, metrics, checks)


# -- 4. bump ---------------------------------------------------------------------------------
def bump(seed: int = 0, controller: str = "protected") -> ScenarioResult:
    """Straight at 1.5 m/s over the cable ramp (0.04 m x 0.3 m): sway that settles."""
    tw = Twin(rider=True, terrain="cable_ramp", seed=seed, controller=controller)
    rec = Recorder(tw)
    rider = SpeedRider(tw)
    rec.run(1.0, rider)
    rider.v_target = 1.5
    rear_wheel = tw.model.body("rear_wheel").id
    front_wheel = tw.model.body("front_wheel").id
    t_front = t_rear = None
    v_at_ramp = None
    for _ in range(3000):  # up to 30 s
        rec.run(0.01, rider)
        if t_front is None and tw.data.xpos[front_wheel][0] >= CABLE_RAMP_X_M - 0.15:
            t_front, v_at_ramp = tw.data.time, tw.state()["v_ox_mps"]
            rec.mark("front wheel on ramp")
        if t_rear is None and tw.data.xpos[rear_wheel][0] >= CABLE_RAMP_X_M + 0.15:
            t_rear = tw.data.time
            rec.mark("rear wheel off ramp")
            break
    rec.run(5.0, rider)
    t_cruise_end = tw.data.time
    rec.mark("brake")
    rider.v_target = 0.0
    rider.brake = -0.6
    rec.run(6.0, rider)
    s = rec.series()
    crossed = t_front is not None and t_rear is not None
    w = window(s, t_front, t_rear + 3.0) if crossed else np.zeros_like(s["t"], dtype=bool)
    before = window(s, t_front - 2.0, t_front) if crossed else w
    metrics = {
        "v_ox_at_ramp_mps": v_at_ramp,
        "t_front_on_ramp_s": t_front,
        "t_rear_off_ramp_s": t_rear,
        "peak_abs_roll_crossing_rad": float(np.max(np.abs(s["roll"][w]))) if crossed else None,
        "peak_abs_roll_before_rad": float(np.max(np.abs(s["roll"][before]))) if crossed else None,
        "settle_s_after_rear_to_0.01": settle_time(s["t"], s["roll"], t_rear, 0.01, t_cruise_end) if crossed else None,
        "settle_s_after_rear_to_0.002": settle_time(s["t"], s["roll"], t_rear, 0.002, t_cruise_end) if crossed else None,
        "outrigger_events": _outrigger_events(tw),
    }
    checks = {
        "crossed_the_ramp": crossed,
        # 1.5 m/s asked: the paper's controller rides it; the protected one its top speed with a rider.
        "at_about_1.5mps" if controller == "paper" else "at_the_governors_top_speed":
            crossed and (abs(v_at_ramp - 1.5) < 0.2 if controller == "paper" else 0.8 < v_at_ramp < 1.3),
        "no_outrigger_contact": metrics["outrigger_events"] == 0,
        "sway_settles_within_3s": crossed and metrics["settle_s_after_rear_to_0.01"] <= 3.0,
    }
    return _result("bump", rec, metrics, checks)


# -- 5. onset --------------------------------------------------------------------------------
def _onset_run(vef: bool, seed: int, push: bool = False, controller: str = "protected") -> tuple[Twin, Recorder, float]:
    tw = Twin(rider=True, vef=vef, seed=seed, controller=controller)
    rec = Recorder(tw)
    rider = SpeedRider(tw, gain_per_mps=3.0)
    rec.run(1.0, rider)
    t0 = tw.data.time
    rec.mark("full throttle")
    rider.v_target = 1.4
    if push:
        rec.run(1.5, rider)
        rec.mark("push +y")
        tw.push((0.0, PUSH_N, 0.0), PUSH_S)
        rec.run(6.5, rider)
    else:
        rec.run(8.0, rider)
    return tw, rec, t0


def onset(seed: int = 0, controller: str = "protected") -> ScenarioResult:
    """Locomotion onset with limbs and neck moving, with and without the VEF loop."""
    out = {}
    recs = {}
    for vef in (True, False):
        tw, rec, t0 = _onset_run(vef, seed, controller=controller)
        s = rec.series()
        w = window(s, t0, t0 + 5.0)
        loco = s["mode"] == "locomotion"
        t_loco = float(s["t"][np.argmax(loco)]) if np.any(loco) else None
        lw = window(s, t_loco, t_loco + 3.0) if t_loco is not None else w
        out["vef" if vef else "no_vef"] = {
            "peak_abs_roll_onset_rad": float(np.max(np.abs(s["roll"][w]))),
            "peak_abs_roll_first_3s_of_locomotion_rad": float(np.max(np.abs(s["roll"][lw]))),
            "rms_delta_r_first_3s_of_locomotion_rad": float(np.sqrt(np.mean(s["delta_r"][lw] ** 2))),
            "outrigger_events": _outrigger_events(tw),
            "reached_locomotion": t_loco is not None,
        }
        recs["vef" if vef else "no_vef"] = rec
    # The same onset with a 30 N s push 1.5 s in, in the first second of locomotion.
    for vef in (True, False):
        tw, rec, t0 = _onset_run(vef, seed, push=True, controller=controller)
        s = rec.series()
        w = window(s, t0, t0 + 5.0)
        out[("vef" if vef else "no_vef") + "_pushed"] = {
            "peak_abs_roll_onset_rad": float(np.max(np.abs(s["roll"][w]))),
            "peak_abs_delta_r_onset_rad": float(np.max(np.abs(s["delta_r"][w & (s["mode"] == "locomotion")]))),
            "outrigger_events": _outrigger_events(tw),
        }
    a, b = out["vef"], out["no_vef"]
    metrics = dict(out)
    metrics["vef_reduces_peak_roll"] = a["peak_abs_roll_onset_rad"] < b["peak_abs_roll_onset_rad"]
    metrics["peak_roll_ratio_vef_over_no_vef"] = a["peak_abs_roll_onset_rad"] / max(b["peak_abs_roll_onset_rad"], 1e-9)
    checks = {
        "both_runs_reach_locomotion": a["reached_locomotion"] and b["reached_locomotion"],
        "vef_run_has_no_outrigger_contact": a["outrigger_events"] == 0,
    }
    res = _result("onset", recs["vef"], metrics, checks)
    res.extra["no_vef_series"] = recs["no_vef"].series()
    return res


# -- 6. riderless ----------------------------------------------------------------------------
def riderless(seed: int = 0, controller: str = "protected") -> ScenarioResult:
    """No rider: the wireless controller moves P1yd by +-0.05 m, then drives at 1.0 m/s."""
    tw = Twin(rider=False, seed=seed, controller=controller)
    rec = Recorder(tw)
    tw.set_remote(enabled=True)
    rec.run(2.0)
    plan = ((0.05, 1.5), (-0.05, 3.0), (0.05, 1.5), (0.0, 2.0))
    phase_windows = []
    for p1yd, dur in plan:
        rec.mark(f"P1yd {p1yd:+.2f} m")
        tw.set_remote(p1yd_m=p1yd, enabled=True)
        t0 = tw.data.time
        rec.run(dur)
        phase_windows.append((p1yd, t0 + 0.6 * dur, t0 + dur))
    rec.mark("drive 1.0 m/s")
    throttle = 1.0 / tw.control_config.drive.remote_speed_max_mps
    tw.set_remote(throttle=throttle, enabled=True)
    rec.run(10.0)
    drive_window = (tw.data.time - 3.0, tw.data.time)
    tw.set_remote(throttle=0.0, enabled=True)
    rec.run(8.0)
    s = rec.series()
    followed = []
    for p1yd, a, b in phase_windows:
        if p1yd == 0.0:
            continue
        m = window(s, a, b)
        # The robot's own lean (the truth, P1y = -l_eq sin(phi_b)), not the controller's estimate of it.
        p1y_true = -tw.geometry.l_eq_m * np.sin(s["roll"][m])
        followed.append({"p1yd_m": p1yd, "p1y_mean_m": float(np.mean(p1y_true)), "p1y_est_mean_m": float(np.mean(s["p1y"][m]))})
    dw = window(s, *drive_window)
    metrics = {
        "p1y_tracking": followed,
        "v_ox_drive_mps": float(np.mean(s["v_ox"][dw])),
        "gait_drive": str(s["gait"][dw][-1]),
        "max_abs_roll_rad": float(np.max(np.abs(s["roll"]))),
        "outrigger_events": _outrigger_events(tw),
        "final_mode": str(s["mode"][-1]),
    }
    checks = {
        "balance_held": metrics["outrigger_events"] == 0,
        "follows_p1yd": all(abs(f["p1y_mean_m"] - f["p1yd_m"]) < 0.3 * abs(f["p1yd_m"]) for f in followed),
        "drives_at_1mps": abs(metrics["v_ox_drive_mps"] - 1.0) < 0.15,
        "returns_to_standstill": metrics["final_mode"] == "standstill",
    }
    return _result("riderless", rec, metrics, checks)


def _inclined():
    from twin.scenarios import cant  # noqa: F401  (cant.py imports this module)

    return cant


SCENARIOS = {
    "standstill": standstill,
    "lean": lean,
    "ride": ride,
    "bump": bump,
    "onset": onset,
    "riderless": riderless,
    "cant": lambda seed=0, controller="protected": _inclined().cant(seed, controller),
    "slope": lambda seed=0, controller="protected": _inclined().slope(seed, controller),
    "turns": lambda seed=0, controller="protected": _turns().turns(seed, controller),
}


def _turns():
    from twin.scenarios import turns  # noqa: F401  (turns.py imports this module)

    return turns


def run_scenario(name: str, seed: int = 0, controller: str = "protected") -> ScenarioResult:
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; choose from {sorted(SCENARIOS)}")
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; choose from {list(CONTROLLERS)}")
    return SCENARIOS[name](seed=seed, controller=controller)
