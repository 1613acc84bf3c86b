"""The road's tilt from the IMU: the cross slope the outriggers see (ours; the paper is silent).

The attitude estimator (control/attitude.py) measures the body against gravity, but the outriggers
touch the road: on a road tilted across the robot by c, the downhill outrigger is c nearer than
the gravity roll says (docs/governor.md, "The road's tilt"). Nothing measures the road directly,
but the pitch does: the chassis stands on two wheels, so its pitch against the road is fixed,
and the pitch against gravity is that plus the road's slope along the heading. As the robot
turns, the pitch sweeps the slope in every direction, and the road's gradient follows.

Model (a road plane, slowly changing; psi the heading integrated from the gyro, ZYX):

    pitch = p0 - (s_x cos psi + s_y sin psi) + noise        (what the estimator measures)
    c     = -s_x sin psi + s_y cos psi                      (the cross tilt: gravity roll of a
                                                             body upright on the road)

with theta = [p0, s_x, s_y] (the body's own pitch on the road, the road's gradient in the
heading's frame at start) estimated by a Kalman filter: a random walk on theta, one pitch sample
per update. The heading's start is arbitrary (the filter works in its own frame) and a gyro bias
turns the frame slowly, which the walk absorbs.

The governor takes off only the part of c the filter is sure of, |c| less one posterior standard
deviation (`bound_tilt_rad`, 0 when that is negative): before the robot has turned, the gradient
across the start heading is unobserved, c's deviation is the prior's and nothing is taken off (the
governor behaves as on the flat); after a slight heading change in a hard turn, when a pitch
error of a few mrad could read as a slope, little is. A tilt taken off wrongly would move the roll
bound toward the outrigger on the other side.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from control.config import RoadConfig


@dataclasses.dataclass
class RoadTilt:
    """The road-tilt filter of the module docstring: the road under Table I's outrigger angle (the
    outriggers touch at |phi_b - c| = 0.088 rad). `cross_tilt_rad` is c, `cross_tilt_std_rad` its
    posterior standard deviation, `bound_tilt_rad` the part the governor takes off, `heading_rad` psi."""

    cfg: RoadConfig = RoadConfig()
    heading_rad: float = 0.0
    cross_tilt_rad: float = 0.0
    cross_tilt_std_rad: float = 0.0
    bound_tilt_rad: float = 0.0
    _since_s: float = 0.0

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        c = self.cfg
        self.heading_rad, self.cross_tilt_rad, self.bound_tilt_rad, self._since_s = 0.0, 0.0, 0.0, 0.0
        self.theta = np.zeros(3)
        self.cov = np.diag([c.pitch_prior_rad**2, c.tilt_prior_rad**2, c.tilt_prior_rad**2])
        self.cross_tilt_std_rad = c.tilt_prior_rad

    def step(self, yaw_rate_rps: float, pitch_rad: float | None, dt_s: float) -> float:
        """One tick: the heading from the yaw rate (the estimate's, ZYX Euler rates of the gyro); every
        update_s a pitch sample (None: the pitch does not measure the road now, the heading only).
        Returns the tilt the governor takes off, rad (its roll bound, Table I's outrigger angle
        against the road)."""
        self.heading_rad += yaw_rate_rps * dt_s
        self._since_s += dt_s
        if pitch_rad is None or self._since_s + 1e-9 < self.cfg.update_s:
            return self.bound_tilt_rad
        dt, self._since_s = self._since_s, 0.0
        self._update(pitch_rad, dt)
        return self.bound_tilt_rad

    def _update(self, pitch_rad: float, dt_s: float) -> None:
        """The Kalman filter's predict (the walk) and correct (the pitch sample) of the module's model."""
        c = self.cfg
        # The walk, sized so that a steadily sampled component remembers about memory_s: a gain of
        # update_s / memory_s per sample is a walk of R (update_s / memory_s)^2 per sample.
        q = c.pitch_noise_rad**2 * c.update_s * dt_s / c.memory_s**2
        self.cov = self.cov + np.eye(3) * q
        cp, sp = math.cos(self.heading_rad), math.sin(self.heading_rad)
        h = np.array([1.0, -cp, -sp])
        ph = self.cov @ h
        gain = ph / (h @ ph + c.pitch_noise_rad**2)
        self.theta = self.theta + gain * (pitch_rad - h @ self.theta)
        self.cov = self.cov - np.outer(gain, ph)
        g = np.array([0.0, -sp, cp])  # c = g . theta
        self.cross_tilt_rad = float(g @ self.theta)
        self.cross_tilt_std_rad = float(math.sqrt(max(0.0, g @ self.cov @ g)))
        sure = max(0.0, abs(self.cross_tilt_rad) - self.cross_tilt_std_rad)
        self.bound_tilt_rad = math.copysign(sure, self.cross_tilt_rad)
