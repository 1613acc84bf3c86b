"""`python -m server` (what `make run` starts): the whole service on 127.0.0.1."""

from __future__ import annotations

import argparse
import signal
import sys

from twin.bus import DEFAULT_ENDPOINT, DEFAULT_PREFIX


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m server", description=__doc__)
    p.add_argument("--host", default="127.0.0.1", help="API and dashboard address")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--viewer-host", default="127.0.0.1")
    p.add_argument("--viewer-port", type=int, default=8080)
    p.add_argument("--endpoint", default=DEFAULT_ENDPOINT, help="the twin's Zenoh endpoint (loopback)")
    p.add_argument("--prefix", default=DEFAULT_PREFIX)
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second")
    p.add_argument("--riderless", action="store_true")
    p.add_argument("--plant", default="inprocess", choices=["inprocess", "process"],
                   help="process: the MuJoCo plant in its own process, behind the robot-level Zenoh messages")
    p.add_argument("--law", default="paper", choices=["paper", "front_rear"],
                   help="locomotion balance: the paper's rear-steer law, or both steered wheels (ours, control/front_rear.py)")
    p.add_argument("--controller", default="protected", choices=["protected", "paper"],
                   help="protected: the paper's laws with the governor (control/governor.py); paper: the paper's laws as published")
    p.add_argument("--watchdog-s", type=float, default=0.5, help="the twin's dead-man watchdog, wall seconds (also at --speed > 1)")
    p.add_argument("--token", default=None, help="required when --host is not loopback; prefer $KORAIDON_TOKEN (a command line is visible to every local user)")
    p.add_argument("--no-viewer", action="store_true", help="do not start the 3D view")
    p.add_argument("--foxglove", type=int, nargs="?", const=8765, default=None, metavar="PORT",
                   help="serve the live state to Foxglove on ws://127.0.0.1:PORT (default 8765), loopback only")
    p.add_argument("--shared-controls", action="store_true",
                   help="no lease between dashboards: every browser drives at once, the last command wins (server/lease.py)")
    p.add_argument("--record-dir", default=None, metavar="DIR", help="where the dashboard's Record button writes (default ./recordings)")
    p.add_argument("--record", default=None, metavar="DIR", help="record the run to DIR/koraidon-<UTC>.mcap (MCAP, opens in Foxglove)")
    args = p.parse_args(argv)
    from server.api import resolve_token
    from twin.bus import check_loopback_endpoint

    args.token = resolve_token(args.host, args.token)
    check_loopback_endpoint(args.endpoint)
    from server.launcher import Launcher, build_children

    launcher = Launcher(build_children(args), args.endpoint, args.prefix, token=args.token)
    stop = lambda *_: launcher.stop_event.set()  # noqa: E731
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    print(f"Koraidon twin service\n  dashboard and API: http://{args.host}:{args.port}/  (OpenAPI docs: /docs)\n"
          f"  3D view:           http://{args.viewer_host}:{args.viewer_port}/ (the real port is printed by the viewer)\n"
          f"  Zenoh:             {args.endpoint}, topics {args.prefix}/state, {args.prefix}/cmd/*, {args.prefix}/events\n"
          "  Ctrl-C stops everything.", flush=True)
    return launcher.run()


if __name__ == "__main__":
    sys.exit(main())
