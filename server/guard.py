"""A loopback service opened in an ordinary browser: Host allow-list, same-origin writes, JSON only.

Any web page the user visits can make the browser send requests to 127.0.0.1. As Jupyter
and Chrome's DevTools endpoint do, this pure ASGI middleware refuses:

- a Host that is not ours (DNS rebinding: `evil.example` resolving to 127.0.0.1): 421;
- a state-changing request (POST, PUT, PATCH, DELETE) or a WebSocket whose Origin is not this
  server's own (a cross-site form, fetch or WebSocket): 403; a request with no Origin at all
  (curl, scripts, the tests) is allowed, since browsers always send one cross-site;
- a state-changing request whose Content-Type is not application/json, bodies or not (a
  "simple" cross-site request cannot set it without a CORS preflight, which we never grant): 415;
- a body over MAX_BODY_BYTES: 413, before anything reads it;
- a client over RATE_PER_S requests or WebSocket handshakes per second, with a burst of as
  many: 429 with Retry-After (a runaway script must not starve the twin's host). A client is a
  connection (address and port): on loopback every local program has the same address, and a
  script's flood must not lock the user's dashboard out. WebSocket handshakes, each on a new
  connection, are also counted per address (WS_HANDSHAKES_PER_S).
"""

from __future__ import annotations

import ipaddress
import json
import time
from urllib.parse import urlsplit

from twin.ratelimit import TokenBucket

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
WRITE_METHODS = ("POST", "PUT", "PATCH", "DELETE")
MAX_BODY_BYTES = 64 * 1024
RATE_PER_S = 200.0  # per connection; the dashboard sends about 45 requests per second
WS_HANDSHAKES_PER_S = 20.0  # per address: every handshake is a new connection, so it has its own count


class ClientBuckets:
    """One token bucket (twin/ratelimit.py) per client key; take() says whether this request may pass."""

    def __init__(self, per_s: float, max_clients: int = 1024) -> None:
        self.per_s, self.max_clients = per_s, max_clients
        self.buckets: dict[tuple, TokenBucket] = {}

    def take(self, client: tuple, now: float) -> bool:
        b = self.buckets.get(client)
        if b is None:
            if len(self.buckets) >= self.max_clients:
                self.buckets.clear()  # bounded memory; a forgotten client starts with a full bucket
            b = self.buckets[client] = TokenBucket(self.per_s, now)
        return b.take(now) is not None


def is_loopback(host: str) -> bool:
    """An address to bind to that only this machine can reach (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def host_name(host_header: str) -> str:
    """'127.0.0.1:8000' -> '127.0.0.1'; '[::1]:8000' -> '::1'; lower case."""
    h = host_header.strip().lower()
    if h.startswith("["):
        return h[1:h.find("]")] if "]" in h else h
    return h.rsplit(":", 1)[0] if h.count(":") == 1 else h


def allowed_hosts(configured_host: str | None) -> frozenset:
    names = set(LOOPBACK_NAMES)
    if configured_host and configured_host not in ("0.0.0.0", "::"):
        names.add(configured_host.lower())
    return frozenset(names)


class LoopbackGuard:
    def __init__(self, app, configured_host: str | None = None, post_paths=None, rate_per_s: float = RATE_PER_S) -> None:
        self.app = app
        self.rate = ClientBuckets(rate_per_s)
        self.handshakes = ClientBuckets(WS_HANDSHAKES_PER_S)
        self.hosts = allowed_hosts(configured_host)
        self._post_paths_fn = post_paths  # () -> the paths that take a POST (None: every path)
        self._post_paths = None

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}
        host = headers.get("host", "")
        websocket = scope["type"] == "websocket"
        if host_name(host) not in self.hosts:
            return await self._refuse(send, websocket, 421, f"host not allowed: {host!r} (this service answers to {sorted(self.hosts)})")
        path = scope.get("path", "")
        if path.startswith(("/api/", "/ws/")):
            client = tuple(scope.get("client") or ("?", 0))
            now = time.monotonic()
            if websocket and not self.handshakes.take((client[0],), now):
                return await self._refuse(send, True, 429, f"too many WebSocket handshakes: at most {WS_HANDSHAKES_PER_S:g} per second",
                                          scope=scope, headers=[(b"retry-after", b"1")])
            if not self.rate.take(client, now):
                return await self._refuse(send, websocket, 429, f"too many requests: at most {self.rate.per_s:g} per second per client",
                                          scope=scope, headers=[(b"retry-after", b"1")])
        origin = headers.get("origin")
        writes = websocket or scope.get("method", "GET") in WRITE_METHODS
        if writes and origin is not None and not self._same_origin(origin, host):
            return await self._refuse(send, websocket, 403, f"cross-origin request refused (Origin {origin!r})")
        if not websocket and scope.get("method") == "POST" and self._takes_post(scope.get("path", "")):
            ctype = headers.get("content-type", "").split(";", 1)[0].strip().lower()
            if ctype != "application/json":
                return await self._refuse(send, False, 415, "send Content-Type: application/json (also for a body-less command)")
            length = headers.get("content-length")
            if length is not None and (not length.isdigit() or int(length) > MAX_BODY_BYTES):
                return await self._refuse(send, False, 413, f"body too large: at most {MAX_BODY_BYTES} bytes")
            receive = self._capped(receive, send)
        return await self.app(scope, receive, send)

    def _takes_post(self, path: str) -> bool:
        """JSON and size rules apply where a POST is served; elsewhere the app answers 405."""
        if self._post_paths_fn is None:
            return True
        if self._post_paths is None:
            self._post_paths = frozenset(self._post_paths_fn())
        return path in self._post_paths

    @staticmethod
    def _same_origin(origin: str, host: str) -> bool:
        parts = urlsplit(origin)
        return parts.scheme in ("http", "https") and parts.netloc.lower() == host.strip().lower()

    @staticmethod
    def _capped(receive, send):
        """Count a chunked body as it arrives; past the cap the app sees a disconnect."""
        seen = {"n": 0}

        async def wrapped():
            msg = await receive()
            if msg["type"] == "http.request":
                seen["n"] += len(msg.get("body", b""))
                if seen["n"] > MAX_BODY_BYTES:
                    return {"type": "http.disconnect"}
            return msg

        return wrapped

    @staticmethod
    async def _refuse(send, websocket: bool, status: int, detail: str, scope=None, headers=()) -> None:
        body = json.dumps({"detail": detail}).encode()
        head = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()), *headers]
        if websocket:
            if scope is not None and "websocket.http.response" in scope.get("extensions", {}):
                # The server can answer the handshake with our own status (429 here).
                await send({"type": "websocket.http.response.start", "status": status, "headers": head})
                await send({"type": "websocket.http.response.body", "body": body})
                return
            # Closing before accepting makes the server answer the handshake with 403.
            await send({"type": "websocket.close", "code": 1008, "reason": detail[:120]})
            return
        await send({"type": "http.response.start", "status": status, "headers": head})
        await send({"type": "http.response.body", "body": body})
