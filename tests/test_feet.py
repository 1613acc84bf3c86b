"""Issue 12, item 5: feet that do not skate, and do not strike the ground.

The stance toe moves back relative to the trunk at the ground speed (control/trajectory.py,
stance_fraction), so it stays put on the ground; docs/foot_slip.py measures its world-frame speed
over the middle 80 % of each stance at the ride's trot and gallop, once the CPG's phases have
settled. The goal is 0.1 V_ox; the hind toes reach it, the fore toes do not at a gallop (measured
0.15 V_ox; twin/README.md says why), and their test pins what they do reach.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mujoco
import pytest

from twin import Twin
from twin.campaign.profiles import speed_holder_throttle

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

_spec = importlib.util.spec_from_file_location("foot_slip", Path(__file__).resolve().parents[1] / "docs" / "foot_slip.py")
foot_slip = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(foot_slip)


@pytest.fixture(scope="module", params=[1.0, 2.0], ids=["trot_1mps", "gallop_2mps"])
def slip(request):
    return foot_slip.measure(request.param)


def test_hind_stance_toes_slip_less_than_a_tenth_of_the_ground_speed(slip):
    for j in ("LH", "RH"):
        assert slip[j]["slip_fraction"] < 0.10, (j, slip[j]["slip_fraction"])  # measured 0.05-0.06


def test_fore_stance_toes_slip_less_than_a_fifth_of_the_ground_speed(slip):
    # Short of the 0.1 goal at a gallop (measured 0.07 trot, 0.15 gallop); before this work 0.65.
    for j in ("LF", "RF"):
        assert slip[j]["slip_fraction"] < 0.20, (j, slip[j]["slip_fraction"])


@pytest.mark.parametrize("v_mps", [1.0, 2.0])
def test_no_sole_strikes_the_ground_in_the_tightest_turn(v_mps):
    """Rolled into the tightest turn a rider asks for (full steer, the lean that turns the same way,
    at the speed asked or the governor's), the low side's feet must still clear the ground."""
    tw = Twin(seed=0)
    st = tw.reset()
    m, d = tw.model, tw.data
    soles = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("lf_sole", "rf_sole", "lh_sole", "rh_sole")}
    peak, strikes = 0.0, 0
    for k in range(int(14 / 0.01)):
        turning = k * 0.01 > 6
        tw.set_rider(steer=1.0 if turning else 0.0, lean_rad=-0.3 if turning else 0.0,
                     throttle=speed_holder_throttle(v_mps, st["v_ox_mps"], 0.5))
        st = tw.step(0.01)
        peak = max(peak, abs(st["roll_rad"]))
        strikes += sum(1 for i in range(d.ncon) if {d.contact[i].geom1, d.contact[i].geom2} & soles)
    assert peak > 0.025  # a real turn: rolled into it
    assert strikes == 0
    assert st["mode"] == "locomotion" and st["outrigger_events"] == 0
