"""The two named controllers (control/config.py CONTROLLERS): `protected`, the default, and `paper`.

`paper` runs the paper's laws as published, with only its gaps filled (the mode machine, the
transition, fallen); `protected` adds the governor (control/governor.py). Both run every
scenario; the state and the dashboard say which one runs.
"""

from __future__ import annotations

import pytest

from control.config import CONTROLLERS, ControlConfig
from twin.scenarios import run_scenario
from twin.scenarios.library import SCENARIOS
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def test_protected_is_the_default_and_both_are_named():
    assert CONTROLLERS == ("protected", "paper")
    assert ControlConfig().controller == "protected"
    tw = Twin()
    assert tw.state()["controller"] == "protected" and tw.controller.governor is not None


def test_the_paper_controller_has_no_governor_and_steers_as_published():
    tw = Twin(controller="paper")
    assert tw.state()["controller"] == "paper" and tw.controller.governor is None
    tw.set_rider(throttle=0.6)
    tw.step(5.0)
    tw.set_rider(throttle=0.6, steer=1.0)
    s = tw.step(1.0)
    drive = tw.control_config.drive
    assert s["delta_f_rad"] == pytest.approx(drive.front_steer_gain_rad, abs=0.005)  # the grip's gain, unlimited (grip noise)
    assert s["envelope"]["limiting"] is False


@pytest.mark.parametrize("bad", ["", "Paper", "envelope", None, 3])
def test_an_unknown_controller_is_refused_with_a_clear_error(bad):
    if bad is None:
        return  # None means: the configuration's own (the default)
    with pytest.raises(ValueError, match="controller"):
        Twin(controller=bad)
    with pytest.raises(ValueError, match="controller"):
        run_scenario("standstill", controller=bad)


def test_front_rear_runs_with_the_protected_controller_only():
    with pytest.raises(ValueError, match="front_rear"):
        Twin(controller="paper", control=ControlConfig(locomotion_law="front_rear"))
    assert Twin(control=ControlConfig(locomotion_law="front_rear")).state()["law"] == "front_rear"


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_the_paper_controller_runs_every_scenario(name):
    """It runs them all; its bars are the paper's to meet or miss (docs/ROBUSTNESS.md)."""
    result = run_scenario(name, controller="paper")
    assert result.name == name and result.metrics and result.checks
