"""`python -m server.api`: the FastAPI server alone (uvicorn), a Zenoh client of the twin."""

from __future__ import annotations

import argparse
import os
import sys

import uvicorn

from twin.bus import DEFAULT_ENDPOINT, DEFAULT_PREFIX

from server.guard import is_loopback

TOKEN_ENV = "KORAIDON_TOKEN"



def resolve_token(host: str, token: str | None) -> str | None:
    """Loopback needs no token; any other address refuses to start without one."""
    token = token or os.environ.get(TOKEN_ENV) or None
    if not is_loopback(host) and not token:
        raise SystemExit(f"refusing to bind {host}: not loopback, and no token (--token or ${TOKEN_ENV})")
    return token


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m server.api", description=__doc__)
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--endpoint", default=DEFAULT_ENDPOINT, help="the twin's Zenoh endpoint")
    p.add_argument("--prefix", default=DEFAULT_PREFIX)
    p.add_argument("--token", default=None, help=f"required on command endpoints and the WebSocket (or ${TOKEN_ENV})")
    p.add_argument("--record", default=None, metavar="DIR", help="record to DIR/koraidon-<UTC>.mcap from the start")
    p.add_argument("--record-dir", default=None, metavar="DIR", help="where POST /api/record/start writes (default ./recordings)")
    p.add_argument("--shared-controls", action="store_true", help="no lease between dashboards (server/lease.py)")
    p.add_argument("--foxglove", type=int, default=None, metavar="PORT", help="serve the live state to Foxglove on ws://127.0.0.1:PORT")
    args = p.parse_args(argv)
    token = resolve_token(args.host, args.token)
    from server.app import create_app
    from server.bridge import ZenohBridge

    bridge = ZenohBridge(args.endpoint, args.prefix)
    app = create_app(bridge, token, host=args.host, record_dir=args.record or args.record_dir, record_now=args.record is not None,
                     shared_controls=args.shared_controls)
    live = None
    if args.foxglove is not None:
        from server.foxglove_live import FoxgloveLive

        live = FoxgloveLive(bridge.topics, args.foxglove, model_fn=lambda: bridge.ask(bridge.topics.model, {}),
                            course_fn=bridge.course)
        bridge.state_listeners.append(live.on_state)
        bridge.event_listeners.append(live.on_event)
        print(f"foxglove: ws://127.0.0.1:{live.port}", flush=True)
    print(f"api: http://{args.host}:{args.port}  (docs: /docs)", flush=True)
    try:
        uvicorn.run(app, host=args.host, port=args.port, log_level="warning", ws="websockets-sansio")
    finally:
        if live is not None:
            live.close()
        bridge.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
