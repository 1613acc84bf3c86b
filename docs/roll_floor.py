"""The roll a disturbance must cost with rear steering, and what Eq. (K_P)'s gains cost (docs/ROBUSTNESS.md).

    .venv/bin/python docs/roll_floor.py

Eq. (state_eq_run) with a disturbance d on V_by_dot: from the rear steer to P1y the plant has a
right-half-plane zero at z = V_ox / L_f, so any stabilising rear-steer law has
peak |P1y/d| >= 1 / (omega^2 - z^2). Printed beside the peak of Eq. (u_run) with the default poles.
"""

from __future__ import annotations

import numpy as np

from control.config import ControlConfig
from control.locomotion import running_gains, running_state_matrices
from twin.twin import nominal_geometry


def table(speeds=(0.5, 1.0, 1.5, 2.0, 2.2)) -> list[tuple[float, float, float, float]]:
    """(V_ox, z, floor, peak of the paper's loop) per speed, s^2 (m of P1y per m/s^2 of d)."""
    g, b = nominal_geometry(True, 70.0), ControlConfig().balance
    w, l, lf = g.omega_rps, g.l_m, g.l_f_m
    rows = []
    for v in speeds:
        z = v / lf
        a, bu = running_state_matrices(w, v, l, lf)
        k = running_gains(w, v, l, lf, b.lambda1, b.lambda2)
        a_cl = a + bu @ np.array([[k.k_p, k.k_v, k.k_ry]])
        e_d = np.array([[0.0], [1.0], [0.0]])  # d acts on V_by_dot
        peak = max(abs(np.linalg.solve(1j * om * np.eye(3) - a_cl, e_d)[0, 0]) for om in np.logspace(-3, 3, 3000))
        rows.append((v, z, 1.0 / (w**2 - z**2), peak))
    return rows


if __name__ == "__main__":
    print("| V_ox (m/s) | zero z (rad/s) | floor: peak |P1y/d| >= | Eq. (K_P) gains: peak |P1y/d| |")
    for v, z, floor, peak in table():
        print(f"| {v:.1f} | {z:.2f} | {floor:.3f} | {peak:.3f} |")
