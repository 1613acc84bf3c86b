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
