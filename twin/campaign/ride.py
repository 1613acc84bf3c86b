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


def run_ride(profile_name: str, seed: int, seconds: float, vary: bool = True, keep_trace: str = "fail",
             law: str = "paper", actuator_limits: bool = True, control: ControlConfig | None = None,
             controller: str = "protected") -> dict:
    """Ride for `seconds` (or until the robot falls). Returns the ride's record (JSON types).

    keep_trace: "fail" (only a failing ride carries its trace), "always" or "never".
    control: another controller configuration, for ablations (the trace does not record it, so a
    replay of such a ride rides the default controller).
    """
    profile = make_profile(profile_name, seed)
    plant = (vary_plant(profile_name, profile.rider, seed, law, actuator_limits, controller) if vary
             else Plant(rider=profile.rider, seed=int(seed), law=law, actuator_limits=actuator_limits, controller=controller))
    tw = plant.build(control)
    state = tw.reset()
    trace = InputTrace(plant, seconds, meta={"profile": profile_name})
    last = None
    peak_roll = 0.0
    roll_trace = []  # |phi_b| at 10 Hz for the report
    fallen_t = None
    first_contact_t = None
    n = int(round(seconds / TICK_S))
    modes = set()
    for tick in range(n):
        channel, payload = profile(state)
        if (channel, payload) != last:
            apply(tw, channel, payload)
            trace.record(tick, channel, payload)
            last = (channel, payload)
        state = tw.step(TICK_S)
        roll = abs(state["roll_rad"])
        peak_roll = max(peak_roll, roll)
        modes.add(state["mode"])
        if first_contact_t is None and state["outrigger_events"] > 0:
            first_contact_t = state["t"]
        if tick % 10 == 9:
            roll_trace.append(round(state["roll_rad"], 5))
        if state["mode"] == "fallen" or roll >= FALL_ROLL_RAD:
            fallen_t = state["t"]
            trace.duration_s = (tick + 1) * TICK_S
            break
    capsized = fallen_t is not None
    contacts = int(state["outrigger_events"])
    record = {
        "profile": profile_name, "seed": int(seed), "seconds": trace.duration_s,
        "capsized": capsized, "fallen_t": fallen_t, "outrigger_events": contacts,
        "contact_free": contacts == 0, "first_contact_t": first_contact_t,
        "peak_roll_rad": round(peak_roll, 6), "modes": sorted(modes),
        "plant": {"rider": plant.rider, "law": plant.law, "controller": plant.controller, "actuator_limits": plant.actuator_limits, "rider_mass_kg": plant.rider_mass_kg,
                  "cog_height_offset_m": plant.cog_height_offset_m,
                  "terrain": plant.terrain, "terrain_angle_rad": plant.terrain_angle_rad,
                  "imu_roll_bias_rad": plant.sensors["imu_roll_bias_rad"],
                  "gyro_bias_rps": plant.sensors["gyro_bias_rps"],
                  "noise_scale": round(plant.sensors["gyro_noise_rps"] / SensorConfig().gyro_noise_rps, 4)},
        "roll_10hz_rad": roll_trace,
    }
    failed = capsized or contacts > 0
    if keep_trace == "always" or (keep_trace == "fail" and failed):
        record["trace"] = trace.to_json()
    return record
