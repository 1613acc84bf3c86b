"""`Twin`: the MuJoCo model driven by the paper's controller. The one Python API.

    from twin import Twin
    tw = Twin(rider=True, vef=True, terrain="flat", seed=0)
    state = tw.reset()
    tw.set_rider(lean_rad=0.0, throttle=0.3, steer=0.0)
    state = tw.step(duration_s=2.0)

Rates: physics at 1 kHz (model timestep), balance control and sensor sampling
at 500 Hz (control.config.ControlConfig.balance_rate_hz, 1 kHz possible),
limbs and neck at 200 Hz (control.config.GaitConfig.limb_rate_hz).
The controller sees only `twin.sensors.SensorLayer` output.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import mujoco
import numpy as np

from control.config import ControlConfig
from control.controller import Controller, RemoteCommand
from control.rotations import roll_pitch_yaw
from twin.geometry import robot_geometry
from twin.model.loader import DEFAULT_RIDER_MASS_KG, RIDER_MASS_RANGE_KG, load_model
from twin.model.table1 import table1
from twin.sensors import SensorConfig, SensorLayer
from twin.state import STATE_SCHEMA_VERSION, build_state

from twin.limits import (  # noqa: E402
    finite_number,
    LEAN_RANGE_RAD,
    P1YD_RANGE_M,
    PUSH_DURATION_RANGE_S,
    PUSH_FORCE_MAX_N,
    STEP_DURATION_MAX_S,
    UNIT_RANGE,
)


def _check(name: str, value, lo: float, hi: float) -> float:
    """A finite real in [lo, hi], else ValueError naming the field (the rule of twin/limits.finite_number)."""
    try:
        v = finite_number(value)
    except ValueError as exc:
        raise ValueError(f"{name} {exc}") from None
    if not lo <= v <= hi:
        raise ValueError(f"{name} must be in [{lo}, {hi}], got {v}")
    return v


@functools.lru_cache(maxsize=8)
def nominal_geometry(rider: bool, rider_mass_kg: float):
    """What the controller believes: the nominal robot (flat, design CoG) with the rider it was told of."""
    model = load_model(rider=rider, rider_mass_kg=rider_mass_kg)
    return robot_geometry(model, table1(model))


@dataclasses.dataclass
class RiderInput:
    lean_rad: float = 0.0
    throttle: float = 0.0
    steer: float = 0.0


class Twin:
    """The closed-loop twin. All methods validate their input and change nothing on error.

    Args:
        rider: a rider on the seat (else riderless, driven by the wireless controller).
        vef: run the VEF loop (False: the ablation of the paper's Sec. IV-B.2).
        terrain: "flat" or "cable_ramp" (0.04 m x 0.3 m ramp 5 m ahead).
        seed: seeds sensor noise; same seed, same trajectory.
        rider_mass_kg: the rider's mass (the plant).
        controller_rider_mass_kg: the rider mass the controller is told of (default: the nominal
            70 kg, whatever the plant's). The controller's parameters come from the nominal model.
        cog_height_offset_m: plant variation, the CoG moved up (+) or down; the controller is not told.
        sensors: noise / bias / latency of the sensor layer.
        control: controller configuration (its vef flag is overridden by `vef`).
    """

    def __init__(
        self,
        rider: bool = True,
        vef: bool = True,
        terrain: str = "flat",
        seed: int = 0,
        rider_mass_kg: float = DEFAULT_RIDER_MASS_KG,
        controller_rider_mass_kg: float = DEFAULT_RIDER_MASS_KG,
        cog_height_offset_m: float = 0.0,
        sensors: SensorConfig | None = None,
        control: ControlConfig | None = None,
    ) -> None:
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise ValueError(f"seed must be an int, got {seed!r}")
        self.rider_present = bool(rider)
        self.terrain = terrain
        self.seed = seed
        self.model = load_model(rider=self.rider_present, rider_mass_kg=rider_mass_kg, terrain=terrain,
                                cog_height_offset_m=cog_height_offset_m)
        self.data = mujoco.MjData(self.model)
        self.table1 = table1(self.model)  # the plant's (published as its truth)
        self.rider_mass_kg = float(rider_mass_kg)
        self.cog_height_offset_m = float(cog_height_offset_m)
        believed = _check("controller_rider_mass_kg", controller_rider_mass_kg, *RIDER_MASS_RANGE_KG)
        self.geometry = nominal_geometry(self.rider_present, believed)
        self.control_config = (control or ControlConfig()).replace(vef_enabled=bool(vef))
        self.sensor_config = sensors or SensorConfig()
        # Balance control at balance_rate_hz (500 Hz default), physics at 1 kHz.
        self.control_decimation = max(1, int(round(1.0 / (self.control_config.balance_rate_hz * self.model.opt.timestep))))
        self.control_dt_s = self.control_decimation * self.model.opt.timestep
        self.controller = Controller(self.geometry, self.control_config, rider_present=self.rider_present)
        self.sensors = SensorLayer(self.model, self.sensor_config, seed)
        m = self.model
        self._act = {m.actuator(i).name: i for i in range(m.nu)}
        self._torso = m.body("torso").id
        self._outrigger_ids = (m.geom("outrigger_left").id, m.geom("outrigger_right").id)
        self._joint_names = [m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
        self._joint_qadr = {n: int(m.joint(n).qposadr[0]) for n in self._joint_names}
        self.rear_wheel_dof = int(m.joint("rear_wheel").dofadr[0])
        self.reset()

    # -- commands ------------------------------------------------------------------------
    def reset(self, standstill_sign: float = 1.0) -> dict:
        """Standstill with the rear wheel at delta_r = +pi/2 (or -pi/2), everything at rest."""
        key = "home" if standstill_sign >= 0 else "standing_minus"
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.keyframe(key).id)
        mujoco.mj_forward(self.model, self.data)
        self.sensors = SensorLayer(self.model, self.sensor_config, self.seed)
        # The IK starts from the measured motor angles, as on the robot.
        measured = self.sensors.measure(self.data, 0.0, 0.0)
        self.controller.reset(standstill_sign=standstill_sign, joint_pos_rad=measured.joint_pos_rad)
        self.rider_input = RiderInput()
        self.remote = RemoteCommand()
        self.support_requested = False
        self._push_force = np.zeros(3)
        self._push_until_s = -1.0
        self._pushed = False
        self._last_targets = None
        self.seq = 0
        self._tick = 0
        self.outrigger_events = 0
        self._outrigger_contact = False
        self.events: list = []
        self._last_mode = self.controller.mode
        self._last_gait = self.controller.cpg.gait
        self._apply(self.controller.step(self.sensors.measure(self.data, 0.0, 0.0), self.remote, self.model.opt.timestep))
        self._bad_warnings = self._bad_state_warnings()
        return self.state()

    def set_rider(self, lean_rad: float = 0.0, throttle: float = 0.0, steer: float = 0.0) -> None:
        """The rider's lean (rad, + toward +y, in LEAN_RANGE_RAD), grip pull/push and steering torque in [-1, 1]."""
        if not self.rider_present:
            raise ValueError("this twin has no rider: use set_remote")
        lean = _check("lean_rad", lean_rad, *LEAN_RANGE_RAD)
        thr = _check("throttle", throttle, *UNIT_RANGE)
        st = _check("steer", steer, *UNIT_RANGE)
        self.rider_input = RiderInput(lean, thr, st)

    def set_remote(self, p1yd_m: float = 0.0, throttle: float = 0.0, steer: float = 0.0, enabled: bool = False) -> None:
        """The wireless controller: P1yd (m, in P1YD_RANGE_M), throttle and steer in [-1, 1]."""
        if not isinstance(enabled, bool):
            raise ValueError(f"enabled must be a bool, got {type(enabled).__name__}")
        p = _check("p1yd_m", p1yd_m, *P1YD_RANGE_M)
        thr = _check("throttle", throttle, *UNIT_RANGE)
        st = _check("steer", steer, *UNIT_RANGE)
        if enabled and self.rider_present:
            raise ValueError("the wireless controller drives the riderless robot only (rider present)")
        self.remote = RemoteCommand(p, thr, st, enabled)

    def set_gains(self, **changes) -> dict:
        """Tune the controller live (control/gains.py): any of locomotion_poles, k_dob, k_vef,
        standstill_pole, envelope_margin. ValueError (naming the speed and the eigenvalue) if the
        closed loop would not be stable; nothing changes then. Returns the gains it ramps to."""
        return self.controller.set_gains(**changes).as_dict()

    def reset_gains(self) -> dict:
        return self.controller.reset_gains().as_dict()

    def set_support(self, requested: bool) -> None:
        """Ask for the support posture (limbs to the ground) for mounting or dismounting."""
        if not isinstance(requested, bool):
            raise ValueError("requested must be a bool")
        self.support_requested = requested

    def push(self, force_n=(0.0, 300.0, 0.0), duration_s: float = 0.1) -> None:
        """An external force on the trunk's CoM, world frame, for duration_s of simulated time."""
        try:
            f = [float(x) for x in force_n]
        except (TypeError, ValueError):
            raise ValueError("force_n must be three numbers") from None
        if len(f) != 3:
            raise ValueError(f"force_n must have 3 components, got {len(f)}")
        for i, fi in enumerate(f):
            _check(f"force_n[{i}]", fi, -PUSH_FORCE_MAX_N, PUSH_FORCE_MAX_N)
        dur = _check("duration_s", duration_s, *PUSH_DURATION_RANGE_S)
        self._push_force = np.array(f)
        self._push_until_s = self.data.time + dur

    # -- simulation ----------------------------------------------------------------------
    def _apply(self, cmd) -> None:
        ctrl, a = self.data.ctrl, self._act
        ctrl[a["front_steer"]] = cmd.front_steer_rad
        ctrl[a["rear_steer"]] = cmd.rear_steer_rad
        ctrl[a["rear_wheel"]] = cmd.rear_wheel_torque_nm
        targets = cmd.joint_targets_rad
        if targets is not self._last_targets:  # the limbs' targets change at the limb rate only
            self._last_targets = targets
            names = list(targets)
            ctrl[[a[n] for n in names]] = [targets[n] for n in names]
        if self.rider_present:
            ctrl[a["rider_lean"]] = self.rider_input.lean_rad

    def _physics_step(self) -> None:
        d = self.data
        pushing = d.time < self._push_until_s
        if pushing or self._pushed:  # write the force only while it is on, and once to clear it
            d.xfrc_applied[self._torso, :3] = self._push_force if pushing else 0.0
            self._pushed = pushing
        if self._tick % self.control_decimation == 0:
            r = self.rider_input
            s = self.sensors.measure(d, r.steer, r.throttle)
            cmd = self.controller.step(s, self.remote, self.control_dt_s, self.support_requested)
            self._apply(cmd)
            self._check_contacts()  # at the control rate: an outrigger touch lasts far longer
        self._tick += 1
        mujoco.mj_step(self.model, d)

    def _check_contacts(self) -> None:
        d = self.data
        ids = self._outrigger_ids
        touching = d.ncon > 0 and any(g in ids for g in d.contact.geom[: d.ncon].ravel().tolist())
        if touching and not self._outrigger_contact:
            self.outrigger_events += 1
            self.events.append({"type": "outrigger_contact", "t": d.time})
        self._outrigger_contact = touching

    def step(self, duration_s: float = 0.01) -> dict:
        """Advance simulated time by duration_s (rounded to whole physics steps); return the state."""
        dur = _check("duration_s", duration_s, 0.0, STEP_DURATION_MAX_S)
        n = int(round(dur / self.model.opt.timestep))
        for _ in range(n):
            self._physics_step()
        # MuJoCo resets the data itself on a bad qpos/qvel/qacc (and counts a warning);
        # either way the twin goes back to a clean standstill and says so.
        bad = self._bad_state_warnings()
        if bad != self._bad_warnings or not (np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(self.data.qvel))):
            self.reset()
            self.events.append({"type": "nonfinite_reset", "t": 0.0})
        self._note_changes()
        self.seq += 1
        return self.state()

    def _bad_state_warnings(self) -> int:
        w = self.data.warning
        return int(sum(w[int(k)].number for k in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)))

    def _note_changes(self) -> None:
        mode, gait = self.controller.mode, self.controller.cpg.gait
        if mode != self._last_mode:
            self.events.append({"type": "mode", "from": self._last_mode, "to": mode, "t": self.data.time})
            if mode == "fallen":
                roll = self.controller.t.get("roll_rad", 0.0)
                self.events.append({"type": "fallen", "t": self.data.time, "roll_rad": roll,
                                    "message": f"the robot has fallen (roll {roll:+.2f} rad); drive off - reset to stand it up"})
            self._last_mode = mode
        if gait != self._last_gait:
            self.events.append({"type": "gait", "from": self._last_gait, "to": gait, "t": self.data.time})
            self._last_gait = gait

    def drain_events(self) -> list:
        out, self.events = self.events, []
        return out

    # -- state ---------------------------------------------------------------------------
    def truth(self) -> dict:
        """Simulator truth used for the state dict (never given to the controller)."""
        d = self.data
        quat = d.qpos[3:7].copy()
        roll, pitch, yaw = roll_pitch_yaw(quat)
        # World linear velocity of the trunk, in the heading frame.
        vx, vy = d.qvel[0], d.qvel[1]
        v_fwd = math.cos(yaw) * vx + math.sin(yaw) * vy
        rot = d.xmat[self._torso].reshape(3, 3)
        yaw_rate = float((rot @ d.qvel[3:6])[2])  # body angular velocity in the world, z
        return {"roll_rad": roll, "pitch_rad": pitch, "yaw_rad": yaw, "yaw_rate_rps": yaw_rate, "v_fwd_mps": v_fwd}

    def joint_positions(self) -> dict:
        """Every named joint's position (rad), from the simulator."""
        q = self.data.qpos
        return {n: float(q[a]) for n, a in self._joint_qadr.items()}

    @property
    def outrigger_contact(self) -> bool:
        """An outrigger touches the ground now."""
        return bool(self._outrigger_contact)

    def state(self) -> dict:
        return build_state(self)


__all__ = ["Twin", "STATE_SCHEMA_VERSION"]
