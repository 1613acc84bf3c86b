"""World poses of the model's bodies and geoms from a state message, in numpy (no MuJoCo).

Follows MuJoCo's kinematics: a body's frame is its parent's frame composed
with its local (pos, quat), then each hinge rotates it about the joint's axis
through the joint's anchor; a free joint sets the pose from `base`.
"""

from __future__ import annotations

import math

import numpy as np

from control.rotations import quat_mul  # noqa: F401 (re-exported for the scene)

# Collision duplicates of visual geoms: every view (viser, Foxglove) leaves them out of sight.
HIDDEN = {"torso_collision", "lf_sole", "rf_sole", "lh_sole", "rh_sole"}


# Plain float arithmetic: these run ~100 times per frame at 60 Hz on 3- and 4-vectors,
# where numpy's per-call overhead (np.cross above all) would dominate.
def quat_rotate(q, v) -> np.ndarray:
    """v rotated by the unit quaternion q (w, x, y, z): v + 2 u x (u x v + w v)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = u x v + w v
    tx = y * vz - z * vy + w * vx
    ty = z * vx - x * vz + w * vy
    tz = x * vy - y * vx + w * vz
    return np.array([vx + 2.0 * (y * tz - z * ty), vy + 2.0 * (z * tx - x * tz), vz + 2.0 * (x * ty - y * tx)])


def axis_angle_quat(axis, angle: float) -> np.ndarray:
    ax, ay, az = axis
    n = math.sqrt(ax * ax + ay * ay + az * az)
    s = math.sin(angle / 2) / n
    return np.array([math.cos(angle / 2), ax * s, ay * s, az * s])


class Kinematics:
    """Precomputed tree of a `koraidon/model` message."""

    def __init__(self, model: dict) -> None:
        self.bodies = model["bodies"]
        self.geoms = model["geoms"]
        self.n = len(self.bodies)
        self._cache_key = None
        self._cache = None

    def body_poses(self, state: dict) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) positions and (n, 4) wxyz quaternions of every body in the world (cached per state)."""
        key = (state.get("seq"), state.get("t"), id(state))
        if key == self._cache_key:
            return self._cache
        self._cache = self._body_poses(state)
        self._cache_key = key
        return self._cache

    def _body_poses(self, state: dict) -> tuple[np.ndarray, np.ndarray]:
        pos = np.zeros((self.n, 3))
        quat = np.zeros((self.n, 4))
        quat[0] = [1.0, 0.0, 0.0, 0.0]
        joints = state.get("joints", {})
        for b in self.bodies[1:]:
            i, parent = b["id"], b["parent"]
            p = pos[parent] + quat_rotate(quat[parent], np.asarray(b["pos"]))
            q = quat_mul(quat[parent], np.asarray(b["quat_wxyz"]))
            for j in b["joints"]:
                if j["type"] == "free":
                    p = np.asarray(state["base"]["pos_m"], dtype=float)
                    q = np.asarray(state["base"]["quat_wxyz"], dtype=float)
                elif j["type"] == "hinge":
                    angle = float(joints.get(j["name"], 0.0))
                    anchor = p + quat_rotate(q, np.asarray(j["pos"]))
                    q_new = quat_mul(q, axis_angle_quat(j["axis"], angle))
                    # Rotating about the anchor: the body origin moves unless the anchor is the origin.
                    p = anchor + quat_rotate(q_new, -np.asarray(j["pos"]))
                    q = q_new
            pos[i], quat[i] = p, q / np.linalg.norm(q)
        return pos, quat

    def geom_poses(self, state: dict) -> tuple[np.ndarray, np.ndarray]:
        """(m, 3) positions and (m, 4) wxyz quaternions of every geom in the world."""
        bpos, bquat = self.body_poses(state)
        gpos = np.zeros((len(self.geoms), 3))
        gquat = np.zeros((len(self.geoms), 4))
        for k, g in enumerate(self.geoms):
            b = g["body"]
            gpos[k] = bpos[b] + quat_rotate(bquat[b], np.asarray(g["pos"]))
            gquat[k] = quat_mul(bquat[b], np.asarray(g["quat_wxyz"]))
        return gpos, gquat

    def center_of_mass(self, state: dict) -> np.ndarray:
        """Whole-robot CoM (every body but the world), m."""
        bpos, bquat = self.body_poses(state)
        total, acc = 0.0, np.zeros(3)
        for b in self.bodies[1:]:
            m = b.get("mass_kg", 0.0)
            acc += m * (bpos[b["id"]] + quat_rotate(bquat[b["id"]], np.asarray(b.get("ipos", [0, 0, 0]))))
            total += m
        return acc / total if total > 0 else acc
