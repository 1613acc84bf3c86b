"""The plant in its own process (twin/plant.py): lock-step, robot-level messages only, robust to bad ones."""

import json
import time

import pytest
import zenoh

from twin.backend import COMMAND_FIELDS, SENSOR_FIELDS
from twin.bus import zenoh_config
from twin.plant import PlantGone
from twin.twin import Twin


def _ride(tw: Twin) -> list[dict]:
    """Throttle, steer and lean, a push, a reset to the other standstill side, and odd step sizes."""
    out = [tw.reset()]
    tw.set_rider(throttle=0.6, steer=0.2, lean_rad=0.05)
    out.append(tw.step(1.5))
    tw.push((0.0, 400.0, 0.0), 0.2)
    out.append(tw.step(0.5))
    tw.set_rider(throttle=0.0, steer=-0.3, lean_rad=-0.1)
    out += [tw.step(0.013) for _ in range(15)]  # not a multiple of the 2 ms control period
    out.append(tw.reset(standstill_sign=-1.0))
    tw.set_rider(throttle=0.4)
    out.append(tw.step(1.0))
    return out


@pytest.fixture(scope="module")
def process_twin():
    tw = Twin(seed=5, plant="process")
    yield tw
    tw.close()


def test_lock_step_process_plant_gives_the_in_process_run_exactly(process_twin):
    here, there = _ride(Twin(seed=5)), _ride(process_twin)
    assert len(here) == len(there)
    for a, b in zip(here, there):
        assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert there[-1]["mode"] != "standstill" or there[-1]["t"] > 0.9  # it really rode


def test_the_controller_process_holds_no_simulator_state(process_twin):
    with pytest.raises(AttributeError, match="another process"):
        process_twin.data  # noqa: B018
    assert process_twin.backend.plant_pid != process_twin.backend.proc.pid or process_twin.backend.proc.poll() is None
    import os

    assert process_twin.backend.plant_pid != os.getpid()


def test_the_robot_topics_carry_only_robot_level_fields(process_twin):
    seen = {"commands": [], "sensors": []}
    s = zenoh.open(zenoh_config(connect=[process_twin.backend.endpoint]))
    try:
        subs = [s.declare_subscriber(f"koraidon/robot/{k}", lambda x, k=k: seen[k].append(json.loads(x.payload.to_bytes())))
                for k in seen]
        time.sleep(0.5)
        process_twin.reset()
        process_twin.set_rider(throttle=0.3)
        process_twin.step(0.2)
        time.sleep(0.3)
        for sub in subs:
            sub.undeclare()
    finally:
        s.close()
    assert len(seen["commands"]) >= 100 and len(seen["sensors"]) == len(seen["commands"])
    cmd = next(m["commands"] for m in seen["commands"] if m["commands"] is not None)
    assert set(cmd) == set(COMMAND_FIELDS) | {"joint_targets_rad"}
    sample = next(m["sensors"] for m in seen["sensors"] if m["sensors"] is not None)
    assert set(sample) == set(SENSOR_FIELDS) | {"imu_quat_wxyz", "imu_gyro_rps", "imu_accel_mps2", "joint_pos_rad"}
    assert all(set(m) == {"seq", "commands", "steps", "measure", "truth"} for m in seen["commands"])  # the last three: lock-step only
    assert all(set(m) == {"seq", "t", "sensors"} for m in seen["sensors"])  # no simulator truth on the robot's topic


BAD_COMMANDS = [
    b"not json",
    b"[1, 2]",
    json.dumps({"seq": "one", "steps": 1}).encode(),
    json.dumps({"seq": 10**6, "steps": -1}).encode(),
    json.dumps({"seq": 10**6, "steps": 10**9}).encode(),
    json.dumps({"seq": 10**6, "steps": 1, "measure": "yes"}).encode(),
    json.dumps({"seq": 10**6, "steps": 1, "truth": 1}).encode(),
    json.dumps({"seq": 10**6, "steps": 1, "commands": {"front_steer_rad": 0.0}}).encode(),
    json.dumps({"seq": 10**6, "steps": 1, "commands": {"front_steer_rad": 1e400, "rear_steer_rad": 0.0,
                                                        "rear_wheel_torque_nm": 0.0, "joint_targets_rad": {}}}).encode(),
]


def test_bad_robot_messages_are_refused_and_change_nothing(process_twin):
    reference = Twin(seed=5)
    reference.reset()
    process_twin.reset()
    errors = []
    s = zenoh.open(zenoh_config(connect=[process_twin.backend.endpoint]))
    try:
        sub = s.declare_subscriber("koraidon/robot/sensors", lambda x: errors.append(json.loads(x.payload.to_bytes())))
        time.sleep(0.5)
        for raw in BAD_COMMANDS:
            s.put("koraidon/robot/commands", raw)
        time.sleep(1.0)
        sub.undeclare()
        bad_sim = [r.ok.payload.to_string() for r in s.get("koraidon/sim/plant", payload=b'{"op": "explode"}', timeout=5.0) if r.ok]
    finally:
        s.close()
    refusals = [e for e in errors if e.get("error")]
    assert len(refusals) == len(BAD_COMMANDS), refusals
    assert any("steps" in e["error"] for e in refusals) and any("front_steer_rad" in e["error"] or "joint" in e["error"] for e in refusals)
    assert bad_sim and "unknown op" in bad_sim[0]
    for tw in (reference, process_twin):
        tw.set_rider(throttle=0.5, steer=0.1)
    a, b = reference.step(1.0), process_twin.step(1.0)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)  # the plant did not move


def test_a_plant_that_dies_is_reported_not_waited_for():
    tw = Twin(seed=1, plant="process")
    try:
        tw.step(0.1)
        tw.backend.proc.kill()
        tw.backend.proc.wait(5.0)
        t0 = time.monotonic()
        with pytest.raises(PlantGone, match="plant"):
            tw.step(0.1)
        assert time.monotonic() - t0 < 15.0
    finally:
        tw.close()
    assert tw.backend.proc.poll() is not None


def test_close_stops_the_plant_process():
    tw = Twin(seed=2, plant="process")
    proc = tw.backend.proc
    assert proc.poll() is None
    tw.close()
    assert proc.poll() is not None


def test_service_runs_with_the_plant_in_its_own_process():
    from server.testing import Service

    svc = Service(extra=["--plant", "process"])
    try:
        svc.wait_online()
        plant = svc.child("twin.plant")
        twin = svc.child("-m twin ")
        assert plant.ppid() == twin.pid  # the controller process started it
        svc.stream("/api/rider", {"throttle": 0.6, "steer": 0.0, "lean_rad": 0.0}, seconds=3.0)
        s = svc.state()
        assert s["mode"] == "locomotion" and s["v_ox_mps"] > 0.3 and s["outrigger_events"] == 0
    finally:
        assert svc.stop() < 15.0  # the launcher, the twin and the plant are all gone


def test_a_plant_that_dies_under_the_service_is_replaced_with_its_twin():
    from server.testing import Service

    svc = Service(extra=["--plant", "process"])
    try:
        svc.wait_online()
        old = svc.child("twin.plant")
        old.kill()
        deadline = time.monotonic() + 30.0
        new = None
        while time.monotonic() < deadline:
            try:
                new = svc.child("twin.plant")
                if new.pid != old.pid and svc.client.get("/api/health").json()["twin"] == "online":
                    break
            except AssertionError:
                pass
            time.sleep(0.2)
        assert new is not None and new.pid != old.pid, svc.logs()
        assert "plant process exited" in svc.logs()
        s0 = svc.state()["t"]
        time.sleep(1.0)
        assert svc.state()["t"] > s0  # running again
    finally:
        svc.stop()
