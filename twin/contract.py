"""The contract: the state the twin publishes, typed, beside the command models (twin/commands.py).

`State` is the JSON Schema of `koraidon/state` (served at `GET /api/schema` and on the Zenoh
queryable `koraidon/schema`), and what tests validate published states against. At run time
the twin builds the state as a plain dict (twin/state.py) from public values: it is built
100 times a second in the service and at 30x real time in campaigns, and validating a nested
model on every tick would cost more than the physics step (docs/PERFORMANCE.md). A field
change bumps STATE_SCHEMA_VERSION, and the schema test fails until the model follows.

Truth and estimate are named apart: `v_ox_mps` is the simulator's truth, `v_ox_est_mps`
the controller's own V_ox (from the rear wheel, Eq. (V_ry)'s family).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from control.config import CONTROLLERS, LIMBS, LOCOMOTION_LAWS
from control.mode import MODES
from twin.commands import EmptyCommand, PushCommand, RemoteCommand, ResetCommand, RiderCommand, SupportCommand

STATE_SCHEMA_VERSION = 9  # 2: envelope, fallen, mode 'fallen'; 3: v_ox_est_mps; 4: gains; 5: replay; 6: law; 7: roll_est_rad; 8: start_wait; 9: controller, governor's speed limit


class _Part(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Limb(_Part):
    phase_rad: float = Field(description="the limb's phase theta_j (Eq. (theta_d) with its lag)")
    phase_d_rad: float = Field(description="its desired phase theta_jd")
    stance: bool


class Neck(_Part):
    yaw_rad: float
    pitch_rad: float
    yaw_cmd_rad: float
    pitch_cmd_rad: float


class EnvelopeStatus(_Part):
    """What the protection layer (control/governor.py) did this tick; nothing with the paper's controller."""

    roll_budget_rad: float = Field(description="the governor's bound on the model's roll (the outrigger angle less the mismatch margin)")
    steer_limit_rad: float = Field(description="|delta_f| applied toward the rider's side when the steer is limited")
    limiting: bool
    limited: list[Literal["steer", "lean", "p1yd", "speed", "rear_steer"]] = Field(
        description="what the governor limits this tick: the rider's steer, the lean response (VEF), the remote's "
                    "P1yd, the speed, or rear_steer: the rear steer is at its clamp and the drive balances in its place")
    predicted_roll_rad: float = Field(description="the steady roll of the references applied")
    predicted_yaw_rate_rps: float
    speed_limit_mps: float = Field(description="the speed the drive may reach now")
    admissible: bool = Field(description="the state and references inside the governor's admissible set")
    road_tilt_rad: float = Field(0.0, description="the road's cross tilt the governor bounds the roll from (control/road.py): "
                                               "the outriggers touch at |phi_b - road_tilt_rad|, phi_b against gravity")


class GainsState(_Part):
    """The gains in effect (during a 1 s ramp, between the old and the new ones; control/gains.py)."""

    locomotion_poles: list[float] = Field(min_length=2, max_length=2)
    k_dob: float
    k_vef: float
    standstill_pole: float
    envelope_margin: float


class RiderState(_Part):
    present: bool
    lean_rad: float = Field(description="the rider's lean joint (truth)")
    lean_cmd_rad: float
    throttle: float
    steer: float


class RemoteState(_Part):
    enabled: bool
    p1yd_m: float
    throttle: float
    steer: float


class Base(_Part):
    pos_m: list[float] = Field(min_length=3, max_length=3)
    quat_wxyz: list[float] = Field(min_length=4, max_length=4)


class State(_Part):
    """`koraidon/state`: SI units in the names; x forward, y left, z up; roll positive about +x."""

    schema_: Literal[9] = Field(alias="schema")
    t: float = Field(description="simulated time, s")
    seq: int
    mode: Literal[MODES]  # type: ignore[valid-type]
    start_wait: Literal["spin", "lean", "feet"] | None = Field(
        description="why a start that is asked for waits, in standstill or in a stop's transition: the robot still turning (yaw rate at or above "
                    "ModeConfig.start_yaw_rate_max_rps), not yet upright (|P1y| or the DCM at or above start_dcm_max_m), "
                    "or the limbs still on the ground after the support posture; null when nothing waits")
    gait: Literal["stop", "trot", "gallop"]
    roll_rad: float
    roll_est_rad: float | None = Field(
        description="the attitude estimator's phi_b against gravity (control/attitude.py); roll_rad is the truth against the road")
    pitch_rad: float
    yaw_rad: float
    yaw_rate_rps: float
    v_ox_mps: float = Field(description="forward speed of the trunk, simulator truth")
    v_ox_est_mps: float = Field(description="the controller's V_ox from its rear wheel sensors")
    delta_f_rad: float
    delta_r_rad: float
    delta_r_cmd_rad: float
    omega_r_rps: float
    tau_drive_nm: float
    tau_fore_aft_nm: float
    p1y_m: float
    p1yd_m: float
    v_by_mps: float
    v_byd_mps: float
    v_ry_mps: float
    theta_cpg_rad: float
    limbs: dict[Literal[LIMBS], Limb]  # type: ignore[valid-type]
    neck: Neck
    envelope: EnvelopeStatus
    gains: GainsState
    fallen: bool
    outrigger_contact: bool
    outrigger_events: int = Field(ge=0)
    outrigger_limit_rad: float = Field(gt=0, description="roll at which an outrigger touches (Table I)")
    rider: RiderState
    remote: RemoteState
    support: bool
    base: Base
    joints: dict[str, float]
    # Added by the service when it publishes (absent from Twin.step()'s return):
    paused: bool | None = None
    speed: float | None = None
    rtf: float | None = None
    wall_time: float | None = None
    replay: bool | None = Field(None, description="true when twin-replay publishes a recording")
    law: Literal[LOCOMOTION_LAWS] = Field(  # type: ignore[valid-type]
        description="the locomotion law: 'paper' (Eq. (u_run) with the VEF) or 'front_rear' (control/front_rear.py)")
    controller: Literal[CONTROLLERS] = Field(  # type: ignore[valid-type]
        description="'protected' (the paper's laws with the governor, control/governor.py) or 'paper' (as published)")


def state_schema() -> dict:
    """The JSON Schema of the published state (by alias: the field is `schema`)."""
    return State.model_json_schema(by_alias=True)


__all__ = ["State", "state_schema", "STATE_SCHEMA_VERSION", "RiderCommand", "RemoteCommand", "PushCommand",
           "ResetCommand", "SupportCommand", "EmptyCommand"]
