"""Motor limits in the plant (twin/actuators.py, issue 12 item 3)."""

from __future__ import annotations

import math

import pytest

from control.controller import Commands
from twin.actuators import ActuatorLimits, LimitedActuators
from twin.twin import Twin

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def test_the_steering_motors_move_no_faster_than_their_speed_limit():
    lim = LimitedActuators(ActuatorLimits(rear_steer_speed_max_rps=8.0, front_steer_speed_max_rps=4.0))
    lim.steer(0.0, 0.0, 0.002)
    front, rear = lim.steer(0.3, 1.5, 0.002)
    assert front == pytest.approx(0.008) and rear == pytest.approx(0.016)
    for _ in range(1000):
        front, rear = lim.steer(0.3, 1.5, 0.002)
    assert (front, rear) == (0.3, 1.5)  # it gets there


def test_the_drive_gives_constant_torque_to_its_base_speed_then_constant_power():
    c = ActuatorLimits(drive_torque_max_nm=200.0, drive_power_max_w=2000.0)
    assert c.drive_torque_limit_nm(0.0) == 200.0 and c.drive_torque_limit_nm(10.0) == pytest.approx(200.0)
    assert c.drive_torque_limit_nm(14.7) == pytest.approx(2000.0 / 14.7)
    lim = LimitedActuators(c)
    assert lim.drive(-300.0, -20.0) == pytest.approx(-100.0) and lim.drive(50.0, 20.0) == 50.0


def test_a_servo_target_step_reaches_63_percent_after_one_time_constant():
    c = ActuatorLimits(servo_bandwidth_hz=8.0)
    lim = LimitedActuators(c)
    lim.servos({"lf_elbow": 0.0}, 0.002)
    tau = 1.0 / (2 * math.pi * c.servo_bandwidth_hz)
    n = round(tau / 0.002)
    for _ in range(n):
        out = lim.servos({"lf_elbow": 1.0}, 0.002)
    assert out["lf_elbow"] == pytest.approx(1.0 - math.exp(-n * 0.002 / tau), rel=1e-9)
    assert out["lf_elbow"] == pytest.approx(0.63, abs=0.03)


def test_with_limits_the_plant_never_gets_more_drive_torque_than_its_curve_allows():
    c = ActuatorLimits(drive_power_max_w=600.0)  # a weak motor, so the curve binds at 4 rad/s
    tw = Twin(seed=0, actuator_limits=c)
    b = tw.backend
    tw.set_rider(throttle=1.0)
    worst = 0.0
    for _ in range(600):
        tw.step(0.01)
        omega = float(b.data.qvel[b.rear_wheel_dof])
        worst = max(worst, abs(float(b.data.ctrl[b.act["rear_wheel"]])) - c.drive_torque_limit_nm(omega))
    assert worst < 1.0  # N m: the torque was limited at the wheel speed of its tick, 2 ms before this check
    assert tw.state()["v_ox_mps"] > 1.0


def test_limits_on_by_default_off_on_request_and_the_same_run_in_both_plants():
    import json

    assert Twin().backend.limited.limits == ActuatorLimits()
    assert Twin(actuator_limits=None).backend.limited is None
    here, there = Twin(seed=3), Twin(seed=3, plant="process")
    try:
        for tw in (here, there):
            tw.set_rider(throttle=0.7, steer=0.3)
        a, b = here.step(2.0), there.step(2.0)
        assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    finally:
        there.close()


def test_commands_pass_unchanged_through_limits_that_do_not_bind():
    lim = LimitedActuators(ActuatorLimits(servo_bandwidth_hz=1e6))
    cmd = Commands(0.01, 0.02, 10.0, {"lf_elbow": 0.5})
    lim.steer(0.01, 0.02, 0.002)
    lim.servos({"lf_elbow": 0.5}, 0.002)
    assert lim.steer(cmd.front_steer_rad, cmd.rear_steer_rad, 0.002) == (0.01, 0.02)
    assert lim.drive(cmd.rear_wheel_torque_nm, 1.0) == 10.0
