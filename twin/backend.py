"""The robot behind the controller: a `Backend` interface and the in-process MuJoCo one.

One controller loop (`twin.twin.Twin`), and behind it a robot that is measured and commanded
(after Upkie's spine and backends):

    s = backend.measure()                            # Sensors: IMU, encoders, wheel speed, grip bar
    cmd = controller.step(s, remote, dt)             # control/controller.py, pure Python
    backend.apply(cmd, steps=k, measure_after=...)   # Commands: steer angles, drive torque, joint targets

- `MujocoBackend` (here): the plant in this process, the default.
- `twin.plant.ZenohBackend`: the same plant in another process, reached only through the
  robot-level messages on `koraidon/robot/commands` and `koraidon/robot/sensors`
  (docs/ROBOT_INTERFACE.md says what a real robot's driver would publish and subscribe).

Time is lock-step: `apply(cmd, steps=k)` runs k physics steps (1 kHz) with the command held,
so a run is the same for the same seed whatever the backend and however slow the link. The
controller decides when it samples (`measure`), as the in-process twin always did, so the
sensor noise is drawn in the same order in both backends. A real robot runs in real time:
it ignores `steps` and `measure_after` and publishes its sensors at its own rate.

What is not robot-level lives beside the interface, for simulated backends only: the world
(the rider's lean and hands, a push, a reset) and the simulator's truth for the state.
"""

from __future__ import annotations

import math
import time
import typing

import mujoco
import numpy as np

from control.controller import Commands, Sensors
from control.rotations import roll_pitch_yaw
from twin.actuators import ActuatorLimits, LimitedActuators
from twin.model.loader import load_model
from twin.model.table1 import table1
from twin.sensors import LIMB_AND_NECK_JOINTS, SensorConfig, SensorLayer


class Backend(typing.Protocol):
    """What the controller loop needs from a robot."""

    def measure(self) -> Sensors:
        """The sensors now (or the sample `apply(..., measure_after=True)` took at the end of its steps)."""

    def apply(self, commands: Commands | None, steps: int = 0, measure_after: bool = False) -> None:
        """Hold `commands` (None: keep the last ones) for `steps` physics steps (lock-step time)."""

    def reset(self, standstill_sign: float = 1.0) -> None:
        """Standstill, everything at rest, the rear wheel at +-pi/2."""

    def close(self) -> None:
        """Release the robot (a process, a connection)."""


# -- the robot-level messages as plain JSON (the Zenoh backend and a real robot's driver) --------

SENSOR_FIELDS = ("front_steer_rad", "rear_steer_rad", "rear_wheel_rps", "grip_steer", "grip_pull")
COMMAND_FIELDS = ("front_steer_rad", "rear_steer_rad", "rear_wheel_torque_nm")


def sensors_to_dict(s: Sensors) -> dict:
    out = {"imu_quat_wxyz": [float(x) for x in s.imu_quat_wxyz], "imu_gyro_rps": [float(x) for x in s.imu_gyro_rps]}
    out.update({k: float(getattr(s, k)) for k in SENSOR_FIELDS})
    out["joint_pos_rad"] = {k: float(v) for k, v in s.joint_pos_rad.items()}
    if s.imu_accel_mps2 is not None:
        out["imu_accel_mps2"] = [float(x) for x in s.imu_accel_mps2]
    return out


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _vector(name: str, value, n: int) -> tuple:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ValueError(f"{name} must be a list of {n} numbers")
    return tuple(_finite(f"{name}[{i}]", x) for i, x in enumerate(value))


def _names(name: str, value, expected: typing.Iterable[str]) -> dict:
    expected = tuple(expected)
    if not isinstance(value, dict) or set(value) != set(expected):
        raise ValueError(f"{name} must name exactly the joints {sorted(expected)}")
    return {k: _finite(f"{name}.{k}", value[k]) for k in expected}


def sensors_from_dict(d: dict, joints: typing.Iterable[str]) -> Sensors:
    """A Sensors from its message, every field checked (ValueError naming the field)."""
    if not isinstance(d, dict):
        raise ValueError("sensors must be an object")
    fields = {k: _finite(k, d.get(k)) for k in SENSOR_FIELDS}
    return Sensors(imu_quat_wxyz=_vector("imu_quat_wxyz", d.get("imu_quat_wxyz"), 4),
                   imu_gyro_rps=list(_vector("imu_gyro_rps", d.get("imu_gyro_rps"), 3)),
                   joint_pos_rad=_names("joint_pos_rad", d.get("joint_pos_rad"), joints),
                   imu_accel_mps2=None if d.get("imu_accel_mps2") is None else _vector("imu_accel_mps2", d["imu_accel_mps2"], 3),
                   **fields)


def commands_to_dict(c: Commands) -> dict:
    out = {k: float(getattr(c, k)) for k in COMMAND_FIELDS}
    out["joint_targets_rad"] = {k: float(v) for k, v in c.joint_targets_rad.items()}
    return out


def commands_from_dict(d: dict, joints: typing.Iterable[str]) -> Commands:
    """Commands from their message, every field checked (ValueError naming the field)."""
    if not isinstance(d, dict):
        raise ValueError("commands must be an object")
    fields = {k: _finite(k, d.get(k)) for k in COMMAND_FIELDS}
    return Commands(joint_targets_rad=_names("joint_targets_rad", d.get("joint_targets_rad"), joints), **fields)


class MujocoBackend:
    """The MuJoCo plant: model, data, the sensor layer, and the world around the robot.

    Args are Twin's plant arguments (twin/twin.py); the controller knows none of them.
    """

    def __init__(self, rider: bool = True, terrain: str = "flat", seed: int = 0, rider_mass_kg: float = 70.0,
                 cog_height_offset_m: float = 0.0, sensors: SensorConfig | None = None, inertia_scale: float = 1.0,
                 terrain_angle_rad: float | None = None, actuator_limits: ActuatorLimits | None = None) -> None:
        self.rider_present = bool(rider)
        self.seed = seed
        self.model = load_model(rider=self.rider_present, rider_mass_kg=rider_mass_kg, terrain=terrain,
                                cog_height_offset_m=cog_height_offset_m, inertia_scale=inertia_scale,
                                terrain_angle_rad=terrain_angle_rad)
        self.data = mujoco.MjData(self.model)
        self.table1 = table1(self.model)  # the plant's (published as its truth)
        self.sensor_config = sensors or SensorConfig()
        m = self.model
        self.act = {m.actuator(i).name: i for i in range(m.nu)}
        self._torso = m.body("torso").id
        self._outrigger_ids = (m.geom("outrigger_left").id, m.geom("outrigger_right").id)
        names = [m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
        self._joint_qadr = {n: int(m.joint(n).qposadr[0]) for n in names}
        self.rear_wheel_dof = int(m.joint("rear_wheel").dofadr[0])
        self.commanded_joints = LIMB_AND_NECK_JOINTS  # the joint targets a Commands carries
        self.limited = None if actuator_limits is None else LimitedActuators(actuator_limits)
        self.physics_s = 0.0  # wall time inside mj_step (the physics floor of bench/campaign.py)
        self.reset()

    # -- the world (simulated backends only) ------------------------------------------------
    def reset(self, standstill_sign: float = 1.0) -> None:
        key = "home" if standstill_sign >= 0 else "standing_minus"
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.keyframe(key).id)
        mujoco.mj_forward(self.model, self.data)
        self.sensors = SensorLayer(self.model, self.sensor_config, self.seed)
        self.rider_lean_rad, self.grip_steer, self.grip_pull = 0.0, 0.0, 0.0
        self._push_force = np.zeros(3)
        self._push_until_s = -1.0
        self._pushed = False
        self._last_targets = None
        self._sample: Sensors | None = None
        if self.limited is not None:
            self.limited.reset()
        self.outrigger_events = 0
        self.outrigger_contact = False
        self.events: list = []
        self._bad_warnings = self._bad_state_warnings()

    def set_rider(self, lean_rad: float, grip_steer: float, grip_pull: float) -> None:
        """The rider's body lean (an actuator of the plant) and hands on the grip bar (read by its sensors)."""
        self.rider_lean_rad, self.grip_steer, self.grip_pull = float(lean_rad), float(grip_steer), float(grip_pull)

    def push(self, force_n, until_s: float) -> None:
        """An external force on the trunk's CoM (world frame) until simulated time `until_s`."""
        self._push_force = np.array([float(x) for x in force_n])
        self._push_until_s = float(until_s)

    # -- the robot --------------------------------------------------------------------------
    def measure(self) -> Sensors:
        if self._sample is not None:
            s, self._sample = self._sample, None
            return s
        return self.sensors.measure(self.data, self.grip_steer, self.grip_pull)

    def apply(self, commands: Commands | None, steps: int = 0, measure_after: bool = False) -> None:
        if commands is not None:
            self._write(commands if self.limited is None else self._limit(commands, max(steps, 1)))
            self._check_contacts()  # at the control rate: an outrigger touch lasts far longer
        for _ in range(steps):
            self._physics_step()
        self._sample = self.sensors.measure(self.data, self.grip_steer, self.grip_pull) if measure_after else None

    def close(self) -> None:
        pass

    def _limit(self, cmd: Commands, steps: int) -> Commands:
        """Motor limits on what the plant receives (twin/actuators.py); held for `steps` physics steps."""
        dt = steps * float(self.model.opt.timestep)
        lim = self.limited
        front, rear = lim.steer(cmd.front_steer_rad, cmd.rear_steer_rad, dt)
        tau = lim.drive(cmd.rear_wheel_torque_nm, float(self.data.qvel[self.rear_wheel_dof]))
        return Commands(front, rear, tau, lim.servos(cmd.joint_targets_rad, dt))

    def _write(self, cmd: Commands) -> None:
        ctrl, a = self.data.ctrl, self.act
        ctrl[a["front_steer"]] = cmd.front_steer_rad
        ctrl[a["rear_steer"]] = cmd.rear_steer_rad
        ctrl[a["rear_wheel"]] = cmd.rear_wheel_torque_nm
        targets = cmd.joint_targets_rad
        if targets is not self._last_targets:  # the limbs' targets change at the limb rate only
            self._last_targets = targets
            names = list(targets)
            ctrl[[a[n] for n in names]] = [targets[n] for n in names]
        if self.rider_present:
            ctrl[a["rider_lean"]] = self.rider_lean_rad

    def _physics_step(self) -> None:
        d = self.data
        pushing = d.time < self._push_until_s
        if pushing or self._pushed:  # write the force only while it is on, and once to clear it
            d.xfrc_applied[self._torso, :3] = self._push_force if pushing else 0.0
            self._pushed = pushing
        t0 = time.perf_counter()
        mujoco.mj_step(self.model, d)
        self.physics_s += time.perf_counter() - t0

    def _check_contacts(self) -> None:
        d = self.data
        ids = self._outrigger_ids
        touching = d.ncon > 0 and any(g in ids for g in d.contact.geom[: d.ncon].ravel().tolist())
        if touching and not self.outrigger_contact:
            self.outrigger_events += 1
            self.events.append({"type": "outrigger_contact", "t": d.time})
        self.outrigger_contact = touching

    # -- the simulator's truth (never given to the controller) --------------------------------
    def _bad_state_warnings(self) -> int:
        w = self.data.warning
        return int(sum(w[int(k)].number for k in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)))

    def diverged(self) -> bool:
        """MuJoCo reset its data on a bad qpos/qvel/qacc, or the state is not finite."""
        d = self.data
        return self._bad_state_warnings() != self._bad_warnings or not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)))

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def truth(self) -> dict:
        """What the state publishes of the plant: pose, rates, joints, contacts (plain JSON types)."""
        d = self.data
        quat = d.qpos[3:7].copy()
        roll, pitch, yaw = roll_pitch_yaw(quat)
        vx, vy = d.qvel[0], d.qvel[1]  # world linear velocity of the trunk, in the heading frame
        rot = d.xmat[self._torso].reshape(3, 3)
        q = d.qpos
        return {
            "t": float(d.time),
            "roll_rad": roll, "pitch_rad": pitch, "yaw_rad": yaw,
            "yaw_rate_rps": float((rot @ d.qvel[3:6])[2]),  # body angular velocity in the world, z
            "v_fwd_mps": math.cos(yaw) * vx + math.sin(yaw) * vy,
            "omega_r_rps": float(d.qvel[self.rear_wheel_dof]),
            "joints": {n: float(q[a]) for n, a in self._joint_qadr.items()},
            "base_pos_m": [float(x) for x in q[0:3]],
            "base_quat_wxyz": [float(x) for x in q[3:7]],
            "outrigger_contact": bool(self.outrigger_contact),
            "outrigger_events": int(self.outrigger_events),
        }

    def drain_events(self) -> list:
        out, self.events = self.events, []
        return out
