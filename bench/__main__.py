"""`python -m bench [loop latency load memory] [--short]`: run benchmarks, print and write JSON."""

from __future__ import annotations

import argparse
import importlib
import sys

ALL = ("loop", "latency", "load", "memory", "campaign", "batch", "flood", "recording", "plant", "physics")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    p.add_argument("names", nargs="*", default=list(ALL), help=f"any of {ALL} (default: all)")
    p.add_argument("--short", action="store_true", help="a short setting (the tests use it)")
    args = p.parse_args(argv)
    for name in args.names or ALL:
        if name not in ALL:
            p.error(f"unknown benchmark {name!r}; choose from {ALL}")
        importlib.import_module(f"bench.{name}").run(short=args.short)
    return 0


if __name__ == "__main__":
    sys.exit(main())
