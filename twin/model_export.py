"""The model's geometry and kinematic tree as JSON, for the `koraidon/model` queryable.

A viewer rebuilds every geom's world pose from this and the state's `base`
and `joints` alone (web_panels/kinematics.py), without MuJoCo or any file of
the twin's.
"""

from __future__ import annotations

import mujoco
import numpy as np

GEOM_TYPES = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane", int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule", int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder", int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}
MODEL_SCHEMA_VERSION = 1


def _rgba(model: mujoco.MjModel, g: int) -> list[float]:
    mat = model.geom_matid[g]
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
    return [float(x) for x in rgba]


def export_model(model: mujoco.MjModel) -> dict:
    """Bodies (tree, local pose, joints) and geoms (type, size, local pose, colour, group)."""
    bodies = []
    for b in range(model.nbody):
        joints = []
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            jt = int(model.jnt_type[j])
            joints.append({
                "name": model.joint(j).name,
                "type": {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_HINGE): "hinge"}.get(jt, "other"),
                "axis": [float(x) for x in model.jnt_axis[j]],
                "pos": [float(x) for x in model.jnt_pos[j]],
            })
        bodies.append({
            "id": b, "name": model.body(b).name, "parent": int(model.body_parentid[b]),
            "pos": [float(x) for x in model.body_pos[b]], "quat_wxyz": [float(x) for x in model.body_quat[b]],
            "joints": joints, "mass_kg": float(model.body_mass[b]),
            "ipos": [float(x) for x in model.body_ipos[b]],
        })
    geoms, meshes = [], {}
    for g in range(model.ngeom):
        gtype = GEOM_TYPES.get(int(model.geom_type[g]), "other")
        entry = {
            "id": g, "name": model.geom(g).name, "body": int(model.geom_bodyid[g]), "type": gtype,
            "size": [float(x) for x in model.geom_size[g]], "pos": [float(x) for x in model.geom_pos[g]],
            "quat_wxyz": [float(x) for x in model.geom_quat[g]], "rgba": _rgba(model, g), "group": int(model.geom_group[g]),
        }
        if gtype == "mesh":
            m = model.geom_dataid[g]
            va, vn = model.mesh_vertadr[m], model.mesh_vertnum[m]
            fa, fn = model.mesh_faceadr[m], model.mesh_facenum[m]
            name = model.mesh(m).name
            meshes[name] = {
                "vertices": np.asarray(model.mesh_vert[va:va + vn]).round(6).tolist(),
                "faces": np.asarray(model.mesh_face[fa:fa + fn]).tolist(),
            }
            entry["mesh"] = name
        geoms.append(entry)
    return {"schema": MODEL_SCHEMA_VERSION, "bodies": bodies, "geoms": geoms, "meshes": meshes}
