"""`python -m twin`: the headless twin process on Zenoh."""

from __future__ import annotations

import argparse
import logging
import signal
import sys

from twin.bus import DEFAULT_ENDPOINT, DEFAULT_PREFIX, STATE_RATE_HZ


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m twin", description=__doc__)
    p.add_argument("--endpoint", default=DEFAULT_ENDPOINT, help="Zenoh listen endpoint (loopback only)")
    p.add_argument("--prefix", default=DEFAULT_PREFIX, help="key expression prefix")
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second")
    p.add_argument("--rate", type=float, default=STATE_RATE_HZ, help="state publish rate, Hz")
    p.add_argument("--riderless", action="store_true", help="start without a rider")
    p.add_argument("--terrain", default="flat", choices=["flat", "cable_ramp"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-vef", action="store_true", help="run without the VEF loop")
    p.add_argument("--watchdog-s", type=float, default=0.5, help="dead-man watchdog on rider/remote commands, wall seconds")
    p.add_argument("--plant", default="inprocess", choices=["inprocess", "process"],
                   help="the MuJoCo plant in this process, or in its own behind koraidon/robot/* (twin/plant.py)")
    p.add_argument("--law", default="paper", choices=["paper", "front_rear"],
                   help="locomotion balance: the paper's rear-steer law, or both steered wheels (control/front_rear.py)")
    p.add_argument("--controller", default="protected", choices=["protected", "paper"],
                   help="protected: the paper's laws with the governor (control/governor.py); paper: the paper's laws as published")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="twin: %(message)s")
    from twin.service import TwinService

    try:
        service = TwinService(args.endpoint, args.prefix, args.speed, args.rate, not args.riderless, args.terrain, args.seed, not args.no_vef,
                              watchdog_s=args.watchdog_s, plant=args.plant, law=args.law,
                              controller=args.controller)
    except ValueError as exc:
        print(f"twin: {exc}", file=sys.stderr)
        return 2
    stop = lambda *_: service.stop_event.set()  # noqa: E731
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    print(f"twin: listening on {args.endpoint}, publishing {service.topics.state} at {args.rate:g} Hz, speed {args.speed:g}", flush=True)
    from twin.plant import PlantGone

    try:
        service.run()
    except PlantGone as exc:
        if not service.stop_event.is_set():  # the plant died under us: exit, the launcher restarts us with a new one
            print(f"twin: {exc}", file=sys.stderr, flush=True)
            return 3
    finally:
        service.close()
    print("twin: stopped", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
