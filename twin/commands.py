"""Command payloads (pydantic), shared by the twin process (Zenoh) and the API server (REST).

Every numeric field has a range (twin/limits.py); booleans and strings are not
numbers; unknown fields are errors, so that a typo is rejected rather than
silently ignored.
"""

from __future__ import annotations

from typing import Annotated, Literal, Optional

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, StrictBool, model_validator

from twin.courses import COURSES

from twin.limits import finite_number
from twin.limits import LEAN_RANGE_RAD, P1YD_RANGE_M, PUSH_DURATION_RANGE_S, PUSH_FORCE_MAX_N, UNIT_RANGE

SCHEMA_VERSION = 1


def _number(value):
    """JSON numbers only: a bool, a string or a numpy scalar is not one here (twin/limits.finite_number)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"must be a number, got {type(value).__name__}")
    return finite_number(value)


def Number(lo: float, hi: float, description: str):  # noqa: N802 - a type factory
    # Field first: after a BeforeValidator pydantic writes ge/le into the JSON Schema verbatim
    # instead of minimum/maximum, and the OpenAPI document then promised no range at all.
    return Annotated[float, Field(ge=lo, le=hi, description=description), BeforeValidator(_number)]


def _not_bool(value):
    if isinstance(value, bool):  # True == 1 in Python: a lax Literal[1] took `"schema": true`
        raise ValueError("must be the integer 1, not a boolean")
    return value



class _Command(BaseModel):
    model_config = ConfigDict(extra="forbid")
    schema_: Annotated[Optional[Literal[1]], BeforeValidator(_not_bool)] = Field(
        default=None, alias="schema", description="payload schema version (1)")


class RiderCommand(_Command):
    """The rider: lean (rad, + toward +y), grip pull/push and steering torque (normalised)."""

    lean_rad: Number(*LEAN_RANGE_RAD, "rider lean relative to the seat, rad, + toward +y (left)") = 0.0
    throttle: Number(*UNIT_RANGE, "grip bar: + pulled (drive), - pushed (brake)") = 0.0
    steer: Number(*UNIT_RANGE, "grip-bar steering torque, + to the left") = 0.0


class RemoteCommand(_Command):
    """The wireless controller of the riderless robot."""

    p1yd_m: Number(*P1YD_RANGE_M, "desired P1y, m") = 0.0
    throttle: Number(*UNIT_RANGE, "speed request, 1.0 = 1.5 m/s") = 0.0
    steer: Number(*UNIT_RANGE, "front steering, + to the left") = 0.0
    enabled: StrictBool = False


class PushCommand(_Command):
    """An external force on the trunk, world frame."""

    force_n: Annotated[
        list[Number(-PUSH_FORCE_MAX_N, PUSH_FORCE_MAX_N, "force component, N")],
        Field(min_length=3, max_length=3, description="[fx, fy, fz] in N, world frame"),
    ] = [0.0, 300.0, 0.0]
    duration_s: Number(*PUSH_DURATION_RANGE_S, "how long, s") = 0.1


class ResetCommand(_Command):
    """Reset to standstill; optionally switch rider present / riderless."""

    rider: Optional[StrictBool] = None


class EmptyCommand(_Command):
    """A command with no fields (pause, resume): the body is `{}`, and still JSON (server/guard.py)."""


class SupportCommand(_Command):
    enabled: StrictBool = True


GAIN_RANGE = (-100.0, 100.0)  # wide on purpose: stability, not a range, decides (control/gains.py)


class GainsCommand(_Command):
    """koraidon/cmd/gains and POST /api/gains: any subset of the tunable gains (control/gains.py)."""

    locomotion_poles: Optional[Annotated[list[Number(*GAIN_RANGE, "a pole, 1/s")], Field(min_length=2, max_length=2)]] = Field(
        default=None, description="[lambda1, lambda2] of Eq. (K_P), 1/s")
    k_dob: Optional[Number(*GAIN_RANGE, "K_DOB of Eq. (V_by_DOB), 1/s")] = None
    k_vef: Optional[Number(*GAIN_RANGE, "K_VEF, 1/s")] = None
    standstill_pole: Optional[Number(*GAIN_RANGE, "the DCM pole of Eq. (u_DCM), 1/s")] = None
    envelope_margin: Optional[Number(0.0, 1.0, "roll budget / outrigger angle")] = None

    def changes(self) -> dict:
        return {k: v for k, v in self.model_dump(exclude={"schema_"}).items() if v is not None}


class SimCommand(_Command):
    """koraidon/cmd/sim: one action with its fields."""

    action: Literal["reset", "pause", "resume", "push", "support"]
    rider: Optional[StrictBool] = None  # reset
    # push: typed as PushCommand's fields (a lax float here once took "1" for 1 s); checked again there
    force_n: Optional[list[Annotated[float, BeforeValidator(_number)]]] = None
    duration_s: Optional[Annotated[float, BeforeValidator(_number)]] = None
    enabled: Optional[StrictBool] = None  # support

    def push(self) -> PushCommand:
        fields = {k: v for k, v in (("force_n", self.force_n), ("duration_s", self.duration_s)) if v is not None}
        return PushCommand(**fields)


def error_text(exc: Exception) -> str:
    """A short human-readable reason from a pydantic ValidationError (or any exception)."""
    errors = getattr(exc, "errors", None)
    if callable(errors):
        parts = []
        for e in errors():
            loc = ".".join(str(x) for x in e.get("loc", ()))
            parts.append(f"{loc}: {e.get('msg')}" if loc else str(e.get("msg")))
        return "; ".join(parts)
    return str(exc)


class CourseCommand(_Command):
    """koraidon/cmd/course: start a lap of a course (the robot is reset to its start line), or stop it."""

    action: Literal["start", "stop"]
    name: Optional[Literal[COURSES]] = Field(
        default=None, description="the course to start (twin/courses/); none for stop")

    @model_validator(mode="after")
    def _name_to_start(self):
        if self.action == "start" and self.name is None:
            raise ValueError("a course name is needed to start")
        return self


class CourseStart(_Command):
    """POST /api/course/start: the course to ride; the robot is reset to its start line."""

    name: Literal[COURSES] = Field(description="one of the courses of twin/courses/")


class ViewSeek(_Command):
    """POST /api/view/seek: show the 3D view at this moment of the history (simulated s)."""

    t: Number(-1e9, 1e9, "simulated time, s (within the history held)")


class ReplaySeek(_Command):
    """POST /api/replay/seek: a running twin-replay plays on from this simulated time."""

    t: Number(-1e9, 1e9, "simulated time in the recording, s")
