"""Resolved-rate inverse kinematics of the sagittal limbs by Levenberg-Marquardt.

Sugihara, "Solvability-unconcerned inverse kinematics by the Levenberg-Marquardt
method", IEEE T-RO 2011 [Sugihara2011], as the paper cites (ref. sugihara_IK):

    dq = (J^T W_E J + W_N)^-1 J^T W_E e,   W_N = E I + wbar_n I,   E = 1/2 e^T W_E e.

The damping E grows with the error, so an unreachable target converges to the
nearest reachable pose instead of diverging; joint limits are enforced by
projection after each step. Joint angles are floats (one robot) or arrays over N robots
(control/arrays.py); a pose is a list of them, root to foot.
"""

from __future__ import annotations

import numpy as np

from control.arrays import namespace
from control.config import PlanarChain


def _points(chain: PlanarChain, q_rad) -> tuple[list, float]:
    """Joint positions (x, z) from the root, the tip last, and the tip's pitch."""
    xp = namespace(q_rad[0])
    x = z = angle = 0.0
    pts = [(0.0, 0.0)]
    for qi, (lx, lz) in zip(q_rad, chain.links_m):
        angle = angle + qi
        c, s = xp.cos(angle), xp.sin(angle)
        # Rotation about +y (MuJoCo hinge convention): (x, z) -> (c x + s z, -s x + c z)
        x = x + (c * lx + s * lz)
        z = z + (-s * lx + c * lz)
        pts.append((x, z))
    return pts, angle


def forward_kinematics(chain: PlanarChain, q_rad) -> tuple[np.ndarray, float]:
    """P_a position (x, z) and the last link's pitch (sum of joint angles)."""
    pts, angle = _points(chain, list(q_rad))
    return np.array(pts[-1]), angle


def jacobian(chain: PlanarChain, q_rad) -> np.ndarray:
    """3 x n Jacobian of (x, z, pitch) with respect to q: d/dq_i of R_y(q) r is (r_z, -r_x) for r = tip - joint_i."""
    pts, _ = _points(chain, list(q_rad))
    tx, tz = pts[-1]
    n = len(pts) - 1
    return np.array([[tz - pts[i][1] for i in range(n)], [-(tx - pts[i][0]) for i in range(n)], [1.0] * n])


class LevenbergMarquardtIK:
    """Resolved-rate IK for one limb: position (2 joints) or position + sole pitch (3 joints).

    Args:
        chain: the limb.
        track_pitch: forelimbs track the sole pitch theta_yd as well.
        w_e: task weights W_E (diagonal: x, z, pitch).
        wbar_n: the bias wbar_n of Sugihara's damping (small, keeps W_N > 0).
    """

    def __init__(self, chain: PlanarChain, track_pitch: bool, w_e=(1.0, 1.0, 0.05), wbar_n: float = 1e-4):
        if len(chain.links_m) != (3 if track_pitch else 2):
            raise ValueError(f"the step is written out for 3 joints tracking pitch or 2 without, got {len(chain.links_m)}")
        self.chain = chain
        self.track_pitch = track_pitch
        self.rows = 3 if track_pitch else 2
        self._w = [float(w) for w in w_e[: self.rows]]
        self.w_e = np.diag(self._w)
        self.wbar_n = wbar_n
        self.lower = np.asarray(chain.lower_rad, dtype=float)
        self.upper = np.asarray(chain.upper_rad, dtype=float)
        self._lo = list(chain.lower_rad)
        self._hi = list(chain.upper_rad)

    def error(self, q_rad, target_xz_m, target_pitch_rad: float = 0.0) -> np.ndarray:
        pts, angle = _points(self.chain, list(q_rad))
        e = [target_xz_m[0] - pts[-1][0], target_xz_m[1] - pts[-1][1]]
        if self.track_pitch:
            e.append(target_pitch_rad - angle)
        return np.array(e)

    def _step(self, q: list, target_xz_m, target_pitch_rad) -> list:
        """dq of Sugihara's step, written out for the 2- and 3-joint limbs (numpy's call cost would
        dominate a 2x2 or 3x3 system); the 3x3 system by Cramer's rule."""
        xp = namespace(q[0])
        links = self.chain.links_m
        w0, w1 = self._w[0], self._w[1]
        a = x = z = 0.0
        jx, jz = [], []
        for qi, (lx, lz) in zip(q, links):
            jx.append(x)
            jz.append(z)
            a = a + qi
            c, s = xp.cos(a), xp.sin(a)
            x = x + (c * lx + s * lz)
            z = z + (-s * lx + c * lz)
        ex, ez = target_xz_m[0] - x, target_xz_m[1] - z
        rx = [z - v for v in jz]  # d x / d q_i
        rz = [v - x for v in jx]  # d z / d q_i
        if self.track_pitch:
            w2 = self._w[2]
            ep = target_pitch_rad - a
            d = 0.5 * (w0 * ex * ex + w1 * ez * ez + w2 * ep * ep) + self.wbar_n  # W_N = E I + wbar_n I
            x0, x1, x2 = rx
            z0, z1, z2 = rz
            a00 = w0 * x0 * x0 + w1 * z0 * z0 + w2 + d
            a01 = w0 * x0 * x1 + w1 * z0 * z1 + w2
            a02 = w0 * x0 * x2 + w1 * z0 * z2 + w2
            a11 = w0 * x1 * x1 + w1 * z1 * z1 + w2 + d
            a12 = w0 * x1 * x2 + w1 * z1 * z2 + w2
            a22 = w0 * x2 * x2 + w1 * z2 * z2 + w2 + d
            b0 = w0 * x0 * ex + w1 * z0 * ez + w2 * ep
            b1 = w0 * x1 * ex + w1 * z1 * ez + w2 * ep
            b2 = w0 * x2 * ex + w1 * z2 * ez + w2 * ep
            c00 = a11 * a22 - a12 * a12
            c01 = a02 * a12 - a01 * a22
            c02 = a01 * a12 - a02 * a11
            det = a00 * c00 + a01 * c01 + a02 * c02
            c11 = a00 * a22 - a02 * a02
            c12 = a01 * a02 - a00 * a12
            c22 = a00 * a11 - a01 * a01
            return [(c00 * b0 + c01 * b1 + c02 * b2) / det, (c01 * b0 + c11 * b1 + c12 * b2) / det,
                    (c02 * b0 + c12 * b1 + c22 * b2) / det]
        d = 0.5 * (w0 * ex * ex + w1 * ez * ez) + self.wbar_n
        m00 = w0 * rx[0] * rx[0] + w1 * rz[0] * rz[0] + d
        m01 = w0 * rx[0] * rx[1] + w1 * rz[0] * rz[1]
        m11 = w0 * rx[1] * rx[1] + w1 * rz[1] * rz[1] + d
        b0 = w0 * rx[0] * ex + w1 * rz[0] * ez
        b1 = w0 * rx[1] * ex + w1 * rz[1] * ez
        det = m00 * m11 - m01 * m01
        return [(m11 * b0 - m01 * b1) / det, (m00 * b1 - m01 * b0) / det]

    def step(self, q_rad, target_xz_m, target_pitch_rad: float = 0.0) -> np.ndarray:
        """One LM step: dq = (J^T W_E J + W_N)^-1 J^T W_E e [Sugihara2011], rad."""
        return np.array(self._step([float(v) for v in q_rad], target_xz_m, target_pitch_rad))

    def solve(self, q0_rad, target_xz_m, target_pitch_rad: float = 0.0, iterations: int = 3) -> np.ndarray:
        """Warm-started iterations, each projected onto the joint limits; never NaN."""
        return np.array(self.solve_list([float(v) for v in q0_rad], target_xz_m, target_pitch_rad, iterations))

    def solve_list(self, q0_rad: list, target_xz_m, target_pitch_rad=0.0, iterations: int = 3) -> list:
        """`solve` on and to a list of joint values (floats, or arrays over a batch). A non-finite
        target leaves the pose as it was; a non-finite step ends that pose's iterations."""
        xp = namespace(q0_rad[0])
        lo, hi = self._lo, self._hi
        q = [xp.clip(v, a, b) for v, a, b in zip(q0_rad, lo, hi)]
        live = xp.isfinite(target_xz_m[0]) & xp.isfinite(target_xz_m[1]) & xp.isfinite(target_pitch_rad)
        for _ in range(iterations):
            if not xp.any(live):
                break
            dq = self._step(q, target_xz_m, target_pitch_rad)
            for v in dq:
                live = live & xp.isfinite(v)
            q = [xp.where(live, xp.clip(v + dv, a, b), v) for v, dv, a, b in zip(q, dq, lo, hi)]
        return q
