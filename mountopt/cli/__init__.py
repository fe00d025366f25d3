"""The ``mountopt`` command line: a thin layer of argparse subcommands over the API.

Every subcommand module has ``add_parser(subparsers)`` and a ``run(args) -> int``. Errors
that are the user's (bad problem file, bad options, existing output) print one line on
stderr and give exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from mountopt.errors import MountoptError

__all__ = ["build_parser", "main"]

EXIT_OK = 0
EXIT_FAILED = 1  # the command ran but its result is not a success (e.g. a failed solve)
EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``mountopt: error: ...``), exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from mountopt import __version__
    from mountopt.cli import analyze, bench, optimize, plot, problems, response, sweep

    parser = _Parser(
        prog="mountopt",
        description="Design of vibration isolation systems: a rigid body on compliant mounts.",
    )
    parser.add_argument("--version", action="version", version=f"mountopt {__version__}")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=_Parser
    )
    for module in (analyze, response, optimize, sweep, plot, problems, bench):
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 1 result not a success, 2 bad input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["bench"]:  # the benchmark has its own parser (python -m mountopt.bench)
        from mountopt.bench.runner import main as bench_main

        return bench_main(argv[1:])
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return int(args.run(args))
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    except (MountoptError, FileExistsError) as exc:
        print(f"mountopt: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. `mountopt analyze v6_diesel | head`
        sys.stderr.close()
        return EXIT_OK
