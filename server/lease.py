"""One driver at a time: the controls' lease between browser dashboards.

Each dashboard tab names itself with a random driver id, sent as the `X-Koraidon-Driver` header on
every command. The first to command holds the controls; every command it sends renews the lease.
Another tab's commands are refused (409, "watching: another browser is riding") until the holder
has been idle for `IDLE_S` or lets go (POST /api/controls/release); then the next to command, or
to press Take over (POST /api/controls/take), holds them.

Scripts keep working as they do without the lease: a REST request without the header is not a
dashboard and is not leased (a person automating the twin on their own machine), and Zenoh clients
speak to the twin directly on loopback. `--shared-controls` turns the lease off for dashboards too.
"""

from __future__ import annotations

import re
import threading
import time

HEADER = "x-koraidon-driver"
IDLE_S = 3.0  # a holder silent this long may be taken over
DRIVER_PATTERN = r"^[A-Za-z0-9_-]{8,64}$"
DRIVER_ID = re.compile(DRIVER_PATTERN)


class LeaseRefused(Exception):
    """A command from a dashboard that does not hold the controls."""


class ControlLease:
    def __init__(self, idle_s: float = IDLE_S, clock=time.monotonic) -> None:
        self.idle_s, self.clock = idle_s, clock
        self._lock = threading.Lock()
        self.holder: str | None = None
        self._last = 0.0

    @staticmethod
    def check_id(driver: str) -> str:
        if not DRIVER_ID.match(driver):
            raise ValueError(f"{HEADER} must be 8-64 letters, digits, '-' or '_'")
        return driver

    def _free(self, now: float) -> bool:
        return self.holder is None or now - self._last >= self.idle_s

    def command(self, driver: str) -> None:
        """A command from this driver: taken (and the lease renewed) or LeaseRefused."""
        with self._lock:
            now = self.clock()
            if self.holder != driver and not self._free(now):
                raise LeaseRefused(f"watching: another browser is riding (its last command {now - self._last:.1f} s ago); "
                                   f"take over once it has been idle for {self.idle_s:g} s")
            self.holder, self._last = driver, now

    take = command  # Take over: the same rule, without a command to the twin

    def release(self, driver: str) -> bool:
        with self._lock:
            if self.holder != driver:
                return False
            self.holder = None
            return True

    def status(self, driver: str | None) -> dict:
        with self._lock:
            now = self.clock()
            idle = None if self.holder is None else round(now - self._last, 2)
            holder = "none" if self.holder is None else "you" if self.holder == driver else "other"
            return {"holder": holder, "idle_s": idle, "take_over_after_s": self.idle_s,
                    "can_take_over": holder != "other" or self._free(now)}
