"""Resolved-rate inverse kinematics of the sagittal limbs by Levenberg-Marquardt.

Sugihara, "Solvability-unconcerned inverse kinematics by the Levenberg-Marquardt
method", IEEE T-RO 2011 [Sugihara2011], as the paper cites (ref. sugihara_IK):

    dq = (J^T W_E J + W_N)^-1 J^T W_E e,   W_N = E I + wbar_n I,   E = 1/2 e^T W_E e.

The damping E grows with the error, so an unreachable target converges to the
nearest reachable pose instead of diverging; joint limits are enforced by
projection after each step.
"""

from __future__ import annotations

import math

import numpy as np

from control.config import PlanarChain


def _rot(angle_rad: float, v: np.ndarray) -> np.ndarray:
    """Rotate a sagittal (x, z) vector about +y (MuJoCo hinge convention)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1]])


def forward_kinematics(chain: PlanarChain, q_rad: np.ndarray) -> tuple[np.ndarray, float]:
    """P_a position (x, z) and the last link's pitch (sum of joint angles)."""
    p = np.zeros(2)
    angle = 0.0
    for qi, link in zip(q_rad, chain.links_m):
        angle += qi
        p = p + _rot(angle, np.asarray(link, dtype=float))
    return p, angle


def jacobian(chain: PlanarChain, q_rad: np.ndarray) -> np.ndarray:
    """3 x n Jacobian of (x, z, pitch) with respect to q."""
    n = len(q_rad)
    points = [np.zeros(2)]
    angle = 0.0
    for qi, link in zip(q_rad, chain.links_m):
        angle += qi
        points.append(points[-1] + _rot(angle, np.asarray(link, dtype=float)))
    tip = points[-1]
    jac = np.zeros((3, n))
    for i in range(n):
        r = tip - points[i]
        # d/dq of R_y(q) r at q: (x, z) -> (z, -x)
        jac[0, i] = r[1]
        jac[1, i] = -r[0]
        jac[2, i] = 1.0
    return jac


class LevenbergMarquardtIK:
    """Resolved-rate IK for one limb: position (2 joints) or position + sole pitch (3).

    Args:
        chain: the limb.
        track_pitch: forelimbs track the sole pitch theta_yd as well.
        w_e: task weights W_E (diagonal: x, z, pitch).
        wbar_n: the bias wbar_n of Sugihara's damping (small, keeps W_N > 0).
    """

    def __init__(self, chain: PlanarChain, track_pitch: bool, w_e=(1.0, 1.0, 0.05), wbar_n: float = 1e-4):
        self.chain = chain
        self.track_pitch = track_pitch
        rows = 3 if track_pitch else 2
        self.w_e = np.diag(np.asarray(w_e[:rows], dtype=float))
        self.wbar_n = wbar_n
        self.lower = np.asarray(chain.lower_rad, dtype=float)
        self.upper = np.asarray(chain.upper_rad, dtype=float)

    def error(self, q_rad: np.ndarray, target_xz_m, target_pitch_rad: float = 0.0) -> np.ndarray:
        p, pitch = forward_kinematics(self.chain, q_rad)
        e = [target_xz_m[0] - p[0], target_xz_m[1] - p[1]]
        if self.track_pitch:
            e.append(target_pitch_rad - pitch)
        return np.asarray(e)

    def step(self, q_rad: np.ndarray, target_xz_m, target_pitch_rad: float = 0.0) -> np.ndarray:
        """One LM step: returns the joint displacement dq (rad) [Sugihara2011, Eq. (LM)]."""
        e = self.error(q_rad, target_xz_m, target_pitch_rad)
        jac = jacobian(self.chain, q_rad)[: len(e)]
        energy = 0.5 * float(e @ self.w_e @ e)  # E = 1/2 e^T W_E e
        w_n = (energy + self.wbar_n) * np.eye(len(q_rad))  # W_N = E I + wbar_n I
        lhs = jac.T @ self.w_e @ jac + w_n
        return np.linalg.solve(lhs, jac.T @ self.w_e @ e)

    def solve(self, q0_rad: np.ndarray, target_xz_m, target_pitch_rad: float = 0.0, iterations: int = 3) -> np.ndarray:
        """Warm-started iterations, each projected onto the joint limits; never NaN."""
        q = np.clip(np.asarray(q0_rad, dtype=float), self.lower, self.upper)
        if not (np.all(np.isfinite(target_xz_m)) and math.isfinite(target_pitch_rad)):
            return q
        for _ in range(iterations):
            dq = self.step(q, target_xz_m, target_pitch_rad)
            if not np.all(np.isfinite(dq)):
                break
            q = np.clip(q + dq, self.lower, self.upper)
        return q
