"""Command-line bindings as plain data, and the value parsers a binding uses.

A criterion (or a variant) that the command line offers declares its flags as
:class:`Flag` records (name, type, metavar, help, default) and turns the parsed values into
objects in a ``from_cli`` classmethod. Only :mod:`mountopt.cli` turns a :class:`Flag` into
an argparse argument, so the library never imports the command line, and a criterion of
your own gets its flag by declaring it (see :data:`mountopt.criteria.CLI_CRITERIA`).

A flag's ``default`` is the default of the option it sets, written once where that option
is defined (a signature, a dataclass field or a module constant); argparse itself gets
``None``, so "not given" is seen, and the help says ``default ...`` from the same value
(``{default}`` in ``help``).

Examples
--------
>>> f = Flag("--min-separation", "adjacent frequencies at least HZ apart", metavar="HZ")
>>> f.dest
'min_separation'
>>> parse_pairs(["position=2mm"], "--bound", {"position": "length"})
{'position': 0.002}
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from mountopt.errors import DesignError, PlausibilityWarning, did_you_mean

__all__ = [
    "Flag",
    "field_default",
    "parse_pairs",
    "percent_number",
    "percent_value",
    "unit_checked_pairs",
    "warn_unlikely",
    "warn_unlikely_pairs",
]


@dataclass(frozen=True)
class Flag:
    """One command-line flag, as data.

    Parameters
    ----------
    name : str
        ``--the-flag``; its ``dest`` (the key of ``from_cli``'s values) is the name without
        dashes, ``-`` as ``_``.
    help : str
        One phrase; ``{default}`` is replaced by the default (formatted with ``:g`` for
        numbers). Plain text: the command line escapes ``%`` for argparse.
    type : callable or None
        ``float``, ``int``, ``str``; ``None`` for a switch (present or not).
    metavar : str or tuple of str, optional
    nargs : int or "+", optional
        ``"+"``: one or more values, repeated flags extend the list.
    default : optional
        What the option is when the flag is not given (for the help only: ``from_cli``
        receives ``None`` then).
    choices : tuple, optional
    """

    name: str
    help: str
    type: Callable[[str], Any] | None = float
    metavar: str | tuple[str, ...] | None = None
    nargs: int | str | None = None
    default: Any = None
    choices: tuple[Any, ...] | None = None

    def __post_init__(self) -> None:
        if not self.name.startswith("--"):
            raise DesignError(f"a flag's name starts with '--', got {self.name!r}")

    @property
    def dest(self) -> str:
        return self.name.removeprefix("--").replace("-", "_")

    @property
    def help_text(self) -> str:
        """The help with its default filled in."""
        default = self.default
        if isinstance(default, float | int) and not isinstance(default, bool):
            default = f"{default:g}"
        elif isinstance(default, tuple | list):
            default = " ".join(f"{v:g}" if isinstance(v, float | int) else str(v) for v in default)
        return self.help.replace("{default}", str(default))


def field_default(cls: type, name: str) -> Any:
    """The default of a dataclass field (where an option's default is written once)."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    f = fields[name]
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise DesignError(f"{cls.__name__}.{name} has no default")


def warn_unlikely(given: str, meant: str) -> None:
    """A one-line warning for a value that looks like the wrong unit (never an error)."""
    warnings.warn(f"{given}: {meant}", PlausibilityWarning, stacklevel=2)


def percent_number(text: str) -> float:
    """A percentage as typed: ``99`` or ``99%`` (a flag's ``type``; argparse reports a
    ``ValueError`` as an invalid value).

    Examples
    --------
    >>> percent_number("99%"), percent_number("99.5")
    (99.0, 99.5)
    """
    return float(text.strip().removesuffix("%"))


percent_number.__name__ = "percentage"  # argparse: "invalid percentage value: 'x'"


def percent_value(option: str, pct: float) -> float:
    """A percentage from the command line; a value in (0, 1) warns (a fraction?)."""
    if pct is not None and 0 < pct < 1:
        warn_unlikely(f"{option} {pct:g}", f"that is {pct:g} %; a fraction? write {100 * pct:g}")
    return pct


def parse_pairs(
    pairs: list[str] | None, option: str, kinds: Mapping[str, str] | None = None
) -> dict[str, float] | None:
    """Parse ``NAME=VALUE`` pairs (``--scale orientation=5``).

    With ``kinds`` (name -> ``"length"``, ``"angle"``, ``"fraction"`` or ``"percent"``) a
    value may carry a unit (``position=2mm``, ``orientation=0.1rad``, ``stiffness=10%``),
    converted to the option's own unit (m, deg, a fraction, a percentage).
    """
    if not pairs:
        return None
    out: dict[str, float] = {}
    for item in pairs:
        name, sep, value = item.partition("=")
        if not sep:
            raise DesignError(
                f"{option} expects NAME=VALUE pairs (e.g. orientation=5), got {item!r}"
            )
        name = name.strip()
        if name in out:
            raise DesignError(f"{option}: {name} is given twice")
        try:
            out[name] = float(value)
        except ValueError:
            kind = (kinds or {}).get(name)
            if kind is None and kinds:  # a value with a unit, for a name it has no unit for
                hint = did_you_mean(name, kinds)
                raise DesignError(f"{option}: unknown name {name!r}{hint}") from None
            if kind is None:
                raise DesignError(f"{option} {name}: expected a number, got {value!r}") from None
            from mountopt.io.units import parse_quantity

            as_fraction = kind in ("fraction", "percent")
            out[name] = parse_quantity(
                value, "fraction" if as_fraction else kind, f"{option} {name}"
            )
            if kind == "percent":
                out[name] *= 100.0
    return out


def warn_unlikely_pairs(
    option: str, values: Mapping[str, float] | None, kinds: Mapping[str, str]
) -> None:
    """Lengths above 0.5 m, fractions above 1 or percentages below 1 look like a wrong unit."""
    for name, v in (values or {}).items():
        given, kind = f"{option} {name}={v:g}", kinds.get(name)
        if kind == "length" and v > 0.5:  # (a negative value is an error of its own)
            warn_unlikely(given, f"that is {v:g} m; mm? write {name}={v:g}mm")
        elif kind == "fraction" and v > 1:
            warn_unlikely(given, f"that is +-{100 * v:g} %; write {name}={v:g}% for {v:g} %")
        elif kind == "percent" and 0 < v < 1:
            warn_unlikely(given, f"that is {v:g} %; a fraction? write {name}={100 * v:g}")


def unit_checked_pairs(
    pairs: list[str] | None, option: str, kinds: Mapping[str, str]
) -> dict[str, float] | None:
    """:func:`parse_pairs` with units, and a warning where a value looks like the wrong unit."""
    values = parse_pairs(pairs, option, kinds)
    warn_unlikely_pairs(option, values, kinds)
    return values
