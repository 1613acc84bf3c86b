"""The last 10 minutes of state, at full rate, in the API server (issue 11: scrub and history).

Every state the twin publishes (100 Hz) goes into a block; a block of BLOCK_STATES states is
compressed (zlib, level 1) and kept with its states' simulated times in a ring of
`seconds` worth of blocks. 10 minutes of raw JSON would be about 130 MB; compressed, about
15 MB. A query decompresses only the blocks it overlaps and parses only the states it returns
(downsampled by simulated time to `rate_hz`). A reset (simulated time going back) starts a new
history: the timeline is the current run's.
"""

from __future__ import annotations

import bisect
import collections
import json
import re
import threading
import zlib

BLOCK_STATES = 100
_T_FIELD = re.compile(rb'"t":\s*(-?[0-9.eE+-]+)')


def state_time(raw: bytes) -> float | None:
    """The simulated time of a published state without parsing it (the encoder writes "t"
    near the start): what the 100 Hz per-message paths (history, recorder) need of it."""
    m = _T_FIELD.search(raw, 0, 200)
    try:
        return float(m.group(1)) if m is not None else None
    except ValueError:
        return None


class History:
    def __init__(self, seconds: float = 600.0, state_rate_hz: float = 100.0) -> None:
        self.max_blocks = int(seconds * state_rate_hz / BLOCK_STATES) + 1
        self._lock = threading.Lock()
        self.clear()

    def clear(self) -> None:
        self._blocks: collections.deque = collections.deque(maxlen=self.max_blocks)  # (times, zlib bytes)
        self._open_times: list[float] = []
        self._open_raw: list[bytes] = []

    def add(self, raw: bytes, t: float) -> None:
        """One published state (its bytes as published, and its simulated time)."""
        with self._lock:
            last = self._open_times[-1] if self._open_times else (self._blocks[-1][0][-1] if self._blocks else None)
            if last is not None and t < last:
                self.clear()  # a reset: a new run, a new timeline
            self._open_times.append(t)
            self._open_raw.append(raw)
            if len(self._open_raw) >= BLOCK_STATES:
                blob = zlib.compress(b"\n".join(self._open_raw), 1)
                self._blocks.append((self._open_times, blob))
                self._open_times, self._open_raw = [], []

    def span(self) -> tuple[float, float] | None:
        """(oldest, newest) simulated time held, or None."""
        with self._lock:
            first = self._blocks[0][0][0] if self._blocks else (self._open_times[0] if self._open_times else None)
            last = self._open_times[-1] if self._open_times else (self._blocks[-1][0][-1] if self._blocks else None)
        return None if first is None else (first, last)

    def window(self, t_from: float, t_to: float, rate_hz: float | None = None, raw: bool = False) -> list:
        """States with t_from <= t <= t_to, at most rate_hz per simulated second (None: all); the
        last state at or before t_to is always included, so the window ends at that moment."""
        with self._lock:
            parts = [(times, blob) for times, blob in self._blocks if times[-1] >= t_from and times[0] <= t_to]
            open_part = (list(self._open_times), list(self._open_raw))
        out, next_t, last, last_taken = [], -float("inf"), None, False
        step = 0.0 if not rate_hz else 1.0 / rate_hz
        for times, data in parts + [open_part]:
            if not times or times[-1] < t_from or times[0] > t_to:
                continue
            lines = zlib.decompress(data).split(b"\n") if isinstance(data, bytes) else data
            i = bisect.bisect_left(times, t_from)
            for t, line in zip(times[i:], lines[i:]):
                if t > t_to:
                    break
                last, last_taken = line, False
                if t + 1e-9 >= next_t:
                    out.append(line if raw else json.loads(line))
                    next_t, last_taken = t + step, True
        if last is not None and not last_taken:
            out.append(last if raw else json.loads(last))
        return out
