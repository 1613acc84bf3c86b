"""One token bucket, for every rate limit of the service: the API guard's per-client request
budget (server/guard.py) and the twin's bounded rejection events and logs (twin/service.py)."""

from __future__ import annotations


class TokenBucket:
    """`per_s` tokens a second with a burst of as many. take() returns the number of refusals
    since the last success (0, 1, ...) when allowed, None when over budget."""

    def __init__(self, per_s: float, now: float | None = None) -> None:
        self.per_s, self.tokens, self.t, self.skipped = per_s, per_s, now, 0

    def take(self, now: float) -> int | None:
        if self.t is not None:
            self.tokens = min(self.per_s, self.tokens + (now - self.t) * self.per_s)
        self.t = now
        if self.tokens < 1.0:
            self.skipped += 1
            return None
        self.tokens -= 1.0
        skipped, self.skipped = self.skipped, 0
        return skipped
