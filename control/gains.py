"""Live gain tuning (ours, issue 13): which gains, the stability check, and the bumpless change.

An engineer moves the poles and watches. Tunable, by the names the API uses:

    locomotion_poles  [lambda1, lambda2] of Eq. (K_P) (lambda3 = -omega stays)
    k_dob, k_vef      the observer and VEF gains of Eq. (V_by_DOB)
    standstill_pole   the DCM pole of Eq. (u_DCM): K_xi = omega (omega - pole)
    envelope_margin   the governor's roll bound as a fraction of the outrigger angle (control/governor.py)

A request is checked before it takes effect: the closed loop of Eq. (state_eq_run) with Eq.
(u_run), the gains of Eq. (K_P) and the VEF loop as implemented (envelope.closed_loop, with
delta_f fed forward as the controller does) must have eigenvalues with negative real parts at
every speed in 0-2.2 m/s (the locomotion law's range); the standstill pole must be negative.
An accepted change is bumpless: the gains move linearly from the old to the new values over
`ramp_s` (the VEF's integrator and every other state are kept); poles interpolated between two
stable sets stay negative, and the check is repeated on the ramp's end point only.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from control.config import ControlConfig
from control.closed_loop import closed_loop

TUNABLE = ("locomotion_poles", "k_dob", "k_vef", "standstill_pole", "envelope_margin")
CHECK_SPEEDS_MPS = tuple(np.linspace(0.0, 2.2, 23))  # the locomotion law's speed range, 0.1 m/s apart
RAMP_S = 1.0


class UnstableGains(ValueError):
    """A request whose closed loop is not stable; the message names the speed and the eigenvalue."""


@dataclasses.dataclass(frozen=True)
class Gains:
    locomotion_poles: tuple[float, float]
    k_dob: float
    k_vef: float
    standstill_pole: float
    envelope_margin: float

    @classmethod
    def from_config(cls, c: ControlConfig) -> "Gains":
        b = c.balance
        return cls((b.lambda1, b.lambda2), b.k_dob_per_s, b.k_vef_per_s, b.standstill_dcm_pole, c.governor.roll_limit_fraction)

    def replace(self, **changes) -> "Gains":
        unknown = set(changes) - set(TUNABLE)
        if unknown:
            raise ValueError(f"unknown gain(s) {sorted(unknown)}; tunable: {list(TUNABLE)}")
        if "locomotion_poles" in changes:
            changes["locomotion_poles"] = tuple(float(x) for x in changes["locomotion_poles"])
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return {"locomotion_poles": list(self.locomotion_poles), "k_dob": self.k_dob, "k_vef": self.k_vef,
                "standstill_pole": self.standstill_pole, "envelope_margin": self.envelope_margin}

    def blend(self, other: "Gains", w: float) -> "Gains":
        """(1 - w) self + w other, field by field."""
        mix = lambda a, b: (1.0 - w) * a + w * b  # noqa: E731
        return Gains(tuple(mix(a, b) for a, b in zip(self.locomotion_poles, other.locomotion_poles)),
                     mix(self.k_dob, other.k_dob), mix(self.k_vef, other.k_vef),
                     mix(self.standstill_pole, other.standstill_pole), mix(self.envelope_margin, other.envelope_margin))


def check_stable(g: Gains, omega_rps: float, l_m: float, l_f_m: float) -> float:
    """Raise UnstableGains unless every closed-loop eigenvalue has a negative real part at every
    speed of CHECK_SPEEDS_MPS (and the standstill pole is negative). Returns the largest real part."""
    l1, l2 = g.locomotion_poles
    if not all(math.isfinite(x) for x in (l1, l2, g.k_dob, g.k_vef, g.standstill_pole, g.envelope_margin)):
        raise UnstableGains("gains must be finite")
    if g.standstill_pole >= 0.0:
        raise UnstableGains(f"standstill_pole {g.standstill_pole:g} is not negative: the DCM of Eq. (u_DCM) diverges")
    if not 0.0 < g.envelope_margin < 1.0:
        raise UnstableGains(f"envelope_margin {g.envelope_margin:g} must be in (0, 1): a fraction of the outrigger angle")
    worst = -math.inf
    for v in CHECK_SPEEDS_MPS:
        a, _ = closed_loop(omega_rps, float(v), l_m, l_f_m, l1, l2, g.k_dob, g.k_vef, vef=True, delta_f_feedforward=True)
        eig = np.linalg.eigvals(a)
        k = int(np.argmax(eig.real))
        worst = max(worst, float(eig[k].real))
        if eig[k].real >= 0.0:
            raise UnstableGains(f"unstable at V_ox = {v:.1f} m/s: closed-loop eigenvalue {eig[k].real:+.3f}"
                                f"{eig[k].imag:+.3f}j 1/s (Eq. (state_eq_run) with the VEF loop)")
    return worst


class GainSchedule:
    """The gains in effect, and the ramp toward a newly accepted set."""

    def __init__(self, initial: Gains, ramp_s: float = RAMP_S) -> None:
        self.default = initial
        self.start = self.target = self.current = initial
        self.ramp_s, self.elapsed_s = ramp_s, ramp_s

    def set_target(self, target: Gains) -> None:
        self.start, self.target, self.elapsed_s = self.current, target, 0.0

    def step(self, dt_s: float) -> Gains:
        if self.elapsed_s < self.ramp_s:
            self.elapsed_s = min(self.ramp_s, self.elapsed_s + dt_s)
            self.current = self.start.blend(self.target, self.elapsed_s / self.ramp_s)
        return self.current
