"""The Twin Python API: the contract, validation, determinism, sensor-only control."""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest

from twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)

STATE_KEYS = {
    "t", "seq", "mode", "gait", "roll_rad", "yaw_rad", "yaw_rate_rps", "v_ox_mps", "delta_f_rad", "delta_r_rad",
    "omega_r_rps", "tau_drive_nm", "p1y_m", "p1yd_m", "v_by_mps", "v_byd_mps", "v_ry_mps", "theta_cpg_rad", "limbs",
    "neck", "outrigger_contact", "outrigger_events", "rider", "base", "joints",
}


@pytest.fixture(scope="module")
def tw():
    return Twin(rider=True, seed=0)


def test_reset_is_standstill_with_rear_wheel_sideways(tw):
    s = tw.reset()
    assert s["mode"] == "standstill" and s["gait"] == "stop"
    assert abs(s["delta_r_rad"]) == pytest.approx(math.pi / 2, abs=1e-3)
    s = Twin(rider=False).reset(standstill_sign=-1.0)
    assert s["delta_r_rad"] == pytest.approx(-math.pi / 2, abs=1e-3)


def test_state_has_every_documented_field_and_is_json(tw):
    s = tw.reset()
    s = tw.step(0.05)
    assert STATE_KEYS <= set(s)
    assert set(s["limbs"]) == {"LF", "RF", "LH", "RH"}
    assert {"phase_rad", "phase_d_rad", "stance"} <= set(s["limbs"]["LF"])
    assert {"present", "lean_rad"} <= set(s["rider"]) and {"pos_m", "quat_wxyz"} <= set(s["base"])
    assert "rear_steer" in s["joints"] and "lf_shoulder" in s["joints"]
    text = json.dumps(s)
    assert json.loads(text) == s
    assert s["seq"] == 1 and s["t"] == pytest.approx(0.05, abs=1e-9)


BAD_CALLS = [
    ("set_rider", {"lean_rad": float("nan")}),
    ("set_rider", {"lean_rad": 0.5}),
    ("set_rider", {"throttle": 1.5}),
    ("set_rider", {"steer": -2.0}),
    ("set_rider", {"throttle": "fast"}),
    ("set_rider", {"throttle": True}),
    ("set_rider", {"steer": float("inf")}),
    ("set_remote", {"p1yd_m": 0.5}),
    ("set_remote", {"enabled": True}),  # rider present
    ("set_remote", {"enabled": "yes"}),
    ("push", {"force_n": (0, 1e6, 0)}),
    ("push", {"force_n": (0, 1)}),
    ("push", {"force_n": (0, float("nan"), 0)}),
    ("push", {"duration_s": 0.0}),
    ("push", {"duration_s": 10.0}),
    ("push", {"force_n": "left"}),
    ("step", {"duration_s": -1.0}),
    ("step", {"duration_s": float("nan")}),
]


@pytest.mark.parametrize("method,kwargs", BAD_CALLS)
def test_bad_input_raises_value_error_and_changes_nothing(tw, method, kwargs):
    tw.reset()
    tw.set_rider(lean_rad=0.05, throttle=0.0, steer=0.1)
    before_rider, before_remote = tw.rider_input, tw.remote
    before_push = (tw.backend._push_force.copy(), tw.backend._push_until_s)
    t_before = tw.data.time
    with pytest.raises(ValueError):
        getattr(tw, method)(**kwargs)
    assert tw.rider_input == before_rider and tw.remote == before_remote
    assert np.array_equal(tw.backend._push_force, before_push[0]) and tw.backend._push_until_s == before_push[1]
    assert tw.data.time == t_before
    s = tw.step(0.02)  # and it still runs
    assert np.isfinite(s["roll_rad"])


def test_riderless_twin_refuses_rider_inputs():
    t = Twin(rider=False)
    with pytest.raises(ValueError, match="no rider"):
        t.set_rider(throttle=0.5)
    t.set_remote(p1yd_m=0.02, throttle=0.0, enabled=True)
    assert t.state()["rider"]["present"] is False


def test_same_seed_same_trajectory_and_other_seed_differs():
    def run(seed):
        t = Twin(seed=seed)
        t.set_rider(throttle=0.4)
        t.step(1.5)
        t.push((0.0, 200.0, 0.0), 0.1)
        return t.step(1.0)

    a, b, c = run(3), run(3), run(4)
    assert a["base"] == b["base"] and a["joints"] == b["joints"]
    assert a["base"]["pos_m"] != c["base"]["pos_m"]


def test_push_moves_the_body_sideways(tw):
    tw.reset()
    tw.step(0.5)
    tw.push((0.0, 400.0, 0.0), 0.1)
    s = tw.step(0.15)
    assert s["roll_rad"] < -1e-4  # pushed toward +y at the CoM height: the top goes to +y, roll < 0


def test_throttle_makes_it_ride_and_gait_follow():
    t = Twin()
    t.set_rider(throttle=0.6)
    s = t.step(4.0)
    assert s["mode"] == "locomotion" and s["v_ox_mps"] > 1.0
    assert s["gait"] in ("trot", "gallop")
    assert abs(s["delta_r_rad"]) < 0.3


def test_the_controller_reads_sensors_not_simulator_state():
    """control.Controller.step gets a Sensors object from twin/sensors.py; nothing else of MuJoCo."""
    twin_py = (Path(__file__).resolve().parents[1] / "twin" / "twin.py").read_text()
    tree = ast.parse(twin_py)
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "attr", "") == "step"
             and getattr(getattr(n.func, "value", None), "attr", "") == "controller"]
    assert calls, "the twin must call controller.step"
    for call in calls:
        first = call.args[0]
        direct = isinstance(first, ast.Call) and getattr(first.func, "attr", "") == "measure"
        assert direct or (isinstance(first, ast.Name) and first.id == "s"), ast.dump(first)
    assigned = [n for n in ast.walk(tree) if isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "s" for t in n.targets)]
    assert all(getattr(a.value.func, "attr", "") == "measure" for a in assigned)
    sensors_py = (Path(__file__).resolve().parents[1] / "twin" / "sensors.py").read_text()
    assert "qpos" not in sensors_py and "qvel" not in sensors_py and "xpos" not in sensors_py


def test_sensor_noise_bias_and_latency_are_applied():
    from twin.sensors import SensorConfig

    from control.config import ControlConfig

    # The IMU's own attitude output carries the bias (the estimator, the default, does not read it).
    biased = Twin(sensors=SensorConfig(imu_roll_bias_rad=0.01, imu_roll_noise_rad=0.0, latency_steps=3),
                  control=ControlConfig(attitude_source="imu"))
    biased.step(0.01)
    # The controller sees the biased roll: P1y = -l_eq sin(roll + bias) at roll ~ 0.
    p1y = biased.controller.telemetry()["p1y_m"]
    assert p1y == pytest.approx(-biased.table1.l_eq_m * math.sin(0.01), rel=0.05)
    assert biased.backend.sensors._queue.maxlen == 4


def test_a_non_finite_simulation_state_resets_to_standstill_with_an_event():
    t = Twin()
    t.set_rider(throttle=0.5)
    t.step(1.0)
    t.data.qvel[0] = float("nan")  # what a physics blow-up would leave
    s = t.step(0.01)
    assert s["mode"] == "standstill" and s["t"] < 0.1
    assert all(math.isfinite(x) for x in s["base"]["pos_m"])
    assert any(e["type"] == "nonfinite_reset" for e in t.drain_events())


def test_support_posture_puts_the_feet_down_ignores_throttle_and_releases_into_a_clean_start():
    t = Twin()
    t.step(1.0)
    t.set_support(True)
    t.set_rider(throttle=0.5)  # mounting: the grip is pulled by accident
    s = t.step(2.0)
    m, d = t.model, t.data
    soles = {m.geom(n).id for n in ("lf_sole", "rf_sole", "lh_sole", "rh_sole")}
    touching = {int(g) for pair in d.contact.geom[: d.ncon] for g in pair} & soles
    assert s["mode"] == "support" and touching == soles
    assert abs(s["v_ox_mps"]) < 0.05 and abs(s["roll_rad"]) < 0.01
    t.set_support(False)
    peak = 0.0
    for _ in range(40):
        s = t.step(0.1)
        peak = max(peak, abs(s["roll_rad"]))
    assert s["mode"] == "locomotion" and s["v_ox_mps"] > 0.3
    assert peak < 0.03 and s["outrigger_events"] == 0


def test_steering_the_grip_bar_left_turns_left():
    t = Twin()
    t.set_rider(throttle=0.5)
    t.step(3.0)
    t.set_rider(throttle=0.3, steer=0.6)
    s = t.step(2.0)
    # The governor gives the grip what its bound leaves at this speed (docs/governor.md): a turn to the left.
    assert s["delta_f_rad"] > 0.0 and s["yaw_rate_rps"] > 0.02
    assert s["outrigger_events"] == 0


def test_a_start_with_the_wheel_creeping_backward_still_gets_going():
    t = Twin()
    t.data.qvel[t.model.joint("rear_wheel").dofadr[0]] = -0.5
    t.set_rider(throttle=0.5)
    s = t.step(3.0)
    assert s["mode"] == "locomotion" and s["v_ox_mps"] > 0.5


@pytest.mark.parametrize("seed", [0, 2])
def test_a_start_survives_a_stuttering_throttle(seed):
    """Drive, brake and let go at random during the start (a flaky link, a nervous rider):
    the balance holds and the robot ends up riding."""
    rng = np.random.default_rng(seed)
    t = Twin(seed=seed)
    elapsed = 0.0
    while elapsed < 10.0:
        duration = float(rng.uniform(0.1, 0.6))
        t.set_rider(throttle=float(rng.choice([0.69, 0.69, 0.69, -0.5, 0.0])))
        t.step(duration)
        elapsed += duration
    t.set_rider(throttle=0.69)
    s = t.step(4.0)
    assert s["outrigger_events"] == 0
    assert s["mode"] == "locomotion" and s["v_ox_mps"] > 0.8  # riding, at the governor's top speed with a rider
