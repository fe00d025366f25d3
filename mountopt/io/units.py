"""Units of a problem file: a ``[units]`` table, converted to SI once on load, back on save.

Supplier sheets and CAD give mm, N/mm and kg mm^2. A problem file may declare its units in a
``[units]`` table with any subset of the kinds of :data:`UNIT_KEYS`; the values are unit
strings that pint understands (``"mm"``, ``"N/mm"``, ``"kg*mm^2"``, ``"N*s/mm"``,
``"lbf/in"``, ``"rad"``). Which keys a kind converts is declared with each key, in
:mod:`mountopt.io.schema` (``Key.unit``; ``PROBLEM.unit_keys()`` lists them); everything else
stays SI: moments in N m, gravity in m/s^2, frequencies in Hz, speeds in rpm.

pint is imported only when a file (or an option) has units.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Callable, Mapping
from typing import Any

from mountopt.errors import DesignError, did_you_mean

__all__ = [
    "FREQUENCY_UNITS",
    "UNIT_KEYS",
    "check_unit_text",
    "parse_frequency",
    "parse_quantity",
    "scale",
    "unit_factor",
    "unit_factors",
]

#: The kinds a ``[units]`` table may set: the internal unit of each, and what a unit of that
#: kind looks like (for messages). A new kind is one entry here.
UNIT_KEYS: dict[str, tuple[str, str]] = {
    "length": ("m", "a length, e.g. 'mm'"),
    "stiffness": ("N/m", "a stiffness, e.g. 'N/mm'"),
    "mass": ("kg", "a mass, e.g. 'kg' or 'g'"),
    "inertia": ("kg*m^2", "a moment of inertia, e.g. 'kg*mm^2'"),
    "damping": ("N*s/m", "a viscous damping, e.g. 'N*s/mm'"),
    "angle": ("deg", "an angle, e.g. 'deg' or 'rad'"),
    "force": ("N", "a force, e.g. 'N' or 'kN'"),
}
_ANGLES = ("degree", "radian", "arcminute", "arcsecond", "turn", "gradian", "milliradian")


@functools.cache
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


#: Unit text is bounded before pint sees it: pint's parser evaluates what it reads
#: (``m**2**3**4**5`` is ``2**(3**(4**5))``, a number that never finishes) and raises whatever
#: its tokenizer meets (``"m)"``, ``"()"``, ``"m/0"``). A unit is a few words and numbers,
#: ``* / ^ **`` and parentheses: at most this long, nested this deep, each power a plain
#: number of at most this size, never a power of a power.
MAX_UNIT_LENGTH = 64
MAX_UNIT_DEPTH = 2
MAX_UNIT_POWER = 12
_UNIT_CHARS = re.compile(r"[\w .*/^()+\-°%]*")
_POWER = re.compile(r"(\*\*|\^)\s*(\S)")
_POWER_NUMBER = re.compile(r"(?:\*\*|\^)\s*([+-]?\d+(?:\.\d+)?)(?![\d.])")
_POWER_OF_POWER = re.compile(r"(?:\*\*|\^)\s*[+-]?[\d.]+\s*\)*\s*(?:\*\*|\^)")


def check_unit_text(text: str) -> str | None:
    """Why ``text`` cannot be a unit expression (None if it may be one): bounded before any
    parsing (see :data:`MAX_UNIT_LENGTH`).

    Examples
    --------
    >>> check_unit_text("kg*mm^2") is None
    True
    >>> check_unit_text("m**2**3**4**5")
    'a power of a power'
    """
    if len(text) > MAX_UNIT_LENGTH:
        return f"longer than {MAX_UNIT_LENGTH} characters"
    if not text.strip():
        return "empty"
    if not _UNIT_CHARS.fullmatch(text) or not text.isprintable():
        return "a character no unit has"
    depth = 0
    for c in text:
        depth += (c == "(") - (c == ")")
        if depth < 0:
            return "a ')' without its '('"
        if depth > MAX_UNIT_DEPTH:
            return f"parentheses nested more than {MAX_UNIT_DEPTH} deep"
    if depth:
        return "a '(' without its ')'"
    powers = _POWER.findall(text)
    numbers = _POWER_NUMBER.findall(text)
    if len(numbers) != len(powers) or text.rstrip().endswith(("*", "^")):
        return "a power that is not a plain number"
    if any(abs(float(n)) > MAX_UNIT_POWER for n in numbers):
        return f"a power above {MAX_UNIT_POWER}"
    if _POWER_OF_POWER.search(text):
        return "a power of a power"
    return None


def _quantity(*args: Any) -> Any:
    """pint's Quantity of ``args``, or ValueError. pint's parser raises many kinds of
    exception on malformed text (TokenError, AssertionError, ZeroDivisionError, KeyError,
    OverflowError, ...): every one of them means "not a unit" here."""
    text = args[-1]
    why = check_unit_text(text) if isinstance(text, str) else "not text"
    if why:
        raise ValueError(why)
    try:
        return _registry().Quantity(*args)
    except Exception as exc:  # pint's errors have no common base (see the docstring)
        raise ValueError(type(exc).__name__) from None


def unit_factor(text: str, kind: str, kinds: Mapping[str, tuple[str, str]] = UNIT_KEYS) -> float:
    """How many internal units (``kinds[kind][0]``) one ``text`` is; ValueError if not.

    ``kinds`` are the problem file's (:data:`UNIT_KEYS`) unless a table of other columns
    brings its own (a catalogue's rated load in N).

    Examples
    --------
    >>> unit_factor("N/mm", "stiffness")
    1000.0
    >>> unit_factor("m)", "length")
    Traceback (most recent call last):
    ...
    ValueError: 'm)' is not a unit (expected a length, e.g. 'mm'): a ')' without its '('
    >>> unit_factor("kN", "force", {"force": ("N", "a force, e.g. 'kN'")})
    1000.0
    """
    internal, what = kinds[kind]
    try:
        q = _quantity(1.0, text)
    except ValueError as exc:
        detail = f": {exc}" if isinstance(text, str) and check_unit_text(text) else ""
        raise ValueError(f"{text!r} is not a unit (expected {what}){detail}") from None
    try:
        if kind == "angle" and str(q.units) not in _ANGLES:
            raise ValueError
        if kind == "frequency" and "radian" in str(q.to_root_units().units):
            raise ValueError  # rpm, rad/s: a speed (pint's Hz of rpm would count radians)
        factor = float(q.to(internal).magnitude)
    except Exception:  # DimensionalityError, and pint's others (see _quantity)
        raise ValueError(f"{text!r} is not {what}") from None
    if not math.isfinite(factor) or factor <= 0:
        raise ValueError(f"{text!r} is not a usable unit (factor {factor!r})")
    return factor


def unit_factors(table: Mapping[str, Any], error: Callable[[str, str], Exception]) -> dict:
    """Validate a ``[units]`` table; the factor to the internal unit of each key given.

    ``error(key, message)`` builds the exception raised for a bad entry.

    Examples
    --------
    >>> unit_factors({"length": "mm", "stiffness": "N/mm"}, ValueError)
    {'length': 0.001, 'stiffness': 1000.0}
    """
    factors = {}
    for key, value in table.items():
        if key not in UNIT_KEYS:
            raise error(f"units.{key}", "unknown key" + did_you_mean(key, UNIT_KEYS))
        if not isinstance(value, str):
            raise error(f"units.{key}", f"expected a unit string ({UNIT_KEYS[key][1]})")
        try:
            factors[key] = unit_factor(value, key)
        except ValueError as exc:
            raise error(f"units.{key}", str(exc)) from None
    return factors


def scale(value: Any, factor: float, digits: int | None = None) -> Any:
    """``value`` (a number or nested lists of numbers) times ``factor``; others unchanged.

    ``digits`` rounds to that many significant digits (for writing: 0.30984 m is written
    as 309.84 mm, not 309.84000000000003).

    Examples
    --------
    >>> scale([0.30984, [1, True, "x"]], 1000.0, 12)
    [309.84, [1000.0, True, 'x']]
    """
    if isinstance(value, bool):
        return value
    if isinstance(value, int | float):
        out = value * factor if factor >= 1 else value / (1 / factor)
        return float(f"{out:.{digits}g}") if digits else out
    if isinstance(value, list | tuple):
        return [scale(v, factor, digits) for v in value]
    return value  # not a number: the validation after conversion names it


def parse_quantity(text: str, kind: str, what: str) -> float:
    """A command-line value in internal units: a plain number, or a number with a unit.

    ``kind`` is a key of :data:`UNIT_KEYS`, or ``"fraction"`` (``"10%"`` is 0.1).

    Examples
    --------
    >>> parse_quantity("2mm", "length", "--bound position")
    0.002
    >>> parse_quantity("0.005", "length", "--bound position")
    0.005
    >>> parse_quantity("10%", "fraction", "--bound stiffness")
    0.1
    """
    text = text.strip()
    try:
        return float(text)
    except ValueError:
        pass
    if kind == "fraction":
        if text.endswith("%"):
            try:
                return float(text[:-1]) / 100
            except ValueError:
                pass
        raise DesignError(f"{what}: {text!r} is not a fraction (e.g. 0.1 or 10%)")
    quick = _quick_quantity(text, kind)
    if quick is not None:
        if not math.isfinite(quick):
            raise DesignError(f"{what}: {text!r} is beyond floating point")
        return quick
    try:
        q = _quantity(text)
        if not isinstance(q, _registry().Quantity) or q.unitless:
            raise ValueError
        magnitude, unit = float(q.magnitude), str(q.units)
    except (ValueError, TypeError, OverflowError):
        why = check_unit_text(text)
        raise DesignError(
            f"{what}: {text!r} is not a number with a unit (e.g. 2mm, 5deg)"
            + (f": {why}" if why else "")
        ) from None
    try:
        factor = unit_factor(unit, kind)
    except ValueError:
        raise DesignError(f"{what}: {text!r} is not {UNIT_KEYS[kind][1]}") from None
    value = magnitude * factor
    if not math.isfinite(value):
        raise DesignError(f"{what}: {text!r} is beyond floating point")
    return value


#: The units an option is most often given in, per kind, as pint converts them: these skip
#: importing pint (and the scipy it imports, ~0.4 s of CPU) on the command line.
_QUICK_UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": 0.01, "mm": 0.001},
    "angle": {"deg": 1.0},
}


def _quick_quantity(text: str, kind: str) -> float | None:
    """``text`` as a number and one of :data:`_QUICK_UNITS`' units of ``kind``; else None."""
    units = _QUICK_UNITS.get(kind, {})
    number = text.rstrip("abcdefghijklmnopqrstuvwxyz")
    factor = units.get(text[len(number) :])
    if factor is None:
        return None
    try:
        value = float(number)
    except ValueError:
        return None
    return value * factor


#: What :func:`parse_frequency` returns with each value: a frequency or an engine speed.
FREQUENCY_UNITS = ("Hz", "rpm")


def parse_frequency(text: str, what: str) -> tuple[float, str]:
    """A command-line frequency: ``(value, "Hz")``, or an engine speed ``(value, "rpm")``.

    A plain number is Hz. A unit of ``1/time`` (``Hz``, ``kHz``, ``1/min``) is a frequency,
    one of angle per time (``rpm``, ``rps``, ``rad/s``) a speed, given in rpm: a speed is a
    frequency only at an engine order (``f = order * rpm / 60``), and pint's own conversion
    of rpm to Hz counts radians (600 rpm is 62.8 "Hz" there, not 10).

    Examples
    --------
    >>> parse_frequency("13.5", "--band")
    (13.5, 'Hz')
    >>> parse_frequency("600rpm", "--band")
    (600.0, 'rpm')
    >>> parse_frequency("0.6kHz", "--band")
    (600.0, 'Hz')
    """
    text = text.strip()
    try:
        return float(text), "Hz"
    except ValueError:
        pass
    example = "e.g. 9 or 9Hz, or a speed 600rpm"
    try:  # bounded before pint, every pint failure "not a frequency" (as _quantity says)
        q = _quantity(text)
        root = q.to_root_units()
    except (ValueError, TypeError, AttributeError, OverflowError):
        raise DesignError(f"{what}: {text!r} is not a frequency ({example})") from None
    if not isinstance(q, _registry().Quantity):
        raise DesignError(f"{what}: {text!r} is not a frequency ({example})")
    units = dict(root.units._units)
    if units == {"second": -1}:
        return float(root.magnitude), "Hz"
    if units == {"radian": 1, "second": -1}:
        return float(root.magnitude) * 60.0 / (2.0 * math.pi), "rpm"
    raise DesignError(f"{what}: {text!r} is not a frequency or an engine speed ({example})")
