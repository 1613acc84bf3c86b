"""The 3D view under the API's rules (server/guard.py): Host allow-list, same-origin WebSocket.

viser serves its page and its WebSocket from one `websockets` server and offers no hook for
either check, so `guarded_serve()` wraps the `websockets.asyncio.server.serve` that viser calls
(looked up at call time) while the ViserServer starts, and puts our check in front of viser's own
`process_request`: a foreign Host gets 421 (DNS rebinding), a WebSocket from another site's page
gets 403 (it could otherwise read the state from the user's browser).
"""

from __future__ import annotations

import contextlib
import http
from urllib.parse import urlsplit

import websockets.asyncio.server as ws_server
from websockets.datastructures import Headers
from websockets.http11 import Response

from server.guard import allowed_hosts, host_name


def refusal(request_headers, hosts: frozenset) -> Response | None:
    """A Response refusing the request, or None to let viser answer it."""
    host = request_headers.get("Host", "")
    if host_name(host) not in hosts:
        return _response(http.HTTPStatus.MISDIRECTED_REQUEST, f"host not allowed: {host!r}")
    origin = request_headers.get("Origin")
    if request_headers.get("Upgrade", "").lower() == "websocket" and origin is not None:
        parts = urlsplit(origin)
        if parts.scheme not in ("http", "https") or parts.netloc.lower() != host.strip().lower():
            return _response(http.HTTPStatus.FORBIDDEN, f"cross-origin WebSocket refused (Origin {origin!r})")
    return None


def _response(status: http.HTTPStatus, text: str) -> Response:
    body = text.encode()
    return Response(status.value, status.phrase, Headers({"Content-Type": "text/plain; charset=utf-8",
                                                          "Content-Length": str(len(body))}), body)


@contextlib.contextmanager
def guarded_serve(configured_host: str | None):
    """While active, every websockets server started in this process checks Host and Origin first."""
    hosts = allowed_hosts(configured_host)
    original = ws_server.serve

    def serve(*args, process_request=None, **kwargs):
        def check(connection, request):
            refused = refusal(request.headers, hosts)
            if refused is not None:
                return refused
            return process_request(connection, request) if process_request is not None else None

        return original(*args, process_request=check, **kwargs)

    ws_server.serve = serve
    try:
        yield
    finally:
        ws_server.serve = original
