"""Exception and warning types.

Every error mountopt raises on purpose derives from :class:`MountoptError` and also from
the matching builtin, so ``except ValueError`` keeps working for callers who do not know
mountopt's types.
"""

from __future__ import annotations

import argparse
import difflib
from collections.abc import Callable, Iterable
from dataclasses import dataclass

__all__ = [
    "ArgumentTypeError",
    "DesignError",
    "IgnoredOptionWarning",
    "IllConditionedSystemError",
    "InaccurateSolutionWarning",
    "InvalidSystemError",
    "Keyword",
    "MeasuredDataError",
    "MissingDependencyError",
    "MountoptError",
    "MountoptWarning",
    "NoEquilibriumError",
    "OneLineArgumentParser",
    "OutputExistsError",
    "PlausibilityWarning",
    "ProblemFileError",
    "SolverError",
    "UnrestrainedSystemError",
    "UpdateWarning",
    "api_spelling",
    "did_you_mean",
    "one_line",
    "os_error_line",
    "user_error_line",
]


@dataclass(frozen=True)
class Keyword:
    """An option named in a message, which each front end spells its own way.

    The library's text spells it as the keyword (:func:`api_spelling`: ``catalogue=...``);
    the command line as its flag (``--catalogue PARTS``: one mapping,
    :func:`mountopt.cli.options.cli_spelling`), so a message is written once for both.

    Parameters
    ----------
    name : str
        The keyword (``catalogue``), or with ``criterion`` a criterion's ``name``.
    value : str
        How the API writes a value after ``=``; empty: the option's name alone. The command
        line shows a placeholder (``"..."``, ``"(lo, hi)"``) as the flag's metavar, a switch
        (``"True"``) as the flag alone, a literal (``"'price'"``, ``"['body']"``) as values.
    command : str
        The function (and command) whose keyword it is, when a message may reach another
        one (a sweep table's ``force`` read by ``pick``).
    criterion : bool
        ``name`` is a criterion's (the command line names its flag).

    Examples
    --------
    >>> str(DesignError("give ", Keyword("catalogue", "..."), " to choose parts"))
    'give catalogue=... to choose parts'
    """

    name: str
    value: str = ""
    command: str = ""
    criterion: bool = False


def api_spelling(keyword: Keyword) -> str:
    """The library's spelling of a :class:`Keyword`: ``name`` or ``name=value``."""
    return f"{keyword.name}={keyword.value}" if keyword.value else keyword.name


#: How a front end spells a :class:`Keyword`.
Spelling = Callable[[Keyword], str]


def _spelled(parts: tuple[object, ...], spell: Spelling) -> str:
    return "".join(spell(p) if isinstance(p, Keyword) else str(p) for p in parts)


class MountoptError(Exception):
    """Base class of all mountopt errors.

    A message given in parts, some of them :class:`Keyword` s, keeps them (``parts``) so
    that each front end spells the options its own way (:func:`user_error_line`).
    """

    parts: tuple[object, ...] = ()

    def __init__(self, *args: object) -> None:
        if len(args) > 1 or any(isinstance(a, Keyword) for a in args):
            if any(isinstance(a, Keyword) for a in args):
                self.parts = args
            args = (_spelled(args, api_spelling),)
        super().__init__(*args)

    def __reduce__(self):  # a worker's error keeps its parts (and its type) when pickled
        return (type(self), self.parts) if self.parts else super().__reduce__()


class OneLineArgumentParser(argparse.ArgumentParser):
    """argparse whose usage errors are one line, ``PROG: error: MESSAGE (see PROG --help)``,
    with exit status 2 (the command line's and the benchmark's)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class InvalidSystemError(MountoptError, ValueError):
    """A body or mount description that is physically invalid.

    ``key`` names the offending field in problem-file notation (``body.mass``,
    ``mounts[2].stiffness``) so that the file loader can report it.
    """

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)


class UnrestrainedSystemError(InvalidSystemError):
    """The mounts do not hold the body in all six degrees of freedom (K is singular)."""


class IllConditionedSystemError(InvalidSystemError):
    """The modes cannot be computed accurately (eigenvalues spread over too many decades)."""


class ProblemFileError(MountoptError, ValueError):
    """A problem file that cannot be read: missing, not TOML, or invalid content.

    The message is one line: ``path[:line]: key: what is wrong``; ``label`` follows the key
    where it says more (``mounts[2].stiffness (mount 3)``: the key's index counts from 0,
    the tables and the mount's default name from 1).
    """

    def __init__(
        self, path: object, key: str, message: str, line: int | None = None, label: str = ""
    ) -> None:
        self.path = str(path)
        self.key = key
        self.line = line
        self.message = message
        where = self.path if line is None else f"{self.path}:{line}"
        shown = f"{key} ({label})" if label else key
        super().__init__(f"{where}: {shown}: {message}" if key else f"{where}: {message}")


class NoEquilibriumError(MountoptError, ValueError):
    """A static load the mounts' force-deflection curves cannot carry (names case and mount)."""


class MeasuredDataError(ProblemFileError):
    """A measured-data file (modal test) that cannot be used: ``path[:line]: key: problem``.

    ``key`` names the mode or point (``modes[2].shape``), as problem-file errors name keys.
    """


class OutputExistsError(MountoptError, FileExistsError):
    """An output that exists and was not to be replaced (the message says how to)."""


class DesignError(MountoptError, ValueError):
    """Invalid optimisation or study settings (band, groups, mounts, scales, bounds, weights)."""


class ArgumentTypeError(MountoptError, TypeError):
    """An API argument of the wrong type (the message says what was expected)."""


class MissingDependencyError(MountoptError, ImportError):
    """An optional extra is not installed (the message says which ``pip install`` gives it)."""


class SolverError(MountoptError, RuntimeError):
    """A solve that failed outright (not merely inaccurate or infeasible)."""

    def __init__(self, message: str, result: object | None = None) -> None:
        self.result = result
        super().__init__(message)


class MountoptWarning(UserWarning):
    """Base class of mountopt warnings."""


class InaccurateSolutionWarning(MountoptWarning):
    """The solver stopped at an acceptable but not optimal point."""


class PlausibilityWarning(MountoptWarning):
    """An input or result that is valid but unlikely for mounted machinery (units?)."""


class IgnoredOptionWarning(MountoptWarning):
    """An option given that the redesign or study does not read (it changes nothing)."""


class UpdateWarning(MountoptWarning):
    """A model update worth a second look: an ambiguous pairing, a misfit beyond the noise,
    a parameter on its bound."""


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """Return ``"; did you mean 'x'?"`` for the closest choice, or list the valid choices.

    Examples
    --------
    >>> did_you_mean("positon", ["position", "stiffness"])
    "; did you mean 'position'?"
    """
    choices = sorted(set(choices))
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    if close:
        return f"; did you mean {close[0]!r}?"
    return "; valid choices: " + ", ".join(repr(c) for c in choices)


def check_seed(seed: object) -> None:
    """Refuse a seed numpy's generators cannot take (``None`` draws fresh entropy).

    Examples
    --------
    >>> check_seed(-1)
    Traceback (most recent call last):
    ...
    mountopt.errors.DesignError: seed must be a non-negative integer, got -1
    """
    import numbers

    if seed is not None and (
        isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or int(seed) < 0
    ):
        raise DesignError(Keyword("seed"), f" must be a non-negative integer, got {seed!r}")


def check_count(
    name: str | Keyword, value: object, limit: int | None = None, why: str = "", minimum: int = 1
) -> int:
    """A count between ``minimum`` and ``limit`` (if any); the error says why the limit is there.
    ``name`` is a :class:`Keyword` where the count is an option (``starts``).

    Examples
    --------
    >>> check_count("starts", 10, 100_000, "memory")
    10
    >>> check_count("jobs", 0)
    Traceback (most recent call last):
    ...
    mountopt.errors.DesignError: jobs must be a positive integer, got 0
    """
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or int(value) < minimum:
        kind = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        raise DesignError(name, f" must be {kind}, got {value!r}")
    if limit is not None and int(value) > limit:
        raise DesignError(name, f" = {value} is above the limit of {limit:,} ({why})")
    return int(value)


def one_line(text: object) -> str:
    """``text`` with all whitespace runs (newlines too) as single spaces.

    Examples
    --------
    >>> one_line("a    b")
    'a b'
    """
    return " ".join(str(text).split())


def os_error_line(exc: OSError, path: object = None) -> str:
    """``path: what`` for an OS error (a file that cannot be read or written)."""
    if exc.strerror is None:  # raised with a message of ours (e.g. "exists; pass --force")
        return one_line(exc)
    where = exc.filename if exc.filename is not None else (path if path is not None else "")
    if exc.filename2 is not None:
        where = f"{where} -> {exc.filename2}"
    return one_line(f"{where}: {exc.strerror}" if where else exc.strerror)


def user_error_line(exc: BaseException, spell: Spelling = api_spelling) -> str | None:
    """The one-line message of an error that is the user's (bad input, a file that cannot be
    read or written, input nested too deeply), or ``None`` for anything else (a bug).

    The command line prints it after ``mountopt: error:`` (exit status 2), the options it
    names spelled as flags (``spell``, see :class:`Keyword`); the web app shows it inline.
    Neither ever shows a traceback for these.

    Examples
    --------
    >>> user_error_line(DesignError("--band: lo must be below hi"))
    '--band: lo must be below hi'
    >>> user_error_line(KeyError("x")) is None
    True
    """
    if isinstance(exc, MountoptError) and exc.parts:
        return one_line(_spelled(exc.parts, spell))
    if isinstance(exc, MountoptError | FileExistsError):
        return one_line(exc)
    if isinstance(exc, OSError):
        return os_error_line(exc)
    if isinstance(exc, RecursionError):
        return "the input is nested too deeply"
    return None
