"""The closed loop with the front steer put back (control/closed_loop.py, docs/envelope.md), and the governor's model on it."""

from __future__ import annotations

import numpy as np
import pytest

from control.config import ControlConfig
from control.closed_loop import closed_loop, steady_gains, steady_state
from control.governor import running_model
from twin.twin import nominal_geometry

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

G = nominal_geometry(True, 70.0)
B = ControlConfig().balance
SPEEDS = (0.3, 0.5, 1.0, 1.5, 2.0, 2.2)


def loop(v, vef=True, ff=True):
    return closed_loop(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, B.k_dob_per_s, B.k_vef_per_s, vef, ff)


@pytest.mark.parametrize("v", SPEEDS)
@pytest.mark.parametrize("vef,ff", [(True, True), (True, False), (False, False)])
def test_the_closed_loop_with_front_steer_is_stable_at_every_speed(v, vef, ff):
    a, _ = loop(v, vef, ff)
    assert np.linalg.eigvals(a).real.max() < -0.5


@pytest.mark.parametrize("v", SPEEDS)
def test_the_closed_form_steady_state_is_the_linear_loops(v):
    a, b = loop(v, vef=False, ff=False)
    xs = -np.linalg.solve(a, b)
    for j, kw in enumerate(({"delta_f_rad": 1.0}, {"d_mps2": 1.0})):
        ss = steady_state(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, **kw)
        assert ss.p1y_m == pytest.approx(xs[0, j], rel=1e-9, abs=1e-12)
        assert ss.v_ry_mps == pytest.approx(xs[2, j], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("v", SPEEDS)
def test_feeding_delta_f_into_the_observer_stops_the_vef_amplifying_the_steer(v):
    off = steady_gains(*loop(v, vef=False, ff=False), v, G.l_m, G.l_eq_m)["delta_f"]
    ff = steady_gains(*loop(v, vef=True, ff=True), v, G.l_m, G.l_eq_m)["delta_f"]
    literal = steady_gains(*loop(v, vef=True, ff=False), v, G.l_m, G.l_eq_m)["delta_f"]
    assert ff["yaw_rate"] == pytest.approx(off["yaw_rate"], rel=1e-6)
    assert ff["roll"] == pytest.approx(off["roll"], rel=1e-6)
    # The footnote read literally: the VEF multiplies the steer's yaw rate (issue 15's capsizes).
    assert literal["yaw_rate"] > (2.0 if v >= 0.5 else 1.5) * off["yaw_rate"]
    if v >= 2.0:
        assert literal["yaw_rate"] > 3.4 * off["yaw_rate"]



@pytest.mark.parametrize("v", SPEEDS)
def test_the_governors_model_has_the_closed_loops_steady_state(v):
    """control/governor.py's running model (V_byd a reference) against the closed form."""
    a, b, bd, _, _ = running_model(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, 0.03)
    xs = -np.linalg.solve(a, np.column_stack([b, bd]))
    for col, kw in ((0, {"delta_f_rad": 1.0}), (1, {"p1yd_m": 1.0}), (2, {"v_byd_mps": 1.0}), (3, {"d_mps2": 1.0})):
        ss = steady_state(G.omega_rps, v, G.l_m, G.l_f_m, B.lambda1, B.lambda2, **kw)
        assert ss.p1y_m == pytest.approx(xs[0, col], rel=1e-9, abs=1e-12)
        assert ss.v_ry_mps == pytest.approx(xs[2, col], rel=1e-9, abs=1e-12)
    assert np.linalg.eigvals(a).real.max() < -0.5
