"""Build a compiled model variant: rider present or not, rider mass, terrain.

The MJCF in this folder is the single description of the robot; variants are
edits of it through ``mujoco.MjSpec`` so that nothing is written twice.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import mujoco

from twin import terrain as terrain_mod

# MuJoCo writes its warnings to MUJOCO_LOG.TXT in the working directory by default; the twin's
# warnings belong in its log (and tests must not write into the checkout).
_log = logging.getLogger("twin.mujoco")
mujoco.set_mju_user_warning(lambda msg: _log.warning("MuJoCo: %s", msg))

MODEL_DIR = Path(__file__).resolve().parent
SCENE_XML = MODEL_DIR / "scene.xml"

DEFAULT_RIDER_MASS_KG = 70.0
RIDER_MASS_RANGE_KG = (30.0, 150.0)
# The heaviest rider the protection covers (control/governor.py's disturbance set) and the
# campaign's riders are drawn up to.
HEAVIEST_RIDER_KG = 110.0
TERRAINS = ("flat", "cable_ramp", "cross_slope", "slope")  # inclined roads: twin/terrain.py
INERTIA_SCALE_RANGE = (0.5, 2.0)  # plant variation: every body's central inertia x this
COG_OFFSET_RANGE_M = (-0.10, 0.10)  # plant variation: the robot's CoG moved up (+) or down
BALLAST_KG = 40.0  # taken from the trunk and put above or below its centre to move the CoG

# Cable ramp of the paper's step-over test: 0.04 m high, 0.3 m deep, its front
# edge 5 m ahead of the start pose (the front wheel starts at x = 1.05 m).
CABLE_RAMP_HEIGHT_M = 0.04
CABLE_RAMP_DEPTH_M = 0.30
CABLE_RAMP_TOP_M = 0.10
CABLE_RAMP_WIDTH_M = 3.0
CABLE_RAMP_X_M = 5.0


def _rider_geoms(spec: mujoco.MjSpec) -> list:
    return [g for g in spec.geoms if g.name.startswith("rider_")]


def _cable_ramp_vertices() -> list[float]:
    """Trapezoidal prism across the path, centred on x = CABLE_RAMP_X_M."""
    half_d, half_t, half_w = CABLE_RAMP_DEPTH_M / 2, CABLE_RAMP_TOP_M / 2, CABLE_RAMP_WIDTH_M / 2
    h = CABLE_RAMP_HEIGHT_M
    verts = []
    for y in (-half_w, half_w):
        verts += [-half_d, y, 0.0, half_d, y, 0.0, half_t, y, h, -half_t, y, h]
    return verts


def load_spec(
    rider: bool = True,
    rider_mass_kg: float = DEFAULT_RIDER_MASS_KG,
    terrain: str = "flat",
    cog_height_offset_m: float = 0.0,
) -> mujoco.MjSpec:
    """Return an editable spec of the scene for the requested variant.

    `cog_height_offset_m` is a plant variation for robustness campaigns: BALLAST_KG of the
    trunk's mass moves to an invisible, non-colliding ballast placed so that the whole
    robot's CoG (rider included) rises by that much; the total mass is unchanged.

    Raises:
        ValueError: on an unknown terrain or a rider mass outside RIDER_MASS_RANGE_KG.
    """
    if terrain not in TERRAINS:
        raise ValueError(f"terrain must be one of {TERRAINS}, got {terrain!r}")
    if not (math.isfinite(rider_mass_kg) and RIDER_MASS_RANGE_KG[0] <= rider_mass_kg <= RIDER_MASS_RANGE_KG[1]):
        raise ValueError(f"rider_mass_kg must be in {RIDER_MASS_RANGE_KG} kg, got {rider_mass_kg!r}")
    if not (math.isfinite(cog_height_offset_m) and COG_OFFSET_RANGE_M[0] <= cog_height_offset_m <= COG_OFFSET_RANGE_M[1]):
        raise ValueError(f"cog_height_offset_m must be in {COG_OFFSET_RANGE_M} m, got {cog_height_offset_m!r}")
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    if rider:
        geoms = _rider_geoms(spec)
        scale = rider_mass_kg / sum(g.mass for g in geoms)
        for g in geoms:
            g.mass = g.mass * scale
    else:
        lean_qadr = _rider_lean_index(spec)
        spec.delete(spec.sensor("rider_lean_pos"))
        spec.delete(spec.actuator("rider_lean"))
        spec.delete(spec.body("rider"))
        for key in spec.keys:
            qpos = list(key.qpos)
            ctrl = list(key.ctrl)
            key.qpos = qpos[:lean_qadr] + qpos[lean_qadr + 1:]
            key.ctrl = ctrl[:-1]  # rider_lean is the last actuator
    if cog_height_offset_m:
        total = float(sum(spec.compile().body_mass))
        trunk = spec.geom("torso")
        trunk.mass = trunk.mass - BALLAST_KG
        spec.body("torso").add_geom(
            name="cog_ballast", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0], mass=BALLAST_KG,
            pos=[float(trunk.pos[0]), float(trunk.pos[1]), float(trunk.pos[2]) + cog_height_offset_m * total / BALLAST_KG],
            contype=0, conaffinity=0, group=5,
        )
    if terrain == "cable_ramp":
        spec.add_mesh(name="cable_ramp", uservert=_cable_ramp_vertices())
        spec.worldbody.add_geom(
            name="cable_ramp",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname="cable_ramp",
            pos=[CABLE_RAMP_X_M, 0.0, 0.0],
            contype=1,
            conaffinity=2,
            rgba=[0.9, 0.8, 0.1, 1.0],
        )
    return spec


def _rider_lean_index(spec: mujoco.MjSpec) -> int:
    """qpos address of rider_lean in the full model (it is the last joint)."""
    model = spec.compile()
    return int(model.joint("rider_lean").qposadr[0])


def load_model(
    rider: bool = True,
    rider_mass_kg: float = DEFAULT_RIDER_MASS_KG,
    terrain: str = "flat",
    cog_height_offset_m: float = 0.0,
    inertia_scale: float = 1.0,
    terrain_angle_rad: float | None = None,
) -> mujoco.MjModel:
    """Compile the scene variant. See load_spec for the other arguments.

    `inertia_scale` (plant variation, INERTIA_SCALE_RANGE): every body's central inertia is
    multiplied by it after compiling, masses and CoMs unchanged, and MuJoCo's derived constants
    are recomputed (mj_setConst). The robot's roll inertia about the ground then changes by less
    than the factor: most of it is m d^2 about the contact line (twin/README.md gives the figure).
    """
    if not (math.isfinite(inertia_scale) and INERTIA_SCALE_RANGE[0] <= inertia_scale <= INERTIA_SCALE_RANGE[1]):
        raise ValueError(f"inertia_scale must be in {INERTIA_SCALE_RANGE}, got {inertia_scale!r}")
    model = load_spec(rider=rider, rider_mass_kg=rider_mass_kg, terrain=terrain, cog_height_offset_m=cog_height_offset_m).compile()
    if inertia_scale != 1.0:
        model.body_inertia[1:] *= inertia_scale
        mujoco.mj_setConst(model, mujoco.MjData(model))
    if terrain in terrain_mod.INCLINED:  # the road tilted: gravity tilted in the road's frame
        angle = terrain_mod.DEFAULT_ANGLE_RAD[terrain] if terrain_angle_rad is None else terrain_angle_rad
        if not (math.isfinite(angle) and abs(angle) <= terrain_mod.ANGLE_MAX_RAD):
            raise ValueError(f"terrain_angle_rad must be within +-{terrain_mod.ANGLE_MAX_RAD} rad, got {angle!r}")
        model.opt.gravity[:] = terrain_mod.gravity(terrain, angle)
    elif terrain_angle_rad not in (None, 0.0):
        raise ValueError(f"terrain_angle_rad is for {terrain_mod.INCLINED}, not {terrain!r}")
    return model

