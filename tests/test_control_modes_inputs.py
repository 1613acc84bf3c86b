"""The mode state machine, the rider / remote inputs, and the purity of control/."""

from __future__ import annotations

import ast
import math
import subprocess
import sys
from pathlib import Path

import pytest

from control import inputs
from control.config import DriveConfig, ModeConfig
from control.mode import DIRECTIONS, FEET, LEAN, LOCOMOTION, ModeMachine, NO_WAIT, SPIN, STANDSTILL, START, STOP, SUPPORT, TRANSITION

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

CONTROL_DIR = Path(__file__).resolve().parents[1] / "control"
HALF_PI = math.pi / 2


def test_standstill_to_locomotion_goes_through_the_transition():
    m = ModeMachine(ModeConfig())
    assert m.update(False, 0.0, HALF_PI) == STANDSTILL
    assert m.update(True, 0.0, HALF_PI) == TRANSITION and m.direction == START
    assert m.update(True, 0.1, 0.3) == TRANSITION  # too slow yet
    assert m.update(True, 0.4, 0.3) == LOCOMOTION


def test_the_locomotion_law_is_refused_at_standstill():
    m = ModeMachine(ModeConfig())
    for _ in range(100):
        assert m.update(True, 0.0, HALF_PI) != LOCOMOTION
    assert not m.locomotion_law_allowed(0.0, 0.0)
    assert not m.locomotion_law_allowed(1.0, HALF_PI)  # rear wheel sideways
    assert m.locomotion_law_allowed(1.0, 0.1)


def test_locomotion_back_to_standstill_when_stopped_without_drive():
    m = ModeMachine(ModeConfig())
    m.update(True, 0.0, HALF_PI)
    m.update(True, 0.5, 0.2)
    assert m.mode == LOCOMOTION
    assert m.update(False, 1.0, 0.0) == LOCOMOTION  # coasting fast: stay
    assert m.update(False, 0.1, -0.05) == TRANSITION and m.direction == STOP
    assert m.update(False, 0.0, -1.0) == TRANSITION
    assert m.update(False, 0.0, -HALF_PI + 0.01) == STANDSTILL


def test_standstill_side_is_where_the_wheel_arrives():
    m = ModeMachine(ModeConfig())
    m.update(True, 0.0, HALF_PI)
    m.update(True, 0.5, 0.2)
    m.update(False, 0.1, 0.0)
    assert m.mode == TRANSITION and m.direction == STOP
    assert m.standstill_goal(-0.3) == -HALF_PI and m.standstill_goal(0.3) == HALF_PI
    m.update(False, 0.0, -HALF_PI + 0.01)
    assert m.mode == STANDSTILL and m.standstill_sign == -1.0
    assert m.standstill_goal(0.0) == -HALF_PI


def test_vectoring_is_the_standstill_law_sideways_and_the_steering_law_straight():
    from control.transition import vectoring

    mx, my = 120.0, 80.0  # N m per m/s^2 forward and sideways
    # delta_r = pi/2, no forward demand: all of a_y goes to the wheel (Eq. (tau_drive)), no steering.
    tau, rate = vectoring(0.0, 0.7, 0.0, HALF_PI, HALF_PI, 0.0, 0.15, 6.0, mx, my, 0.5)
    assert tau == pytest.approx(my * 0.7) and rate == pytest.approx(0.0, abs=1e-12)
    # delta_r = 0, rolling at 1 m/s: a_y becomes a steering rate a_y / v, a_x the drive.
    tau, rate = vectoring(0.3, 0.7, 1.0, 0.0, 0.0, 0.0, 0.15, 6.0, mx, my, 0.5)
    assert tau == pytest.approx(mx * 0.3) and rate == pytest.approx(0.7)
    # Starting from sideways with a forward demand, the wheel turns toward straight.
    _, rate = vectoring(0.5, 0.0, 0.0, HALF_PI, 0.0, 1.5, 0.15, 6.0, mx, my, 0.5)
    assert rate < 0.0


def test_the_transition_keeps_full_lateral_authority_down_to_s_min():
    from control.transition import vectoring

    # The wheel pushes along its heading: a torque moves the contact sideways by sin(delta_r) of it,
    # so the lateral share is divided by sin(delta_r), and the contact gets the whole a_y.
    for delta_r in (1.2, 0.8, 0.55):
        tau, _ = vectoring(0.0, 0.7, 0.0, delta_r, 0.0, 0.0, 0.15, 6.0, 120.0, 80.0, 0.5)
        assert tau * math.sin(delta_r) == pytest.approx(80.0 * 0.7)
    tau, _ = vectoring(0.0, 0.7, 0.0, 0.2, 0.0, 0.0, 0.15, 6.0, 120.0, 80.0, 0.5)
    assert tau == pytest.approx(math.sin(0.2) / 0.25 * 80.0 * 0.7)  # below s_min: bounded


def test_support_posture_only_from_standstill_and_ignores_motion():
    m = ModeMachine(ModeConfig())
    assert m.update(True, 0.0, HALF_PI, support_requested=True) == SUPPORT  # mounting beats throttle
    m = ModeMachine(ModeConfig())
    m.update(True, 0.0, HALF_PI)
    assert m.update(True, 0.2, 1.0, support_requested=True) == TRANSITION  # not while moving
    m = ModeMachine(ModeConfig())
    assert m.update(False, 0.0, HALF_PI, support_requested=True) == SUPPORT
    assert m.update(True, 0.0, HALF_PI, support_requested=True) == SUPPORT
    assert m.update(False, 0.0, HALF_PI, support_requested=False) == STANDSTILL


def test_rider_inputs_map_to_steering_drive_and_brake():
    c = DriveConfig()
    assert inputs.front_steer_from_grip(1.0, c) == pytest.approx(c.front_steer_gain_rad)
    assert inputs.front_steer_from_grip(50.0, c) == pytest.approx(c.front_steer_max_rad)
    assert inputs.front_steer_from_grip(-5.0, c) == pytest.approx(-c.front_steer_max_rad)
    assert inputs.rider_drive_torque(0.5, 1.0, c) == pytest.approx(0.5 * c.tau_rider_max_nm)
    assert inputs.rider_drive_torque(-1.0, 2.0, c) == pytest.approx(-c.tau_brake_max_nm * math.tanh(20.0))
    assert inputs.rider_drive_torque(-1.0, 0.0, c) == 0.0  # a held brake never drives backward
    assert inputs.rider_drive_torque(0.0, 1.5, c) == pytest.approx(-c.coast_drag_nm_per_mps * 1.5)  # coasting drag
    assert inputs.speed_limited(100.0, 2.5, 2.2, c) < 0.0
    assert inputs.speed_limited(1e6, 1.0, 2.2, c) == c.tau_drive_max_nm


def test_p1yd_is_zero_with_a_rider_and_the_remotes_without():
    c = DriveConfig()
    assert inputs.desired_p1y(True, True, 0.05, c) == 0.0
    assert inputs.desired_p1y(False, True, 0.05, c) == 0.05
    assert inputs.desired_p1y(False, False, 0.05, c) == 0.0


def test_control_imports_no_simulator_or_network_module():
    forbidden = {"mujoco", "zenoh", "fastapi", "uvicorn", "viser", "httpx", "socket", "twin", "server", "web_panels"}
    for path in CONTROL_DIR.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for n in names:
                assert n.split(".")[0] not in forbidden, f"{path.name} imports {n}"
    code = "import sys, control.controller; print(sorted(m for m in ('mujoco','zenoh','fastapi','viser') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def test_every_equation_function_cites_the_paper():
    labels = ["theta_CPG", "theta_d", "l_gnd_LF", "state_eq", "u_DCM", "tau_drive", "state_eq_run", "V_ry", "V_by", "u_run", "K_P", "V_by_DOB"]
    text = "\n".join(p.read_text() for p in CONTROL_DIR.glob("*.py"))
    for label in labels:
        assert f"Eq. ({label})" in text or f"Eqs. ({label})" in text, label
    readme = (CONTROL_DIR / "README.md").read_text()
    for label in labels:
        assert label in readme, label


def test_no_start_while_the_feet_are_still_down_after_the_support_posture():
    m = ModeMachine(ModeConfig())
    assert m.update(True, 0.0, HALF_PI, feet_down=True) == STANDSTILL
    assert m.update(True, 0.0, HALF_PI, feet_down=False) == TRANSITION


def _in_locomotion() -> ModeMachine:
    m = ModeMachine(ModeConfig())
    m.update(True, 0.0, HALF_PI)
    m.update(True, 0.5, 0.2)
    assert m.mode == LOCOMOTION
    return m


def test_going_again_during_a_stop_waits_for_an_upright_still_robot_as_a_start_from_standstill():
    m = _in_locomotion()
    m.update(False, 0.1, 0.3)
    assert m.mode == TRANSITION and m.direction == STOP
    assert m.update(True, 0.05, 0.8, upright=False) == TRANSITION and m.direction == STOP and m.start_wait == LEAN
    assert m.update(True, 0.0, 1.0, still=False) == TRANSITION and m.direction == STOP and m.start_wait == SPIN
    # The stop ends in standstill while its start waits, and the start goes from there once upright.
    assert m.update(True, 0.0, HALF_PI - 0.01, upright=False) == STANDSTILL
    assert m.update(True, 0.0, HALF_PI, upright=False) == STANDSTILL and m.start_wait == LEAN
    assert m.update(True, 0.0, HALF_PI) == TRANSITION and m.direction == START and m.start_wait == NO_WAIT


def test_going_again_during_a_stop_upright_and_still_starts_at_once():
    m = _in_locomotion()
    m.update(False, 0.1, 0.3)
    assert m.update(True, 0.05, 0.8) == TRANSITION and m.direction == START


@pytest.mark.parametrize("upright,still,direction", [(True, True, START), (False, True, STOP), (True, False, STOP)])
def test_a_stall_in_locomotion_is_a_start_only_upright_and_still(upright, still, direction):
    m = _in_locomotion()
    assert m.update(True, 0.05, 0.85, upright=upright, still=still) == TRANSITION and m.direction == direction
