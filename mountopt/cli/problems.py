"""``mountopt problems``: list the named problems and where they are."""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("problems", help="list the shipped (and MOUNTOPT_PROBLEM_PATH) problems")
    p.add_argument("--paths", action="store_true", help="show each problem's file")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from mountopt.io.problem_file import load_problem
    from mountopt.io.registry import shipped_problems

    problems = shipped_problems()
    width = max((len(n) for n in problems), default=0) + 2
    for name, path in problems.items():
        title = load_problem(path).title
        print(f"{name:{width}s}{title}" + (f"\n{'':{width}s}{path}" if args.paths else ""))
    return 0
