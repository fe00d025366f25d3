"""The ``mountopt`` command line: a thin layer of argparse subcommands over the API.

Every subcommand module has ``add_parser(subparsers)`` and a ``run(args) -> int``. Errors
that are the user's (bad problem file, bad options, existing output) print one line on
stderr and give exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import re
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from mountopt.cli.errors import user_error_line
from mountopt.errors import MountoptError, OneLineArgumentParser

__all__ = ["build_parser", "main"]

EXIT_OK = 0
EXIT_FAILED = 1  # the command ran but its result is not a success (e.g. a failed solve)
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


#: What argparse takes for a value, not an option: a dash and a digit (``-12mm``,
#: ``-9e5kg*mm^2``, ``-.5``). argparse's own pattern (to Python 3.12) takes only plain
#: ``-12`` and ``-1.5``, so a negative value with a unit or an exponent was "unrecognized";
#: no mountopt option starts with a digit. (Python 3.13 widened its pattern the same way.)
NEGATIVE_VALUE = re.compile(r"^-\.?\d")


class _Parser(OneLineArgumentParser):
    """argparse with one-line errors (``mountopt: error: ...``), exit status 2, negative
    values with units or exponents (:data:`NEGATIVE_VALUE`), and arguments that may be added
    on first use (:meth:`defer`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_VALUE
        self._deferred: list[Callable[[argparse.ArgumentParser], None]] = []

    def defer(self, add: Callable[[argparse.ArgumentParser], None]) -> None:
        """Add arguments when this parser is used: a subcommand whose flags come from the
        library's registries (numpy and beyond) builds them only when it runs."""
        self._deferred.append(add)

    def _complete(self) -> None:
        while self._deferred:
            self._deferred.pop(0)(self)

    def parse_known_args(self, args=None, namespace=None):  # type: ignore[override]
        self._complete()
        return super().parse_known_args(args, namespace)

    def format_help(self) -> str:
        self._complete()
        return super().format_help()

    def parse_args(self, args=None, namespace=None):  # type: ignore[override]
        """As argparse's, but an unknown option is named by the command it was given to,
        with the nearest option it has (``--varient``: did you mean ``--variant``?)."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            parser = self._command_parser(parsed)
            text = f"unrecognized arguments: {' '.join(extras)}"
            unknown = next((e.split("=", 1)[0] for e in extras if e.startswith("--")), None)
            if unknown is not None:
                from mountopt.errors import did_you_mean

                options = [o for a in parser._actions for o in a.option_strings if o[:2] == "--"]
                hint = did_you_mean(unknown, options)
                text += hint if hint.startswith("; did you mean") else ""
            parser.error(text)
        return parsed

    def _command_parser(self, parsed: argparse.Namespace) -> argparse.ArgumentParser:
        """The subcommand's parser that ``parsed`` went through (else this one)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                chosen = action.choices.get(getattr(parsed, action.dest, None) or "")
                if chosen is not None:
                    return chosen
        return self


def build_parser() -> argparse.ArgumentParser:
    from mountopt import __version__
    from mountopt.cli import (
        analyze,
        app,
        bench,
        new,
        optimize,
        plot,
        problems,
        report,
        response,
        sweep,
        update,
    )

    parser = _Parser(
        prog="mountopt",
        description="Design of vibration isolation systems: a rigid body on compliant mounts.",
    )
    parser.add_argument("-V", "--version", action="version", version=f"mountopt {__version__}")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=_Parser
    )
    for module in (
        analyze,
        response,
        optimize,
        update,
        sweep,
        plot,
        report,
        new,
        problems,
        app,
        bench,
    ):
        module.add_parser(sub)
    for p in (parser, *(q for name, q in sub.choices.items() if name != "bench")):
        p.add_argument(
            USER_MODULE_FLAG,
            action="append",
            metavar="MODULE",
            help="import MODULE first (criteria or variants of your own, with their flags) and "
            "let a sweep's metadata name its classes; data may name no other code",
        )
    return parser


USER_MODULE_FLAG = "--criteria-module"


def user_modules(argv: Sequence[str]) -> list[str]:
    """The modules ``--criteria-module`` names, wherever it stands (before ``--``)."""
    out = []
    items = list(argv)
    for i, item in enumerate(items):
        if item == "--":
            break
        if item == USER_MODULE_FLAG and i + 1 < len(items):
            out.append(items[i + 1])
        elif item.startswith(USER_MODULE_FLAG + "="):
            out.append(item.partition("=")[2])
    return out


def load_user_modules(names: Sequence[str]) -> None:
    """Import and trust each module (its criteria and variants register themselves), before
    the parser is built: their flags and ``--variant`` choices come from the registries."""
    if not names:  # importing the trust list costs mountopt.optimize (0.2 s for analyze)
        return
    import importlib

    from mountopt.errors import DesignError
    from mountopt.optimize.trust import trust_module

    for name in names:
        trust_module(name, what=USER_MODULE_FLAG)  # a bad name: one line, before any import
        try:
            importlib.import_module(name)
        except ModuleNotFoundError as exc:
            raise DesignError(
                f"{USER_MODULE_FLAG} {name}: {exc} (it must be importable: installed, or its "
                "folder on PYTHONPATH)"
            ) from None
        except Exception as exc:  # the user's own code failed on import: say how, in one line
            raise DesignError(
                f"{USER_MODULE_FLAG} {name}: importing it failed: {type(exc).__name__}: {exc}"
            ) from None


class _StderrHandler(logging.Handler):
    """mountopt's INFO messages (e.g. a long NLP build) on whatever stderr is now."""

    def emit(self, record: logging.LogRecord) -> None:
        print(f"mountopt: {record.getMessage()}", file=sys.stderr)


@contextlib.contextmanager
def _progress_on_stderr():
    logger = logging.getLogger("mountopt")
    handler = _StderrHandler(logging.INFO)
    previous = logger.level
    logger.addHandler(handler)
    if logger.getEffectiveLevel() > logging.INFO:
        logger.setLevel(logging.INFO)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous)


@contextlib.contextmanager
def _warnings_on_stderr():
    """mountopt's warnings as one line each (``mountopt: warning: ...``), others as Python's.

    The command line decides how warnings show, whatever filters its caller set.
    """
    from mountopt.errors import MountoptWarning

    with warnings.catch_warnings():  # restores the filters and showwarning afterwards
        warnings.simplefilter("default", MountoptWarning)
        previous = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, MountoptWarning):
                print(f"mountopt: warning: {message}", file=sys.stderr)
            else:
                previous(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM stops a run as Ctrl-C does: completed work is kept, workers are stopped."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    # the handler Python gives SIGINT: raises KeyboardInterrupt (the NLP defers it while
    # IPOPT runs, so the solve ends first and the interruption is not swallowed)
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 1 result not a success, 2 bad input).

    Every error that is the user's (a bad file or option, a file that cannot be read or
    written) is one line on stderr and status 2; an interruption (Ctrl-C, SIGTERM) is 130.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["bench"]:  # the benchmark has its own parser (python -m mountopt.bench)
        from mountopt.bench.runner import main as bench_main

        try:
            return bench_main(argv[1:], prog="mountopt bench")
        except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
            return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    parser = build_parser()
    if not argv:
        parser.print_help()
        return EXIT_OK
    args = None
    with _terminate_as_interrupt(), _progress_on_stderr(), _warnings_on_stderr():
        try:
            load_user_modules(user_modules(argv))
            args = parser.parse_args(argv)
            return int(args.run(args))
        except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
            return exc.code if isinstance(exc.code, int) else EXIT_USAGE
        except KeyboardInterrupt:
            print("mountopt: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # e.g. `mountopt analyze v6_diesel | head`
            sys.stderr.close()
            return EXIT_OK
        except (MountoptError, OSError, RecursionError) as exc:
            from mountopt.cli.options import cli_spelling  # the options it names, as flags

            spell = cli_spelling(parser, getattr(args, "command", None))
            print(f"mountopt: error: {user_error_line(exc, spell)}", file=sys.stderr)
            return EXIT_USAGE
