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

Over a batch (control/arrays.py) every robot keeps its own filter: the heading, the tilt and the
clock are floats for one robot or arrays over N, the filter's mean and covariance (N, 3) and
(N, 3, 3) arrays, their products written out term by term (the same bits in any batch).

The governor takes off only the part of c the filter is sure of, |c| less one posterior standard
deviation (`bound_tilt_rad`, 0 when that is negative): before the robot has turned, the gradient
across the start heading is unobserved, c's deviation is the prior's and nothing is taken off (the
governor behaves as on the flat); after a slight heading change in a hard turn, when a pitch
error of a few mrad could read as a slope, little is. A tilt taken off wrongly would move the roll
bound toward the outrigger on the other side.
"""

from __future__ import annotations

import math

import numpy as np

from control.arrays import batch_namespace, namespace
from control.config import RoadConfig


class RoadTilt:
    """The road-tilt filter of the module docstring: the road under Table I's outrigger angle (the
    outriggers touch at |phi_b - c| = 0.088 rad). `cross_tilt_rad` is c, `cross_tilt_std_rad` its
    posterior standard deviation, `bound_tilt_rad` the part the governor takes off, `heading_rad` psi."""

    def __init__(self, cfg: RoadConfig = RoadConfig(), n: int | None = None) -> None:
        self.cfg, self.n = cfg, n
        self.reset()

    def reset(self) -> None:
        c, n = self.cfg, self.n
        xp = batch_namespace(n)
        self.heading_rad, self.cross_tilt_rad, self.bound_tilt_rad = xp.full(n, 0.0), xp.full(n, 0.0), xp.full(n, 0.0)
        self._since_s = xp.full(n, 0.0)
        self.theta = np.zeros((1 if n is None else n, 3))
        self.cov = np.repeat(np.diag([c.pitch_prior_rad**2, c.tilt_prior_rad**2, c.tilt_prior_rad**2])[None], len(self.theta), axis=0)
        self.cross_tilt_std_rad = xp.full(n, c.tilt_prior_rad)

    def step(self, yaw_rate_rps, pitch_rad, dt_s: float, which=True, measures=True):
        """One tick for the robots in `which`: the heading from the yaw rate (the estimate's, ZYX Euler
        rates of the gyro); every update_s a pitch sample (None, or `measures` False: the pitch does
        not measure the road now, the heading only). Returns the tilt the governor takes off, rad (its
        roll bound, Table I's outrigger angle against the road)."""
        xp = namespace(yaw_rate_rps, pitch_rad, which, measures)
        self.heading_rad = xp.where(which, self.heading_rad + yaw_rate_rps * dt_s, self.heading_rad)
        self._since_s = xp.where(which, self._since_s + dt_s, self._since_s)
        if pitch_rad is None:
            return self.bound_tilt_rad
        due = which & measures & (self._since_s + 1e-9 >= self.cfg.update_s)
        if xp.any(due):
            self._update(pitch_rad, self._since_s, due)
            self._since_s = xp.where(due, 0.0, self._since_s)
        return self.bound_tilt_rad

    def _update(self, pitch_rad, dt_s, due) -> None:
        """The Kalman filter's predict (the walk) and correct (the pitch sample) of the module's model,
        for the robots `due`."""
        c = self.cfg
        lone = self.n is None
        col = (lambda v: np.array([v])) if lone else (lambda v: v)  # a lone robot's floats as a batch of one
        heading, pitch, dt, w = col(self.heading_rad), col(pitch_rad), col(dt_s), col(due)
        # The walk, sized so that a steadily sampled component remembers about memory_s: a gain of
        # update_s / memory_s per sample is a walk of R (update_s / memory_s)^2 per sample.
        q = c.pitch_noise_rad**2 * c.update_s * dt / c.memory_s**2
        cov = self.cov + np.eye(3) * q[:, None, None]
        cp, sp = np.cos(heading), np.sin(heading)
        h = (1.0, -cp, -sp)
        ph = cov[:, :, 0] * h[0] + cov[:, :, 1] * h[1][:, None] + cov[:, :, 2] * h[2][:, None]  # cov h
        hph = ph[:, 0] * h[0] + ph[:, 1] * h[1] + ph[:, 2] * h[2]
        gain = ph / (hph + c.pitch_noise_rad**2)[:, None]
        th = self.theta
        theta = th + gain * (pitch - (th[:, 0] * h[0] + th[:, 1] * h[1] + th[:, 2] * h[2]))[:, None]
        cov = cov - gain[:, :, None] * ph[:, None, :]
        self.theta = np.where(w[:, None], theta, self.theta)
        self.cov = np.where(w[:, None, None], cov, self.cov)
        # c = g . theta with g = (0, -sin psi, cos psi)
        th, cv = self.theta, self.cov
        cross = -sp * th[:, 1] + cp * th[:, 2]
        var = -sp * (cv[:, 1, 1] * -sp + cv[:, 1, 2] * cp) + cp * (cv[:, 2, 1] * -sp + cv[:, 2, 2] * cp)
        std = np.sqrt(np.maximum(0.0, var))
        bound = np.copysign(np.maximum(0.0, np.abs(cross) - std), cross)
        out = (lambda a: float(a[0])) if lone else (lambda a: a)
        self.cross_tilt_rad = out(np.where(w, cross, col(self.cross_tilt_rad)))
        self.cross_tilt_std_rad = out(np.where(w, std, col(self.cross_tilt_std_rad)))
        self.bound_tilt_rad = out(np.where(w, bound, col(self.bound_tilt_rad)))
