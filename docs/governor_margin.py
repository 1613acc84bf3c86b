"""The governor's model-mismatch margin, measured once against MuJoCo (docs/governor.md).

For each speed, a rider of the heaviest admitted mass (110 kg; the controller is told 70 kg)
holds the speed with the grip bar and (a) throws full leans as steps, left, flipped right, and
back upright, or (b) steps full steer left, flips it right and lets go. Beside each ride the
governor's own running model (control/governor.py, running_model) is integrated with the same
references the controller applied (delta_f, P1yd, V_byd), the same speed, and the lean's static
disturbance d = D * lean / full lean (D: that rider's full lean, twin/geometry.py), from the
measured state at each segment's start. The margin is the largest |phi_b MuJoCo - phi_b model|.

Run: .venv/bin/python docs/governor_margin.py  (about a minute; prints a table, writes docs/governor_margin.png)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from control.governor import running_model  # noqa: E402
from twin.model.loader import HEAVIEST_RIDER_KG  # noqa: E402
from twin.twin import Twin, nominal_geometry  # noqa: E402

SPEEDS_MPS = (0.4, 0.7, 1.0, 1.3)
SEGMENT_S = 3.0
LEAN_FULL_RAD = 0.3


def ride(v_target: float, kind: str, seed: int = 0) -> dict:
    """One ride: settle at the speed, then three segments of steps; MuJoCo and the model side by side."""
    heavy = HEAVIEST_RIDER_KG
    tw = Twin(seed=seed, rider_mass_kg=heavy)
    g = tw.geometry
    d_full = nominal_geometry(True, heavy).full_lean_d_mps2
    cfg = tw.control_config.governor
    lambdas = (tw.control_config.balance.lambda1, tw.control_config.balance.lambda2)
    dt = 0.01
    state = tw.step(dt)

    def throttle(s):
        return max(-1.0, min(1.0, 0.08 + 1.2 * (v_target - s["v_ox_mps"])))

    for _ in range(int(10.0 / dt)):  # settle at the speed
        tw.set_rider(throttle=throttle(state))
        state = tw.step(dt)
    steps = ((LEAN_FULL_RAD, 0.0), (-LEAN_FULL_RAD, 0.0), (0.0, 0.0)) if kind == "lean" else ((0.0, 1.0), (0.0, -1.0), (0.0, 0.0))
    t, mj, model, dr_mj, dr_model = [], [], [], [], []
    for lean, steer in steps:
        x = np.array([state["p1y_m"], state["v_by_mps"], state["v_ry_mps"], state["delta_f_rad"]])
        for _ in range(int(SEGMENT_S / dt)):
            tw.set_rider(lean_rad=lean, throttle=throttle(state), steer=steer)
            state = tw.step(dt)
            v = max(state["v_ox_mps"], cfg.v_min_mps)
            a, b, bd, _, _ = running_model(g.omega_rps, v, g.l_m, g.l_f_m, *lambdas, cfg.steer_servo_s)
            refs = np.array([state["delta_f_rad"], state["p1yd_m"], state["v_byd_mps"]])
            d = d_full * state["rider"]["lean_rad"] / LEAN_FULL_RAD
            for _ in range(10):  # 1 ms sub-steps (the servo's 0.03 s time constant)
                x = x + 0.001 * (a @ x + b @ refs + bd * d)
            t.append(state["t"])
            mj.append(state["roll_rad"])
            model.append(-x[0] / g.l_eq_m)
            dr_mj.append(state["delta_r_rad"])
            dr_model.append(float(np.arctan(x[2] / v)))
    return {"t": np.array(t), "mujoco": np.array(mj), "model": np.array(model), "contacts": state["outrigger_events"],
            "dr_mujoco": np.array(dr_mj), "dr_model": np.array(dr_model)}


def main() -> None:
    rows, runs = [], {}
    for kind in ("lean", "steer"):
        for v in SPEEDS_MPS:
            r = ride(v, kind)
            runs[(kind, v)] = r
            err = np.abs(r["mujoco"] - r["model"])
            dr_err = np.abs(r["dr_mujoco"] - r["dr_model"])
            rows.append((kind, v, float(np.max(np.abs(r["mujoco"]))), float(np.max(np.abs(r["model"]))), float(err.max()),
                         float(np.max(np.abs(r["dr_mujoco"]))), float(np.max(np.abs(r["dr_model"]))), float(dr_err.max()), r["contacts"]))
    print("| steps | speed m/s | peak phi_b MuJoCo | model | max error | peak delta_r MuJoCo | model | max error | contacts |")
    print("|---|---|---|---|---|---|---|---|---|")
    for kind, v, pm, pmod, e, dm, dmod, de, c in rows:
        print(f"| {kind} | {v:.1f} | {pm:.3f} | {pmod:.3f} | {e:.3f} | {dm:.2f} | {dmod:.2f} | {de:.2f} | {c} |")
    print(f"roll margin (largest): {max(r[4] for r in rows):.3f} rad; rear steer margin: {max(r[7] for r in rows):.2f} rad")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, axes = plt.subplots(2, len(SPEEDS_MPS), figsize=(12, 5.5), sharey=True)
    for row, kind in enumerate(("lean", "steer")):
        for col, v in enumerate(SPEEDS_MPS):
            r, ax = runs[(kind, v)], axes[row][col]
            ax.plot(r["t"] - r["t"][0], r["mujoco"], label="MuJoCo", lw=1.2)
            ax.plot(r["t"] - r["t"][0], r["model"], label="governor's model", lw=1.2, ls="--")
            ax.set_title(f"full {kind} steps at {v} m/s (110 kg rider)", fontsize=9)
            ax.axhline(0.088, color="r", lw=0.6)
            ax.axhline(-0.088, color="r", lw=0.6)
            ax.set_xlabel("s")
            if col == 0:
                ax.set_ylabel("phi_b, rad")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(Path(__file__).with_name("governor_margin.png"), dpi=90)


if __name__ == "__main__":
    main()
