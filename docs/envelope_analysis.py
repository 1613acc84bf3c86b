"""docs/envelope_gains.png: the closed loop with the front steer put back (control/closed_loop.py).

    .venv/bin/python docs/envelope_analysis.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from control.config import ControlConfig  # noqa: E402
from control.closed_loop import closed_loop, steady_gains, steady_state  # noqa: E402
from twin.twin import nominal_geometry  # noqa: E402

OUT = Path(__file__).resolve().parent / "envelope_gains.png"


def main() -> Path:
    g, c = nominal_geometry(True, 70.0), ControlConfig()
    b = c.balance
    budget = c.governor.roll_limit_fraction * g.outrigger_rad
    speeds = np.linspace(0.2, 2.2, 81)
    cases = {"VEF, δ_f left to the observer (paper's footnote, literal)": (True, False),
             "VEF, δ_f fed into the observer's model (ours)": (True, True),
             "VEF off": (False, False)}
    fig, ax = plt.subplots(2, 2, figsize=(12, 8.5), constrained_layout=True)
    for label, (vef, ff) in cases.items():
        yaw, roll, eig, droll = [], [], [], []
        for v in speeds:
            a, bb = closed_loop(g.omega_rps, v, g.l_m, g.l_f_m, b.lambda1, b.lambda2, b.k_dob_per_s, b.k_vef_per_s, vef, ff)
            s = steady_gains(a, bb, v, g.l_m, g.l_eq_m)["delta_f"]
            yaw.append(s["yaw_rate"])
            roll.append(abs(s["roll"]))
            eig.append(np.linalg.eigvals(a).real.max())
            droll.append(abs(steady_gains(a, bb, v, g.l_m, g.l_eq_m)["d"]["roll"]))
        style = "--" if label.startswith("VEF off") else "-"
        ax[0, 0].plot(speeds, yaw, style, label=label)
        ax[0, 1].plot(speeds, roll, style, label=label)
        if ff or not vef:
            ax[1, 1].plot(speeds, droll, style, label=("VEF on" if vef else "VEF off") + f" (slowest pole {max(eig):.2f}/s)")
    kin = speeds / g.l_m  # the front wheel's own kinematics, V tan(delta_f)/L
    ax[0, 0].plot(speeds, kin, ":", color="k", label="front wheel kinematics V/L")
    ax[0, 0].set_ylabel("steady yaw rate per rad of δ_f, 1/s")
    ax[0, 1].set_ylabel("steady |φ_b| per rad of δ_f")
    for a_ in ax[0]:
        a_.set_yscale("log")
        a_.set_xlabel("V_ox, m/s")
        a_.grid(True, which="both", alpha=0.3)
        a_.legend(fontsize=8)
    ax[0, 0].set_title("Front steer → yaw rate (closed loop)")
    ax[0, 1].set_title("Front steer → roll")
    # The delta_f whose steady roll alone reaches the governor's roll bound, and the turn it makes.
    allow, a_lat, steer_limit = [], [], c.drive.front_steer_max_rad
    for v in speeds:
        h = abs(steady_state(g.omega_rps, v, g.l_m, g.l_f_m, b.lambda1, b.lambda2, delta_f_rad=1.0).p1y_m)
        df = min(steer_limit, g.l_eq_m * np.sin(budget) / h)
        allow.append(df)
        ss = steady_state(g.omega_rps, v, g.l_m, g.l_f_m, b.lambda1, b.lambda2, delta_f_rad=df)
        a_lat.append(abs(v * ss.yaw_rate_rps))
    ax[1, 0].plot(speeds, allow, label="δ_f allowed (full steer), rad")
    ax[1, 0].plot(speeds, a_lat, label="lateral acceleration at full steer, m/s²")
    ax[1, 0].axhline(9.81 * np.tan(budget), color="r", linestyle=":", label=f"g tan({budget:.3f} rad) roll bound")
    ax[1, 0].axhline(9.81 * np.tan(g.outrigger_rad), color="k", linestyle="--", label="g tan(0.088 rad) outriggers")
    ax[1, 0].set_xlabel("V_ox, m/s")
    ax[1, 0].set_title("Steady state: the steer whose roll alone reaches the roll bound")
    ax[1, 0].legend(fontsize=8)
    ax[1, 0].grid(True, alpha=0.3)
    ax[1, 1].set_xlabel("V_ox, m/s")
    ax[1, 1].set_ylabel("steady |φ_b| per m/s² of d")
    ax[1, 1].set_yscale("log")
    ax[1, 1].set_title("Held disturbance d (lean, slope) → roll: why the VEF saturates")
    ax[1, 1].grid(True, alpha=0.3)
    ax[1, 1].legend(fontsize=8)
    fig.savefig(OUT, dpi=90)
    plt.close(fig)
    return OUT


if __name__ == "__main__":
    print(main())
