"""Issue 15, item 3: a capsize is a `fallen` mode with the drive off until a reset; resting on an
outrigger is not a fall."""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np
import pytest

from control.limbs import JOINTS

from twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

PUSH_N, PUSH_S = 2000.0, 1.0


def push_over(tw: Twin) -> tuple[dict, list]:
    """Stand 1 s, then a 2000 N, 1 s lateral push; step until 1 s after the push ends."""
    tw.step(1.0)
    tw.push(force_n=(0.0, PUSH_N, 0.0), duration_s=PUSH_S)
    states = [tw.step(0.01) for _ in range(int((PUSH_S + 1.0) / 0.01))]
    return states[-1], states


def test_a_2000n_1s_push_capsizes_it_and_within_1s_it_is_fallen_with_the_drive_off():
    tw = Twin(seed=0)
    s, states = push_over(tw)
    assert max(abs(x["roll_rad"]) for x in states) > 0.25  # it really went over
    assert s["mode"] == "fallen" and s["fallen"] is True
    # Within 1 s of the push's end, and within one state period of passing the 0.25 rad threshold.
    first = next(i for i, x in enumerate(states) if x["mode"] == "fallen")
    over = next(i for i, x in enumerate(states) if abs(x["roll_rad"]) >= 0.25)
    assert first <= over + 1
    assert s["tau_drive_nm"] == 0.0 and s["delta_r_cmd_rad"] == 0.0
    types = [e["type"] for e in tw.drain_events()]
    assert "fallen" in types


def test_fallen_stays_fallen_drive_off_steering_neutral_limbs_at_rest():
    tw = Twin(seed=0)
    push_over(tw)
    tw.drain_events()
    rest = dict(zip(JOINTS, tw.controller.limbs.rest_targets()))
    for _ in range(300):  # the rider keeps pulling the throttle and steering: nothing moves
        tw.set_rider(throttle=1.0, steer=1.0)
        s = tw.step(0.01)
        assert s["mode"] == "fallen"
        assert s["tau_drive_nm"] == 0.0
        assert s["delta_r_cmd_rad"] == 0.0 and tw.data.ctrl[tw._act["front_steer"]] == 0.0
    targets = {n: float(tw.data.ctrl[tw._act[n]]) for n in rest}
    assert targets == pytest.approx(rest)
    assert all(e["type"] != "fallen" for e in tw.drain_events())  # one fallen event, not one a tick


def test_after_a_reset_the_fallen_robot_stands_upright_in_standstill():
    tw = Twin(seed=0)
    push_over(tw)
    tw.reset()
    s = tw.step(3.0)
    assert s["mode"] == "standstill" and not s["fallen"]
    assert abs(s["roll_rad"]) < 0.005 and abs(abs(s["delta_r_rad"]) - math.pi / 2) < 0.02


def tilted(roll_rad: float) -> Twin:
    tw = Twin(seed=0)
    tw.reset()
    q = tw.data.qpos[3:7].copy()
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, q, np.array([math.cos(roll_rad / 2), math.sin(roll_rad / 2), 0.0, 0.0]))
    tw.data.qpos[3:7] = out
    tw.data.qpos[2] += 0.02
    mujoco.mj_forward(tw.model, tw.data)
    return tw


@pytest.mark.parametrize("roll_rad", [0.10, -0.10, 0.12])
def test_resting_on_an_outrigger_at_standstill_is_not_a_fall_and_it_stands_back_up(roll_rad):
    tw = tilted(roll_rad)
    modes, rolls = set(), []
    for _ in range(800):
        s = tw.step(0.01)
        modes.add(s["mode"])
        rolls.append(abs(s["roll_rad"]))
    assert "fallen" not in modes
    assert s["outrigger_events"] >= 1  # it did rest on the outrigger
    assert max(rolls[200:]) < 0.05  # off the outrigger (0.088 rad) within 2 s, and stays off
    assert rolls[-1] < 0.003 and s["mode"] == "standstill"  # upright again


def test_a_bad_state_reset_writes_no_mujoco_log_into_the_working_directory(tmp_path):
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        tw = Twin(seed=0)
        tw.data.qvel[0] = float("nan")  # MuJoCo warns and resets; the twin resets to standstill
        s = tw.step(0.05)
    finally:
        os.chdir(cwd)
    assert s["mode"] == "standstill"
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
