"""The virtual external force (VEF) loop with a minimal-order disturbance observer.

Paper Sec. IV-B.2 and Eq. (V_by_DOB); the paper's Fig. DOB is missing, so the
loop below is our design from its text (block diagram: docs/vef_loop.md):

- Disturbance observer, Eq. (V_by_DOB):
      V_by_DOB_dot = -K_DOB V_by_DOB - K_DOB (V_by_dot - V_by_model_dot),
      V_by_model_dot = omega^2 (P1y - P1yd) + (V_ox / L) V_ry.
  Implemented in its minimal-order form z = V_by_DOB + K_DOB V_by, so V_by is
  never differentiated: z_dot = -K_DOB (z - K_DOB V_by) + K_DOB V_by_model_dot.
  d_hat = -V_by_DOB is the disturbance acceleration on V_by (limbs, neck,
  rider, slope), low-passed at K_DOB.
- Internal model generating the desired state: the desired lateral velocity
  moves with the observed disturbance (the observer model in the internal
  model), and the virtual external force pulls it back to the regulated state:
      V_byd_dot = d_hat - K_VEF V_byd.
  With no disturbance d_hat -> 0 and V_byd -> 0, so the closed loop keeps the
  poles lambda1, lambda2, -omega of Eq. (K_P) and adds -K_DOB and -K_VEF
  (tests/test_control_vef.py). A sustained rider lean (or slope) is a constant
  disturbance: V_byd settles at d / K_VEF, the desired state adapts to the
  rider, and the rear steering stops fighting it (maneuverability).

A reading in which V_byd is pulled toward the *measured* V_by (V_byd_dot =
d_hat + K_VEF (V_by - V_byd)) removes the V_by feedback at low frequency and
leaves a real unstable pole (+1.2 rad/s for K_VEF = 0.5, omega = 3): we checked
it and did not use it (docs/vef_loop.md).
"""

from __future__ import annotations

import dataclasses

from control.arrays import namespace


def v_by_model_dot(omega_rps: float, p1y_m, p1yd_m, v_ox_mps, l_m: float, v_ry_mps):
    """V_by_model_dot = omega^2 (P1y - P1yd) + (V_ox/L) V_ry, m/s^2 (after Eq. (V_by_DOB))."""
    return omega_rps**2 * (p1y_m - p1yd_m) + (v_ox_mps / l_m) * v_ry_mps


@dataclasses.dataclass
class VirtualExternalForce:
    """State of the VEF loop (floats for one robot, arrays over a batch). Call reset() on entering locomotion."""

    k_dob_per_s: float
    k_vef_per_s: float
    z: float = 0.0  # minimal-order observer state, z = V_by_DOB + K_DOB V_by
    v_byd_mps: float = 0.0
    v_by_dob_mps2: float = 0.0

    def reset(self, v_by_mps, which=True) -> None:
        """Start with no disturbance estimate and no desired lateral velocity (the robots in `which`)."""
        xp = namespace(v_by_mps, which)
        self.z = xp.where(which, self.k_dob_per_s * v_by_mps, self.z)
        self.v_by_dob_mps2 = xp.where(which, 0.0, self.v_by_dob_mps2)
        self.v_byd_mps = xp.where(which, 0.0, self.v_byd_mps)

    def step(self, v_by_mps, model_dot_mps2, dt_s: float, which=True):
        """Advance by dt (semi-implicit Euler) and return V_byd, m/s. Paper Eq. (V_by_DOB).
        Only the robots in `which` advance."""
        xp = namespace(v_by_mps, which)
        k = self.k_dob_per_s
        dob = self.z - k * v_by_mps
        z_dot = -k * dob + k * model_dot_mps2
        z = self.z + z_dot * dt_s
        dob = z - k * v_by_mps
        d_hat = -dob
        v_byd_dot = d_hat - self.k_vef_per_s * self.v_byd_mps
        self.z = xp.where(which, z, self.z)
        self.v_by_dob_mps2 = xp.where(which, dob, self.v_by_dob_mps2)
        self.v_byd_mps = xp.where(which, self.v_byd_mps + v_byd_dot * dt_s, self.v_byd_mps)
        return self.v_byd_mps
