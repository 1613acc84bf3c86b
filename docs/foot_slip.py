"""docs/foot_slip.png and the figures of twin/README.md "Feet in stance": how fast the stance feet skate.

    .venv/bin/python docs/foot_slip.py

The ride scenario's speeds (trot at 1.0 m/s, gallop at 2.0 m/s), the paper's controller. A toe in
stance should stand still on the ground (the feet hover l_clr = 0.05 m above it, so "on the
ground" is visual): its slip is its world-frame horizontal speed, here as a fraction of V_ox,
averaged over the middle 80 % of each stance (the stance flags of the state).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from control.config import LIMBS, GaitConfig, TrajectoryConfig
from control.trajectory import stance_fraction
from twin.scenarios.library import SpeedRider
from twin.twin import Twin

OUT = Path(__file__).resolve().parent / "foot_slip.png"
TOES = {j: f"{j.lower()}_toe" for j in LIMBS}


def measure(v_target: float, seconds: float = 8.0, settle_s: float = 16.0, seed: int = 0) -> dict:
    tw = Twin(seed=seed)
    rider = SpeedRider(tw)
    rider.v_target = v_target
    st = tw.state()
    m, d = tw.model, tw.data
    sites = {j: m.site(name).id for j, name in TOES.items()}
    vel = np.zeros(6)
    rows = []
    for k in range(int((settle_s + seconds) / 0.01)):
        rider(st)
        st = tw.step(0.01)
        if st["t"] < settle_s:
            continue
        row = {"t": st["t"], "v_ox": st["v_ox_mps"], "gait": st["gait"]}
        for j, sid in sites.items():
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, sid, vel, 0)  # world frame, linear in vel[3:]
            row[j] = (float(np.hypot(vel[3], vel[4])), bool(st["limbs"][j]["stance"]))
        rows.append(row)
    v = np.array([r["v_ox"] for r in rows])
    out = {"v_ox_mps": float(v.mean()), "gait": max(set(r["gait"] for r in rows), key=[r["gait"] for r in rows].count),
           "t": np.array([r["t"] for r in rows]), "rows": rows}
    for j in LIMBS:
        speed = np.array([r[j][0] for r in rows])
        stance = np.array([r[j][1] for r in rows])
        # The middle 80 % of each stance: touch-down and lift-off blend into the swing.
        keep = np.zeros_like(stance)
        edges = np.flatnonzero(np.diff(np.r_[0, stance.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            n = b - a
            keep[a + n // 10: b - n // 10] = True
        out[j] = {"slip_fraction": float(np.mean(speed[keep]) / out["v_ox_mps"]) if keep.any() else float("nan"),
                  "speed": speed, "stance": stance}
    return out


def main() -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = {"trot, 1.0 m/s": measure(1.0), "gallop, 2.0 m/s": measure(2.0)}
    g, tc = GaitConfig(), TrajectoryConfig()
    cycle_m = 2 * np.pi / g.pi_over_w_traj_per_m
    fig, axes = plt.subplots(len(runs), 1, figsize=(10, 6.5), sharex=False)
    for ax, (label, r) in zip(axes, runs.items()):
        t = r["t"] - r["t"][0]
        for i, j in enumerate(LIMBS):
            (line,) = ax.plot(t, r[j]["speed"] / r["v_ox_mps"], lw=0.8, label=f"{j}: stance slip {r[j]['slip_fraction']:.2f} V_ox")
            ax.fill_between(t, i * 0.08 - 0.35, i * 0.08 - 0.29, where=r[j]["stance"], step="mid", alpha=0.8,
                            color=line.get_color())
        ax.axhline(0.1, color="k", ls="--", lw=0.8)
        ax.text(t[-1], 0.12, "goal 0.1 V_ox", ha="right", fontsize=8)
        ax.set_ylabel("toe speed / V_ox")
        ax.set_ylim(-0.4, 2.6)
        ax.set_title(f"{label} (V_ox {r['v_ox_mps']:.2f} m/s, {r['gait']}): toe ground speed; bars = stance (LF, RF, LH, RH)",
                     fontsize=9)
        ax.legend(fontsize=7, loc="upper right", ncol=2)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t, s")
    duty = {f: stance_fraction(w, g.pi_over_w_traj_per_m) for f, w in (("fore", tc.w_traj_fore_m), ("hind", tc.w_traj_hind_m))}
    fig.suptitle(f"Stance toe ground speed. The CPG advances one cycle per {cycle_m:.2f} m (pi/w_traj = 3.5); strokes "
                 f"{tc.w_traj_fore_m} m fore, {tc.w_traj_hind_m} m hind,\nin stances of {duty['fore']:.0%} and "
                 f"{duty['hind']:.0%} of the cycle, which cover as much ground", fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT, dpi=110)
    for label, r in runs.items():
        print(label, {j: round(r[j]["slip_fraction"], 3) for j in LIMBS})
    return OUT


if __name__ == "__main__":
    print(main())
