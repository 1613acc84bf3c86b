"""World poses of the model's bodies and geoms from a state message, in numpy (no MuJoCo).

Follows MuJoCo's kinematics: a body's frame is its parent's frame composed
with its local (pos, quat), then each hinge rotates it about the joint's axis
through the joint's anchor; a free joint sets the pose from `base`.
"""

from __future__ import annotations

import numpy as np


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def axis_angle_quat(axis: np.ndarray, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * a])


class Kinematics:
    """Precomputed tree of a `koraidon/model` message."""

    def __init__(self, model: dict) -> None:
        self.bodies = model["bodies"]
        self.geoms = model["geoms"]
        self.n = len(self.bodies)

    def body_poses(self, state: dict) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) positions and (n, 4) wxyz quaternions of every body in the world."""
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
