"""``mountopt bench``: the same as ``python -m mountopt.bench``."""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="benchmark against scipy (the 1985 method): python -m mountopt.bench",
        add_help=False,
    )
    p.add_argument("args", nargs=argparse.REMAINDER, help="options of python -m mountopt.bench")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from mountopt.bench.runner import main

    return main(args.args)
