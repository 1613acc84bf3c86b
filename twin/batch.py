"""N MuJoCo plants stepped together in C threads: the physics half of a batch of robots.

Each plant keeps its own `MjModel` (its rider mass, CoG, terrain) and its own `MjData`; a
persistent thread pool steps disjoint slices of them, and `mujoco.mj_step` releases the GIL, so
the slices run in parallel on the cores. No thread touches another plant's data and no state is
copied between calls, so a plant in a batch goes through exactly the floating-point operations it
goes through stepped alone: its states are bit-identical, whatever the batch size or the thread
scheduling (tests/test_batch.py). Measured against `mujoco.rollout` in docs/PERFORMANCE.md
("Batched physics"): within 20 % of its speed, and rollout is not exact (no warm start carried).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np

MIN_PER_THREAD = 4  # below about this many plants a slice costs more to dispatch than it saves (bench physics)


class PlantBatch:
    """Step N plants with held controls, in slices on a thread pool.

    Args:
        models: one `MjModel` per plant (any sizes; they need not match).
        datas: their `MjData` (created at the `home` keyframe when None).
        threads: the pool's size (default: the cores); fewer when the batch is small.
        min_per_thread: the fewest plants a thread gets (1: one thread per plant up to `threads`).
    """

    def __init__(self, models, datas=None, threads: int | None = None, min_per_thread: int = MIN_PER_THREAD) -> None:
        self.models = list(models)
        if datas is None:
            datas = []
            for m in self.models:
                d = mujoco.MjData(m)
                mujoco.mj_resetDataKeyframe(m, d, m.keyframe("home").id)
                datas.append(d)
        if len(datas) != len(self.models):
            raise ValueError(f"{len(self.models)} models but {len(datas)} data")
        self.datas = list(datas)
        n = len(self.models)
        want = threads or os.cpu_count() or 1
        self.threads = max(1, min(want, n // max(1, min_per_thread)))
        self._slices = [range(j, n, self.threads) for j in range(self.threads)]
        self._pool = ThreadPoolExecutor(self.threads, thread_name_prefix="plants") if self.threads > 1 else None

    def __len__(self) -> int:
        return len(self.models)

    def step(self, ctrl: np.ndarray | None = None, nstep: int = 1) -> None:
        """Write each plant's controls (rows of ctrl, None: keep them) and step each nstep times."""
        if ctrl is not None and len(ctrl) != len(self.models):
            raise ValueError(f"ctrl has {len(ctrl)} rows for {len(self.models)} plants")

        def work(sl):
            for i in sl:
                m, d = self.models[i], self.datas[i]
                if ctrl is not None:
                    d.ctrl[:] = ctrl[i]
                for _ in range(nstep):
                    mujoco.mj_step(m, d)

        if self._pool is None:
            work(range(len(self.models)))
        else:
            for f in [self._pool.submit(work, sl) for sl in self._slices]:
                f.result()  # re-raises a plant's error here

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def __enter__(self) -> "PlantBatch":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def stack_sensors(readings: list) -> "Sensors":
    """N robots' sensor readings as one batch reading (arrays with a leading robot axis)."""
    from control.controller import Sensors

    first = readings[0]
    joints = {name: np.array([r.joint_pos_rad[name] for r in readings]) for name in first.joint_pos_rad}
    accel = None if first.imu_accel_mps2 is None else np.array([r.imu_accel_mps2 for r in readings], dtype=float)
    col = lambda name: np.array([getattr(r, name) for r in readings], dtype=float)  # noqa: E731
    return Sensors(np.array([r.imu_quat_wxyz for r in readings], dtype=float), np.array([r.imu_gyro_rps for r in readings], dtype=float),
                   col("front_steer_rad"), col("rear_steer_rad"), col("rear_wheel_rps"), joints, col("grip_steer"), col("grip_pull"), accel)


def stack_remotes(remotes: list) -> "RemoteCommand":
    from control.controller import RemoteCommand

    return RemoteCommand(np.array([r.p1yd_m for r in remotes], dtype=float), np.array([r.throttle for r in remotes], dtype=float),
                         np.array([r.steer for r in remotes], dtype=float), np.array([r.enabled for r in remotes], dtype=bool))


def split_commands(cmd, n: int) -> list:
    """A batch's commands as N robots' (floats)."""
    from control.controller import Commands

    joints = {name: np.asarray(v, dtype=float) for name, v in cmd.joint_targets_rad.items()}
    f, r, t = (np.broadcast_to(np.asarray(x, dtype=float), (n,)) for x in (cmd.front_steer_rad, cmd.rear_steer_rad, cmd.rear_wheel_torque_nm))
    return [Commands(float(f[i]), float(r[i]), float(t[i]), {name: float(v[i]) for name, v in joints.items()}) for i in range(n)]


class TwinBatch:
    """N twins (twin.Twin, each its own plant, sensors and rider inputs) whose controllers are one
    controller over a robot axis (control/controller.py with n = N): what a campaign rides many
    rides with. Each twin keeps its own state dict and events; `step` advances them all together.

    The twins must share the controller's configuration and nominal geometry (the same rider flag
    and believed rider mass): one batch is one profile of a campaign.
    """

    def __init__(self, twins: list) -> None:
        from control.controller import Controller

        self.twins = list(twins)
        first = self.twins[0]
        for tw in self.twins:
            if tw.plant != "inprocess":
                raise ValueError("a batch steps in-process plants")
            if (tw.control_config, tw.geometry, tw.control_decimation, tw.physics_dt_s) != (
                    first.control_config, first.geometry, first.control_decimation, first.physics_dt_s):
                raise ValueError("the twins of a batch must share the controller's configuration, geometry and rates")
        self.n = len(self.twins)
        self.retired = np.zeros(self.n, dtype=bool)  # rides that have ended: their plants stand still
        self._last_readings: list = [None] * self.n
        self.controller = Controller(first.geometry, first.control_config, rider_present=np.array([t.rider_present for t in self.twins]), n=self.n)
        self.reset()

    def __len__(self) -> int:
        return self.n

    def reset(self) -> None:
        """Every twin to standstill (twin.Twin.reset), the batch controller with them."""
        for tw in self.twins:
            tw.backend.reset(1.0)
            tw.rider_input, tw.remote, tw.support_requested, tw.seq, tw._tick, tw.events = type(tw.rider_input)(), type(tw.remote)(), False, 0, 0, []
        measured = [tw.backend.measure() for tw in self.twins]
        joints = {name: np.array([m.joint_pos_rad[name] for m in measured]) for name in measured[0].joint_pos_rad}
        self.controller.reset(joint_pos_rad=joints)
        # As twin.Twin.reset: a first tick on a fresh reading (the IK's pose was the one before).
        now = stack_sensors([tw.backend.measure() for tw in self.twins])
        self._apply(self.controller.step(now, self._remotes(), self.twins[0].physics_dt_s, self._support()), steps=0)

    def retire(self, i: int) -> None:
        """Twin i's ride is over: its plant is no longer stepped (the others' results do not change)."""
        self.retired[i] = True

    def mode(self, i: int) -> str:
        """Twin i's mode, by name."""
        from control.mode import MODES

        return MODES[int(self.controller.modes.mode[i])]

    def _measure(self) -> list:
        out = []
        for i, tw in enumerate(self.twins):
            if not self.retired[i] or self._last_readings[i] is None:
                self._last_readings[i] = tw.backend.measure()
            out.append(self._last_readings[i])
        return out

    def _remotes(self):
        return stack_remotes([tw.remote for tw in self.twins])

    def _support(self) -> np.ndarray:
        return np.array([tw.support_requested for tw in self.twins])

    def _apply(self, cmd, steps: int, measure_after: bool = False) -> None:
        for i, (tw, c) in enumerate(zip(self.twins, split_commands(cmd, self.n))):
            if not self.retired[i]:
                tw.backend.apply(c, steps=steps, measure_after=measure_after)

    def step(self, duration_s: float = 0.01) -> None:
        """Advance every twin by duration_s (whole physics steps), as twin.Twin.step does alone."""
        first = self.twins[0]
        n = int(round(duration_s / first.physics_dt_s))
        dec = first.control_decimation
        while n > 0:
            k = min(n, dec - first._tick % dec)
            cmd = None
            if first._tick % dec == 0:
                cmd = self.controller.step(stack_sensors(self._measure()), self._remotes(), first.control_dt_s, self._support())
            n -= k
            for tw in self.twins:
                tw._tick += k
            after = n > 0 and first._tick % dec == 0
            if cmd is None:
                for i, tw in enumerate(self.twins):
                    if not self.retired[i]:
                        tw.backend.apply(None, steps=k, measure_after=after)
            else:
                self._apply(cmd, k, after)
        for i, tw in enumerate(self.twins):
            if not self.retired[i]:
                tw.events.extend(tw.backend.drain_events())
                tw.seq += 1
