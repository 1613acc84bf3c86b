"""The rear-steer roll floor of docs/ROBUSTNESS.md: no stabilising law beats it, and the paper's gains sit above it."""

import runpy
from pathlib import Path

import pytest

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

ROLL_FLOOR = runpy.run_path(str(Path(__file__).resolve().parents[1] / "docs" / "roll_floor.py"))


def test_paper_gains_cost_at_least_the_floor_and_the_gap_grows_with_speed():
    rows = ROLL_FLOOR["table"]()
    for v, _z, floor, peak in rows:
        assert peak >= floor, f"V_ox={v}: a stabilising law below the interpolation bound is impossible"
    ratios = [peak / floor for _v, _z, floor, peak in rows]
    assert ratios == sorted(ratios)
    assert ratios[-1] > 3.0  # at top speed Eq. (K_P)'s gains cost > 3x what the zero forces


def test_floor_at_standstill_is_the_static_lean():
    (_v, z, floor, _peak), = ROLL_FLOOR["table"]((1e-6,))
    g = ROLL_FLOOR["nominal_geometry"](True, 70.0)
    assert z == pytest.approx(0.0, abs=1e-5)
    assert floor == pytest.approx(1.0 / g.omega_rps**2, rel=1e-4)  # P1y = -d/omega^2: the body carries the lean
