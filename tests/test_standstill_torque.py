"""Issue 12, item 6: which standstill drive-torque law the plant supports.

Eq. (tau_drive) reads m h u = tau_drive; we use tau = m_y,rear R_r (L/L_f) u, about 7x
smaller (control/standstill.py). Both are run against the MuJoCo plant: the robot stands,
is pushed sideways three times, and the support under the CoG (on the line between the two
tyre contacts, L_f/L of the way to the rear) is differentiated twice and regressed on the
controller's own u, outside the pushes. Eq. (state_eq) says that acceleration is u.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from control import standstill
from twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

DT_S = 0.005
PUSH_TICKS = (50, 300, 550)  # 0.1 s, 400 N pushes, alternating sides
N_TICKS = 800


def _contact_y(tw: Twin, geom_id: int) -> float:
    for i in range(tw.data.ncon):
        c = tw.data.contact[i]
        if geom_id in (c.geom1, c.geom2):
            return float(c.pos[1])
    return float("nan")


def realised_over_commanded(law: str) -> tuple[float, dict]:
    """Support acceleration per commanded u (least squares) and the ride's last state."""
    tw = Twin(seed=0)
    g = tw.controller.geometry
    if law == "paper":
        tw.controller.torque_per_accel = standstill.paper_torque_per_accel(g.m_kg, g.h_m)
    rear = mujoco.mj_name2id(tw.model, mujoco.mjtObj.mjOBJ_GEOM, "rear_tyre")
    front = mujoco.mj_name2id(tw.model, mujoco.mjtObj.mjOBJ_GEOM, "front_tyre")
    tw.step(2.0)
    support, u = [], []
    for k in range(N_TICKS):
        if k in PUSH_TICKS:
            tw.push(force_n=(0.0, 400.0 * (-1) ** k, 0.0), duration_s=0.1)
        s = tw.step(DT_S)
        yf, yr = _contact_y(tw, front), _contact_y(tw, rear)
        support.append(yf + (yr - yf) * g.l_f_m / g.l_m)
        u.append(tw.controller.t["u_mps2"])
    y = np.array(support)
    a = (y[2:] - 2 * y[1:-1] + y[:-2]) / DT_S**2
    uu = np.array(u)[1:-1]
    box = np.ones(10) / 10  # 50 ms: the finite difference's noise
    a, uu = np.convolve(a, box, "same"), np.convolve(uu, box, "same")
    keep = np.isfinite(a)
    for k in PUSH_TICKS:  # during a push the support also answers the push, not u
        keep[k - 5 : k + 35] = False
    return float(a[keep] @ uu[keep] / (uu[keep] @ uu[keep])), s


def test_our_torque_law_realises_the_support_acceleration_the_dcm_law_asks_for():
    ratio, s = realised_over_commanded("ours")
    assert 0.85 < ratio < 1.25, ratio  # measured 1.11
    assert s["mode"] == "standstill" and s["outrigger_events"] == 0


def test_the_papers_literal_m_h_u_realises_several_times_the_asked_acceleration():
    ratio, s = realised_over_commanded("paper")
    ours, _ = realised_over_commanded("ours")
    # The torque constants differ 7.4x and the realised accelerations follow them: the
    # literal reading runs the DCM loop at ~8x its designed gain (it still stands).
    assert ratio > 5.0 * ours, (ratio, ours)  # measured 8.3 against 1.1
    assert s["mode"] == "standstill" and s["outrigger_events"] == 0


def test_the_two_torque_constants_differ_by_the_factor_the_readme_states():
    g = Twin(seed=0).controller.geometry
    ours = standstill.lateral_torque_per_accel(g.m_lateral_rear_kg, g.r_r_m, g.l_m, g.l_f_m)
    paper = standstill.paper_torque_per_accel(g.m_kg, g.h_m)
    assert paper / ours == pytest.approx(7.4, abs=0.3)
