"""Units of a problem file: a ``[units]`` table, converted to SI once on load, back on save.

Supplier sheets and CAD give mm, N/mm and kg mm^2. A problem file may declare its units in a
``[units]`` table with any subset of the keys below; the values are unit strings that pint
understands (``"mm"``, ``"N/mm"``, ``"kg*mm^2"``, ``"N*s/mm"``, ``"lbf/in"``, ``"rad"``).
What each key applies to (everything else stays SI: forces in N, moments in N m, gravity in
m/s^2, frequencies in Hz, speeds in rpm):

========== ===================================================================== ==========
key        applies to                                                            default
========== ===================================================================== ==========
length     ``body.cg``, ``body.dimensions``, ``mounts.position``,                m
           ``mounts.limits.{x,y,z}``, ``excitations.point``
stiffness  ``mounts.stiffness``, ``mounts.support_stiffness``,                   N/m
           ``mounts.dynamic.stiffness``, ``mounts.limits.{compression,...}``
mass       ``body.mass``                                                         kg
inertia    ``body.inertia``                                                      kg*m^2
damping    ``mounts.damping``                                                    N*s/m
angle      ``mounts.orientation``, ``mounts.limits.theta_{x,y,z}``               deg
========== ===================================================================== ==========

pint is imported only when a file (or an option) has units.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from typing import Any

from mountopt.errors import DesignError, did_you_mean

__all__ = ["UNIT_KEYS", "convert_problem_data", "parse_quantity", "unit_factor", "unit_factors"]

#: The internal unit of each key, and what a unit of that kind looks like (for messages).
UNIT_KEYS: dict[str, tuple[str, str]] = {
    "length": ("m", "a length, e.g. 'mm'"),
    "stiffness": ("N/m", "a stiffness, e.g. 'N/mm'"),
    "mass": ("kg", "a mass, e.g. 'kg' or 'g'"),
    "inertia": ("kg*m^2", "a moment of inertia, e.g. 'kg*mm^2'"),
    "damping": ("N*s/m", "a viscous damping, e.g. 'N*s/mm'"),
    "angle": ("deg", "an angle, e.g. 'deg' or 'rad'"),
}
_ANGLES = ("degree", "radian", "arcminute", "arcsecond", "turn", "gradian", "milliradian")

_LIMIT_KIND = {
    "x": "length",
    "y": "length",
    "z": "length",
    "compression": "stiffness",
    "lateral": "stiffness",
    "fore_aft": "stiffness",
    "theta_x": "angle",
    "theta_y": "angle",
    "theta_z": "angle",
}


@functools.cache
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


def unit_factor(text: str, kind: str) -> float:
    """How many internal units (``UNIT_KEYS[kind][0]``) one ``text`` is; ValueError if not.

    Examples
    --------
    >>> unit_factor("N/mm", "stiffness")
    1000.0
    """
    import pint

    ureg = _registry()
    try:
        q = ureg.Quantity(1.0, text)
    except (pint.errors.PintError, AttributeError, TypeError, ValueError, SyntaxError):
        raise ValueError(f"{text!r} is not a unit (expected {UNIT_KEYS[kind][1]})") from None
    if kind == "angle" and str(q.units) not in _ANGLES:
        raise ValueError(f"{text!r} is not {UNIT_KEYS[kind][1]}")
    try:
        factor = float(q.to(UNIT_KEYS[kind][0]).magnitude)
    except pint.errors.DimensionalityError:
        raise ValueError(f"{text!r} is not {UNIT_KEYS[kind][1]}") from None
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


def _scaled(value: Any, factor: float, digits: int | None = None) -> Any:
    """``value`` (a number or nested lists of numbers) times ``factor``; others unchanged.

    ``digits`` rounds to that many significant digits (for writing: 0.30984 m is written
    as 309.84 mm, not 309.84000000000003).
    """
    if isinstance(value, bool):
        return value
    if isinstance(value, int | float):
        out = value * factor if factor >= 1 else value / (1 / factor)
        return float(f"{out:.{digits}g}") if digits else out
    if isinstance(value, list | tuple):
        return [_scaled(v, factor, digits) for v in value]
    return value  # not a number: the validation after conversion names it


def convert_problem_data(data: Mapping[str, Any], factors: Mapping[str, float], inverse=False):
    """Problem-file data with every value of a declared unit in internal units (or back).

    ``inverse=True`` converts internal values to the file's units (for writing).

    Examples
    --------
    >>> d = {"body": {"mass": 2.0, "cg": [0.0, 0.0, 100.0]}, "mounts": [{"position": [1, 2, 3]}]}
    >>> convert_problem_data(d, {"length": 0.001})["mounts"][0]["position"]
    [0.001, 0.002, 0.003]
    """
    if not factors:
        return data

    def f(kind: str) -> float:
        x = factors.get(kind, 1.0)
        return 1.0 / x if inverse else x

    out = dict(data)

    def scale(table: Any, key: str, kind: str) -> None:
        if isinstance(table, dict) and key in table and kind in factors:
            table[key] = _scaled(table[key], f(kind), 12 if inverse else None)

    if isinstance(out.get("body"), Mapping):
        body = out["body"] = dict(out["body"])
        scale(body, "mass", "mass")
        scale(body, "inertia", "inertia")
        scale(body, "cg", "length")
        scale(body, "dimensions", "length")
    if isinstance(out.get("mounts"), list):
        mounts = out["mounts"] = [dict(m) if isinstance(m, Mapping) else m for m in out["mounts"]]
        for m in mounts:
            if not isinstance(m, dict):
                continue
            scale(m, "position", "length")
            scale(m, "stiffness", "stiffness")
            scale(m, "support_stiffness", "stiffness")
            scale(m, "damping", "damping")
            scale(m, "orientation", "angle")
            if isinstance(m.get("dynamic"), Mapping):
                m["dynamic"] = dict(m["dynamic"])
                scale(m["dynamic"], "stiffness", "stiffness")
            if isinstance(m.get("limits"), Mapping):
                limits = m["limits"] = dict(m["limits"])
                for k, kind in _LIMIT_KIND.items():
                    scale(limits, k, kind)
    if isinstance(out.get("excitations"), list):
        out["excitations"] = [dict(e) if isinstance(e, Mapping) else e for e in out["excitations"]]
        for e in out["excitations"]:
            scale(e, "point", "length")
    return out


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
    import pint

    try:
        q = _registry().Quantity(text)
    except (pint.errors.PintError, AttributeError, TypeError, ValueError, SyntaxError):
        raise DesignError(
            f"{what}: {text!r} is not a number with a unit (e.g. 2mm, 5deg)"
        ) from None
    if not isinstance(q, _registry().Quantity) or q.unitless:
        raise DesignError(f"{what}: {text!r} is not a number with a unit (e.g. 2mm, 5deg)")
    unit = str(q.units)
    try:
        factor = unit_factor(unit, kind)
    except ValueError:
        raise DesignError(f"{what}: {text!r} is not {UNIT_KEYS[kind][1]}") from None
    return float(q.magnitude) * factor
