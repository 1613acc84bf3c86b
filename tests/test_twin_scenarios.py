"""The six scenarios of the paper's Result section, held to their bars (issue: the closed-loop twin).

Each scenario runs in full (they run 10-20x faster than real time). The bars
live with the scenario (twin/scenarios/library.py) so that the CLI reports
the same checks; here every check must hold and the key figures are
re-asserted explicitly.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from twin.scenarios import run_scenario
from twin.scenarios.cli import main as cli_main
from twin.scenarios.plots import write_plots

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


@pytest.fixture(scope="module")
def results():
    return {}


def _run(results, name):
    if name not in results:
        results[name] = run_scenario(name)
    return results[name]


def test_standstill_holds_three_30ns_pushes_with_rear_wheel_sideways(results):
    r = _run(results, "standstill")
    assert r.passed, r.checks
    assert r.metrics["outrigger_events"] == 0
    assert all(t <= 3.0 for t in r.metrics["recovery_s"])
    assert r.metrics["max_abs_roll_rad"] > 1e-4  # the pushes did move it


def test_lean_moves_the_robot_toward_the_lean_and_keeps_balance(results):
    r = _run(results, "lean")
    assert r.passed, r.checks
    assert r.metrics["lateral_displacement_left_lean_m"] > 0.05


def test_ride_trots_at_the_governors_top_speed_and_at_1_turns_by_counter_lean_and_stops(results):
    """The protected controller holds a rider near 1.2 m/s (docs/governor.md): a trot, no gallop."""
    r = _run(results, "ride")
    assert r.passed, r.checks
    m = r.metrics
    assert m["max_v_ox_mps"] <= 1.3
    assert m["gait_at_2mps"] == "trot" and m["gait_at_1mps"] == "trot"
    assert abs(abs(m["phase_relations_trot_rad"]["RF-LF"]) - math.pi) < 0.15
    assert m["lean_turn_lean_rad"] * m["lean_turn_yaw_rate_rps"] < 0  # lean right, turn left


def test_the_papers_controller_gallops_at_2_in_the_ride(results):
    from twin.scenarios import run_scenario as run

    r = run("ride", controller="paper")
    assert r.passed, r.checks
    m = r.metrics
    assert m["gait_at_2mps"] == "gallop" and m["max_v_ox_mps"] <= 2.2
    assert abs(m["phase_relations_gallop_rad"]["LF-RF"]) < 0.15


def test_bump_crosses_the_cable_ramp_with_a_sway_that_settles(results):
    r = _run(results, "bump")
    assert r.passed, r.checks
    assert r.metrics["peak_abs_roll_crossing_rad"] > r.metrics["peak_abs_roll_before_rad"]  # the ramp is felt


def test_onset_reports_peak_roll_and_contacts_with_and_without_vef(results):
    r = _run(results, "onset")
    assert r.passed, r.checks
    for key in ("vef", "no_vef", "vef_pushed", "no_vef_pushed"):
        assert r.metrics[key]["peak_abs_roll_onset_rad"] > 0
        assert isinstance(r.metrics[key]["outrigger_events"], int)
    assert isinstance(r.metrics["vef_reduces_peak_roll"], bool)


def test_riderless_follows_p1yd_and_drives_at_1mps(results):
    r = _run(results, "riderless")
    assert r.passed, r.checks
    for f in r.metrics["p1y_tracking"]:
        assert f["p1y_mean_m"] * f["p1yd_m"] > 0


def test_plots_are_written_and_not_blank(results, artifacts_dir):
    import matplotlib.image as mpimg
    import numpy as np

    paths = write_plots(_run(results, "ride"), artifacts_dir / "scenarios")
    assert len(paths) == 3
    for p in paths:
        img = mpimg.imread(p)
        assert img.shape[0] > 400 and img.shape[1] > 500
        colours = np.unique((img[..., :3] * 255).astype(int).reshape(-1, 3), axis=0)
        assert len(colours) > 50


def test_cli_prints_one_json_line_of_metrics(tmp_path, capsys):
    rc = cli_main(["standstill", "--out", str(tmp_path)])
    out = capsys.readouterr().out.strip().splitlines()
    assert rc == 0 and len(out) == 1
    line = json.loads(out[0])
    assert line["scenario"] == "standstill" and line["passed"] is True
    assert len(line["plots"]) == 3 and all((tmp_path / p.split("/")[-1]).exists() for p in line["plots"])


@pytest.mark.parametrize("variation", [
    {"rider_mass_kg": 45.0}, {"rider_mass_kg": 110.0}, {"cog_height_offset_m": 0.05}, {"cog_height_offset_m": -0.05},
    {"rider_mass_kg": 110.0, "cog_height_offset_m": 0.05}, {"inertia_scale": 0.8}, {"inertia_scale": 1.2},
], ids=["rider_45kg", "rider_110kg", "cog_up_5cm", "cog_down_5cm", "rider_110kg_cog_up_5cm", "inertia_x0.8", "inertia_x1.2"])
def test_the_ride_passes_its_bars_on_a_plant_the_controller_is_not_told_about(variation):
    from control.config import OUTRIGGER_LIMIT_RAD
    from twin.scenarios.library import ride

    result = ride(0, **variation)  # the controller keeps believing the nominal 70 kg rider and CoG
    assert result.passed, {k: v for k, v in result.checks.items() if not v}
    assert result.metrics["max_abs_roll_rad"] < 0.7 * OUTRIGGER_LIMIT_RAD


def test_inertia_scale_changes_every_central_inertia_and_nothing_else():
    import mujoco

    from twin.model.loader import load_model

    nominal, heavy = load_model(), load_model(inertia_scale=1.2)
    np.testing.assert_allclose(heavy.body_inertia[1:], 1.2 * nominal.body_inertia[1:], rtol=1e-12)
    np.testing.assert_array_equal(heavy.body_mass, nominal.body_mass)
    np.testing.assert_array_equal(heavy.body_ipos, nominal.body_ipos)
    d = mujoco.MjData(heavy)
    mujoco.mj_forward(heavy, d)
    assert np.all(np.isfinite(d.qacc))
    with pytest.raises(ValueError, match="inertia_scale"):
        load_model(inertia_scale=float("nan"))



def test_no_turn_touches_the_outriggers_and_the_table_has_both_bounds(results):
    """`twin-scenario turns`: full steer, and full steer with the lean, at 0.5-2.0 m/s asked. The
    yaw-rate aims of control/README.md are reported there (the protected controller falls short of
    them: docs/governor.md says why); no turn may touch an outrigger."""
    from twin.scenarios.turns import table

    r = _run(results, "turns")
    assert r.checks["no_turn_touches_the_outriggers"], r.metrics
    for row in r.metrics.values():
        assert row["roll_bound_rps"] > 0 and row["wheel_bound_rps"] > 0
    assert table(r).count("\n") == len(r.metrics) + 1
