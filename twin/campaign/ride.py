"""One ride of a campaign: a seeded rider profile on a plant with seeded variations."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from control.config import ControlConfig, ModeConfig

from twin.campaign.profiles import make_profile
from twin.model.loader import HEAVIEST_RIDER_KG
from twin.campaign.trace import TICK_S, InputTrace, Plant, apply
from twin.sensors import SensorConfig

FALL_ROLL_RAD = ModeConfig().fallen_roll_rad  # a ride that rolls this far (truth) has fallen
CROSS_SLOPE_SHARE = 0.25  # of the varied rides, on a cross slope ...
CROSS_SLOPE_MAX_RAD = math.radians(2.0)  # ... of up to this either way


def vary_plant(profile_name: str, rider: bool, seed: int, law: str = "paper", actuator_limits: bool = True,
               controller: str = "protected") -> Plant:
    """The plant variations the controller is not told about (issue 15): rider mass 45-110 kg,
    CoG height +-5 cm, IMU bias, sensor noise x1 to x2; a quarter of the rides on a cross slope of
    up to +-2 deg (twin/terrain.py)."""
    r = np.random.default_rng([seed, 7])
    base = SensorConfig()
    noise = float(r.uniform(1.0, 2.0))
    sensors = dataclasses.replace(
        base,
        imu_roll_noise_rad=base.imu_roll_noise_rad * noise,
        gyro_noise_rps=base.gyro_noise_rps * noise,
        encoder_noise_rad=base.encoder_noise_rad * noise,
        wheel_speed_noise_rps=base.wheel_speed_noise_rps * noise,
        grip_noise=base.grip_noise * noise,
        imu_roll_bias_rad=float(r.uniform(-0.003, 0.003)),
        gyro_bias_rps=float(r.uniform(-0.003, 0.003)),
    )
    mass = round(float(r.uniform(45.0, HEAVIEST_RIDER_KG)), 3) if rider else 70.0
    cog = round(float(r.uniform(-0.05, 0.05)), 4)
    slope = r.random() < CROSS_SLOPE_SHARE
    angle = round(float(r.uniform(-CROSS_SLOPE_MAX_RAD, CROSS_SLOPE_MAX_RAD)), 5)
    return Plant(
        rider=rider, seed=int(seed), terrain="cross_slope" if slope else "flat",
        terrain_angle_rad=angle if slope else None,
        rider_mass_kg=mass,
        cog_height_offset_m=cog,
        sensors=dataclasses.asdict(sensors), law=law, actuator_limits=actuator_limits, controller=controller,
    )


def ride_seed(profile_name: str, index: int, base_seed: int = 0) -> int:
    """A stable per-ride seed (profile, index, campaign seed) -> int."""
    return int(np.random.default_rng([base_seed, index, sum(map(ord, profile_name))]).integers(0, 2**31 - 1))


class _Ride:
    """One ride's rider, trace and record as its twin advances (alone, or in a TwinBatch)."""

    def __init__(self, profile_name: str, seed: int, seconds: float, vary: bool, law: str, actuator_limits: bool,
                 control: ControlConfig | None, controller: str) -> None:
        self.profile_name, self.seed = profile_name, int(seed)
        self.profile = make_profile(profile_name, seed)
        self.plant = (vary_plant(profile_name, self.profile.rider, seed, law, actuator_limits, controller) if vary
                      else Plant(rider=self.profile.rider, seed=int(seed), law=law, actuator_limits=actuator_limits, controller=controller))
        self.tw = self.plant.build(control)
        self.trace = InputTrace(self.plant, seconds, meta={"profile": profile_name})
        self.ticks = int(round(seconds / TICK_S))
        self.tick, self.last, self.peak_roll, self.roll_trace = 0, None, 0.0, []  # |phi_b| at 10 Hz for the report
        self.fallen_t = self.first_contact_t = None
        self.modes: set = set()
        self.done = False

    def command(self, state: dict) -> None:
        """The rider's (or remote's) command for the next tick, given the state."""
        channel, payload = self.profile(state)
        if (channel, payload) != self.last:
            apply(self.tw, channel, payload)
            self.trace.record(self.tick, channel, payload)
            self.last = (channel, payload)

    def observe(self, state: dict) -> None:
        """The state after the tick: the record's figures, and whether the ride is over."""
        tick = self.tick
        roll = abs(state["roll_rad"])
        self.peak_roll = max(self.peak_roll, roll)
        self.modes.add(state["mode"])
        if self.first_contact_t is None and state["outrigger_events"] > 0:
            self.first_contact_t = state["t"]
        if tick % 10 == 9:
            self.roll_trace.append(round(state["roll_rad"], 5))
        self.tick += 1
        self.state = state
        if state["mode"] == "fallen" or roll >= FALL_ROLL_RAD:
            self.fallen_t = state["t"]
            self.trace.duration_s = (tick + 1) * TICK_S
            self.done = True
        elif self.tick >= self.ticks:
            self.done = True

    def record(self, keep_trace: str) -> dict:
        plant, state = self.plant, self.state
        capsized = self.fallen_t is not None
        contacts = int(state["outrigger_events"])
        record = {
            "profile": self.profile_name, "seed": self.seed, "seconds": self.trace.duration_s,
            "capsized": capsized, "fallen_t": self.fallen_t, "outrigger_events": contacts,
            "contact_free": contacts == 0, "first_contact_t": self.first_contact_t,
            "peak_roll_rad": round(self.peak_roll, 6), "modes": sorted(self.modes),
            "plant": {"rider": plant.rider, "law": plant.law, "controller": plant.controller, "actuator_limits": plant.actuator_limits, "rider_mass_kg": plant.rider_mass_kg,
                      "cog_height_offset_m": plant.cog_height_offset_m,
                      "terrain": plant.terrain, "terrain_angle_rad": plant.terrain_angle_rad,
                      "imu_roll_bias_rad": plant.sensors["imu_roll_bias_rad"],
                      "gyro_bias_rps": plant.sensors["gyro_bias_rps"],
                      "noise_scale": round(plant.sensors["gyro_noise_rps"] / SensorConfig().gyro_noise_rps, 4)},
            "roll_10hz_rad": self.roll_trace,
        }
        failed = capsized or contacts > 0
        if keep_trace == "always" or (keep_trace == "fail" and failed):
            record["trace"] = self.trace.to_json()
        return record


def run_ride(profile_name: str, seed: int, seconds: float, vary: bool = True, keep_trace: str = "fail",
             law: str = "paper", actuator_limits: bool = True, control: ControlConfig | None = None,
             controller: str = "protected") -> dict:
    """Ride for `seconds` (or until the robot falls). Returns the ride's record (JSON types).

    keep_trace: "fail" (only a failing ride carries its trace), "always" or "never".
    control: another controller configuration, for ablations (the trace does not record it, so a
    replay of such a ride rides the default controller).
    """
    ride = _Ride(profile_name, seed, seconds, vary, law, actuator_limits, control, controller)
    state = ride.tw.reset()
    while not ride.done:
        ride.command(state)
        state = ride.tw.step(TICK_S)
        ride.observe(state)
    return ride.record(keep_trace)


def run_rides(rides: list, seconds: float, vary: bool = True, keep_trace: str = "fail", law: str = "paper",
              actuator_limits: bool = True, control: ControlConfig | None = None, controller: str = "protected",
              stats: dict | None = None) -> list:
    """Ride several rides of one profile as one batch (twin.batch.TwinBatch: one controller over a
    robot axis); rides = [(profile, seed), ...]. Each record is the one run_ride gives it alone, bit
    for bit (tests/test_campaign_batch.py); a ride that has ended leaves the batch's physics.
    stats: a dict to receive the wall time the plants spent in mj_step ("physics_s")."""
    from twin.batch import TwinBatch

    if law == "front_rear":  # that law runs for one robot (control/controller.py): the rides one by one
        return [run_ride(p, seed, seconds, vary, keep_trace, law, actuator_limits, control, controller) for p, seed in rides]
    group = [_Ride(p, seed, seconds, vary, law, actuator_limits, control, controller) for p, seed in rides]
    batch = TwinBatch([r.tw for r in group])
    states = [r.tw.state() for r in group]
    live = list(range(len(group)))
    while live:
        for i in live:
            group[i].command(states[i])
        batch.step(TICK_S)
        for i in live:
            states[i] = _state(group[i].tw, batch, i)
            group[i].observe(states[i])
            if group[i].done:
                batch.retire(i)
        live = [i for i in live if not group[i].done]
    if stats is not None:  # the wall time the plants spent in mj_step (bench/campaign.py's floor)
        stats["physics_s"] = sum(r.tw.backend.physics_s for r in group)
    return [r.record(keep_trace) for r in group]


def _state(tw, batch, i: int) -> dict:
    """What a ride reads of the state in a batch: the plant's truth and the batch controller's mode."""
    truth = tw.truth()
    return {"t": truth["t"], "roll_rad": truth["roll_rad"], "v_ox_mps": truth["v_fwd_mps"], "mode": batch.mode(i),
            "outrigger_events": truth["outrigger_events"]}
