"""Input traces: the commands of a run with their simulated times, and exact re-simulation.

A trace holds everything a run depends on: seed, rider, terrain, the plant's
variations, the sensor configuration, the controller flags, the project
version, and every accepted command with the simulated time it took effect.
`replay()` rebuilds the twin from it and re-applies the commands at the same
ticks; same seed and same inputs make MuJoCo and the controller produce the
same state at the same t, every field equal (tests/test_campaign.py).
"""

from __future__ import annotations

import dataclasses
import json
from importlib import metadata
from pathlib import Path

from control.config import ControlConfig
from twin.actuators import ActuatorLimits
from twin.model.loader import load_model
from twin.sensors import SensorConfig
from twin.twin import Twin

FORMAT = "koraidon-input-trace"
FORMAT_VERSION = 1
TICK_S = 0.01  # commands take effect on this grid (the state rate)


def project_version() -> str:
    try:
        return metadata.version("koraidon-twin")
    except metadata.PackageNotFoundError:
        return "unknown"


@dataclasses.dataclass
class Plant:
    """What the run's twin was built with (the controller is told none of the variations)."""

    rider: bool = True
    terrain: str = "flat"
    terrain_angle_rad: float | None = None  # the terrain's tilt (twin/terrain.py default when None)
    seed: int = 0
    rider_mass_kg: float = 70.0
    cog_height_offset_m: float = 0.0
    sensors: dict = dataclasses.field(default_factory=lambda: dataclasses.asdict(SensorConfig()))
    vef: bool = True
    law: str = "paper"  # the controller's locomotion law (control/config.py LOCOMOTION_LAWS)
    controller: str = "protected"  # the named controller (control/config.py CONTROLLERS)
    actuator_limits: bool = True  # the motor limits of twin/actuators.py (defaults) in the plant

    def model(self):
        """The plant's compiled `MjModel` alone (its rider, mass, CoG and terrain), for batched physics."""
        return load_model(rider=self.rider, rider_mass_kg=self.rider_mass_kg, terrain=self.terrain,
                          cog_height_offset_m=self.cog_height_offset_m, terrain_angle_rad=self.terrain_angle_rad)

    def build(self, control: ControlConfig | None = None) -> Twin:
        """The twin of this plant. `control`: another controller configuration (an ablation; a
        trace does not record it, so replay() always builds the default)."""
        control = ControlConfig() if control is None else control
        return Twin(rider=self.rider, vef=self.vef, terrain=self.terrain, terrain_angle_rad=self.terrain_angle_rad, seed=self.seed,
                    rider_mass_kg=self.rider_mass_kg, cog_height_offset_m=self.cog_height_offset_m,
                    sensors=SensorConfig(**self.sensors),
                    control=dataclasses.replace(control, locomotion_law=self.law, controller=self.controller),
                    actuator_limits=ActuatorLimits() if self.actuator_limits else None)


@dataclasses.dataclass
class InputTrace:
    plant: Plant
    duration_s: float
    commands: list = dataclasses.field(default_factory=list)  # [tick, channel, payload]
    meta: dict = dataclasses.field(default_factory=dict)

    def record(self, tick: int, channel: str, payload: dict) -> None:
        self.commands.append([int(tick), channel, dict(payload)])

    def to_json(self) -> dict:
        return {"format": FORMAT, "version": FORMAT_VERSION, "project_version": project_version(),
                "tick_s": TICK_S, "plant": dataclasses.asdict(self.plant), "duration_s": self.duration_s,
                "meta": self.meta, "commands": self.commands}

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.to_json(), allow_nan=False))
        return path

    @staticmethod
    def from_json(doc: dict) -> "InputTrace":
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise ValueError(f"not a {FORMAT} file")
        if doc.get("version") != FORMAT_VERSION:
            raise ValueError(f"trace version {doc.get('version')!r} is not {FORMAT_VERSION}")
        if doc.get("tick_s") != TICK_S:
            raise ValueError(f"trace tick {doc.get('tick_s')!r} s is not {TICK_S} s")
        try:
            plant = Plant(**doc["plant"])
            return InputTrace(plant, float(doc["duration_s"]), list(doc["commands"]), dict(doc.get("meta", {})))
        except (KeyError, TypeError) as e:
            raise ValueError(f"malformed trace: {e}") from None

    @staticmethod
    def load(path: str | Path) -> "InputTrace":
        """A trace file (JSON), or the input trace inside a service recording (.mcap, issue 11)."""
        if str(path).endswith(".mcap"):
            return InputTrace.from_json(_trace_in_recording(Path(path)))
        try:
            doc = json.loads(Path(path).read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}: not JSON ({e})") from None
        return InputTrace.from_json(doc)


def _trace_in_recording(path: Path) -> dict:
    """The last `<prefix>/trace` message of an MCAP recording (written when the recording stops)."""
    from mcap.reader import make_reader

    doc = None
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            if channel.topic.endswith("/trace"):
                doc = json.loads(message.data)
    if doc is None:
        raise ValueError(f"{path}: no input trace in this recording (was it stopped cleanly?)")
    return doc


def apply(tw: Twin, channel: str, payload: dict) -> None:
    """Send one command to the twin (the channels of the Python API)."""
    if channel == "rider":
        tw.set_rider(**payload)
    elif channel == "remote":
        tw.set_remote(**payload)
    elif channel == "push":
        tw.push(**payload)
    elif channel == "support":
        tw.set_support(**payload)
    elif channel == "reset":
        tw.reset(**payload)
    elif channel == "gains":
        tw.reset_gains() if payload == {"reset": True} else tw.set_gains(**payload)
    else:
        raise ValueError(f"unknown command channel {channel!r}")


def replay(trace: InputTrace, every_s: float | None = None):
    """Re-simulate a trace. Returns the final state, or (with every_s) the states at that spacing too."""
    tw = trace.plant.build()
    state = tw.reset()
    commands = sorted(trace.commands, key=lambda c: c[0])  # stable: same-tick order kept
    n = int(round(trace.duration_s / TICK_S))
    every = None if every_s is None else max(1, int(round(every_s / TICK_S)))
    states, i = [], 0
    for tick in range(n):
        while i < len(commands) and commands[i][0] <= tick:
            apply(tw, commands[i][1], commands[i][2])
            i += 1
        state = tw.step(TICK_S)
        if every and (tick + 1) % every == 0:
            states.append(state)
    return (state, states) if every else state
