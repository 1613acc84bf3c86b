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

import mujoco

from control.config import CONTROLLERS, ControlConfig
from control.controller import Controller, RemoteCommand
from twin.geometry import robot_geometry
from twin.model.loader import DEFAULT_RIDER_MASS_KG, HEAVIEST_RIDER_KG, RIDER_MASS_RANGE_KG, load_model
from twin.model.table1 import table1
from twin.actuators import ActuatorLimits
from twin.backend import MujocoBackend
from twin.sensors import SensorConfig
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
    geometry = robot_geometry(model, table1(model))
    if not rider:
        return geometry
    # The governor's disturbance set: the full lean of the heaviest rider admitted, whoever is told of.
    heaviest = load_model(rider=True, rider_mass_kg=HEAVIEST_RIDER_KG)
    lean_set = robot_geometry(heaviest, table1(heaviest)).full_lean_d_mps2
    return dataclasses.replace(geometry, lean_set_d_mps2=lean_set)


PLANTS = ("inprocess", "process")  # the MuJoCo plant in this process, or in its own behind Zenoh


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
        terrain: "flat", "cable_ramp" (0.04 m x 0.3 m ramp 5 m ahead), "cross_slope" (a cant) or
            "slope", tilted by terrain_angle_rad (defaults 0.035 and 0.05 rad; twin/terrain.py).
        seed: seeds sensor noise; same seed, same trajectory.
        rider_mass_kg: the rider's mass (the plant).
        controller_rider_mass_kg: the rider mass the controller is told of (default: the nominal
            70 kg, whatever the plant's). The controller's parameters come from the nominal model.
        cog_height_offset_m: plant variation, the CoG moved up (+) or down; the controller is not told.
        inertia_scale: plant variation, every body's central inertia times this (twin/model/loader.py).
        actuator_limits: motor limits in the plant (twin/actuators.py; default: their datasheet numbers);
            None: MuJoCo's own only (ideal motors).
        sensors: noise / bias / latency of the sensor layer.
        control: controller configuration (its vef flag is overridden by `vef`).
        controller: "protected" (the paper's laws with the governor, control/governor.py) or "paper"
            (the paper's laws as published); overrides control.controller when given.
        plant: "inprocess" (MuJoCo here, the default) or "process": the plant in its own process,
            reached only through the robot-level Zenoh messages (twin/plant.py); plant_session and
            plant_endpoint share a running Zenoh router (the service's), else a private one is opened.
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
        inertia_scale: float = 1.0,
        terrain_angle_rad: float | None = None,
        actuator_limits: ActuatorLimits | None = ActuatorLimits(),
        sensors: SensorConfig | None = None,
        control: ControlConfig | None = None,
        controller: str | None = None,
        plant: str = "inprocess",
        plant_session=None,
        plant_endpoint: str | None = None,
        plant_prefix: str = "koraidon",
    ) -> None:
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise ValueError(f"seed must be an int, got {seed!r}")
        if plant not in PLANTS:
            raise ValueError(f"plant must be one of {list(PLANTS)}, got {plant!r}")
        self.rider_present = bool(rider)
        self.terrain = terrain
        self.seed = seed
        self.plant = plant
        self.rider_mass_kg = float(rider_mass_kg)
        self.cog_height_offset_m = float(cog_height_offset_m)
        believed = _check("controller_rider_mass_kg", controller_rider_mass_kg, *RIDER_MASS_RANGE_KG)
        self.sensor_config = sensors or SensorConfig()
        plant_args = dict(rider=self.rider_present, terrain=terrain, seed=seed, rider_mass_kg=rider_mass_kg,
                          cog_height_offset_m=cog_height_offset_m, sensors=self.sensor_config, inertia_scale=inertia_scale,
                          terrain_angle_rad=terrain_angle_rad, actuator_limits=actuator_limits)
        if plant == "inprocess":
            self.backend = MujocoBackend(**plant_args)
        else:  # the MuJoCo plant in its own process, behind the robot-level Zenoh messages (twin/plant.py)
            from twin.plant import ZenohBackend

            self.backend = ZenohBackend(plant_args, session=plant_session, endpoint=plant_endpoint, prefix=plant_prefix)
        self.table1 = self.backend.table1  # the plant's (published as its truth)
        self.physics_dt_s = float(self.backend.model.opt.timestep)
        self.geometry = nominal_geometry(self.rider_present, believed)
        self.control_config = (control or ControlConfig()).replace(vef_enabled=bool(vef))
        if controller is not None:
            if controller not in CONTROLLERS:
                raise ValueError(f"controller must be one of {list(CONTROLLERS)}, got {controller!r}")
            self.control_config = self.control_config.replace(controller=controller)
        # Balance control at balance_rate_hz (500 Hz default), physics at 1 kHz.
        self.control_decimation = max(1, int(round(1.0 / (self.control_config.balance_rate_hz * self.physics_dt_s))))
        self.control_dt_s = self.control_decimation * self.physics_dt_s
        self.controller = Controller(self.geometry, self.control_config, rider_present=self.rider_present)
        self.reset()

    @property
    def data(self) -> mujoco.MjData:
        """The in-process plant's MjData (scenarios and tests look at it); none with plant="process"."""
        if self.plant != "inprocess":
            raise AttributeError("the plant runs in another process (plant='process'): there is no MjData here")
        return self.backend.data

    @property
    def model(self) -> mujoco.MjModel:
        """The plant's model (with plant="process", the same description loaded here, for the 3D view)."""
        return self.backend.model

    @property
    def rear_wheel_dof(self) -> int:
        return self.backend.rear_wheel_dof

    @property
    def _act(self) -> dict:
        return self.backend.act

    @property
    def time_s(self) -> float:
        """Simulated time, s."""
        return self.backend.time_s

    def close(self) -> None:
        """Release the plant (its process, with plant="process")."""
        self.backend.close()

    # -- commands ------------------------------------------------------------------------
    def reset(self, standstill_sign: float = 1.0) -> dict:
        """Standstill with the rear wheel at delta_r = +pi/2 (or -pi/2), everything at rest."""
        self.backend.reset(standstill_sign)
        # The IK starts from the measured motor angles, as on the robot.
        measured = self.backend.measure()
        self.controller.reset(standstill_sign=standstill_sign, joint_pos_rad=measured.joint_pos_rad)
        self.rider_input = RiderInput()
        self.remote = RemoteCommand()
        self.support_requested = False
        self.seq = 0
        self._tick = 0
        self.events: list = []
        self._last_mode = self.controller.mode
        self._last_gait = self.controller.gait
        self.backend.apply(self.controller.step(self.backend.measure(), self.remote, self.physics_dt_s))
        return self.state()

    def set_rider(self, lean_rad: float = 0.0, throttle: float = 0.0, steer: float = 0.0) -> None:
        """The rider's lean (rad, + toward +y, in LEAN_RANGE_RAD), grip pull/push and steering torque in [-1, 1]."""
        if not self.rider_present:
            raise ValueError("this twin has no rider: use set_remote")
        lean = _check("lean_rad", lean_rad, *LEAN_RANGE_RAD)
        thr = _check("throttle", throttle, *UNIT_RANGE)
        st = _check("steer", steer, *UNIT_RANGE)
        self.rider_input = RiderInput(lean, thr, st)
        self.backend.set_rider(lean, st, thr)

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
        self.backend.push(f, self.backend.time_s + dur)

    # -- simulation ----------------------------------------------------------------------
    def step(self, duration_s: float = 0.01) -> dict:
        """Advance simulated time by duration_s (rounded to whole physics steps); return the state."""
        dur = _check("duration_s", duration_s, 0.0, STEP_DURATION_MAX_S)
        n = int(round(dur / self.physics_dt_s))
        dec, b = self.control_decimation, self.backend
        while n > 0:
            # Physics steps to the next control tick (or the end of this call), with the command held.
            k = min(n, dec - self._tick % dec)
            cmd = None
            if self._tick % dec == 0:
                cmd = self.controller.step(b.measure(), self.remote, self.control_dt_s, self.support_requested)
            self._tick += k
            n -= k
            # Sample at the end when the next control tick falls inside this call: one message per tick.
            b.apply(cmd, steps=k, measure_after=n > 0 and self._tick % dec == 0)
        self.events.extend(b.drain_events())
        # MuJoCo resets the data itself on a bad qpos/qvel/qacc (and counts a warning);
        # either way the twin goes back to a clean standstill and says so.
        if b.diverged():
            self.reset()
            self.events.append({"type": "nonfinite_reset", "t": 0.0})
        self._note_changes()
        self.seq += 1
        return self.state()

    def _note_changes(self) -> None:
        mode, gait = self.controller.mode, self.controller.gait
        if mode != self._last_mode:
            self.events.append({"type": "mode", "from": self._last_mode, "to": mode, "t": self.backend.time_s})
            if mode == "fallen":
                roll = self.controller.t.get("roll_rad", 0.0)
                self.events.append({"type": "fallen", "t": self.backend.time_s, "roll_rad": roll,
                                    "message": f"the robot has fallen (roll {roll:+.2f} rad); drive off - reset to stand it up"})
            self._last_mode = mode
        if gait != self._last_gait:
            self.events.append({"type": "gait", "from": self._last_gait, "to": gait, "t": self.backend.time_s})
            self._last_gait = gait

    def drain_events(self) -> list:
        out, self.events = self.events, []
        return out

    # -- state ---------------------------------------------------------------------------
    def truth(self) -> dict:
        """Simulator truth used for the state dict (never given to the controller)."""
        return self.backend.truth()

    def joint_positions(self) -> dict:
        """Every named joint's position (rad), from the simulator."""
        return self.backend.truth()["joints"]

    @property
    def outrigger_contact(self) -> bool:
        """An outrigger touches the ground now."""
        return self.backend.truth()["outrigger_contact"]

    @property
    def outrigger_events(self) -> int:
        return self.backend.truth()["outrigger_events"]

    def state(self) -> dict:
        return build_state(self)


__all__ = ["Twin", "STATE_SCHEMA_VERSION"]
