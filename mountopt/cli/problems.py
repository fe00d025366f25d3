"""``mountopt problems``: list the named problems and where they are."""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("problems", help="list the shipped (and MOUNTOPT_PROBLEM_PATH) problems")
    p.add_argument("--paths", action="store_true", help="show each problem's file")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """List every problem that loads; name each one that does not (exit 2 if any)."""
    import sys

    from mountopt.cli.errors import one_line
    from mountopt.errors import MountoptError
    from mountopt.io.problem_file import load_problem
    from mountopt.io.registry import shipped_problems

    problems = shipped_problems()
    width = max((len(n) for n in problems), default=0) + 2
    bad = 0
    for name, path in problems.items():
        try:
            title = load_problem(path).title
        except (MountoptError, OSError) as exc:
            # one bad file in a user's folder must not hide the others
            bad += 1
            print(f"mountopt: error: {one_line(exc)}", file=sys.stderr)
            continue
        print(f"{name:{width}s}{title}" + (f"\n{'':{width}s}{path}" if args.paths else ""))
    return 2 if bad else 0
