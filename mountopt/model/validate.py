"""Validation of numbers and vectors given by users, with the key they came from."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from mountopt.errors import InvalidSystemError, Keyword

__all__ = ["check_band", "nonnegative", "number", "percentage", "vector"]


def vector(key: str, value: Any, length: int = 3) -> tuple[float, ...]:
    """Validate a finite real vector of a given length and return it as a tuple."""
    if isinstance(value, str | bytes) or not isinstance(value, Iterable):
        raise InvalidSystemError(key, f"expected a list of {length} numbers, got {value!r}")
    items = list(value)
    if len(items) != length:
        raise InvalidSystemError(key, f"expected {length} numbers, got {len(items)}")
    return tuple(number(f"{key}[{i}]", v) for i, v in enumerate(items))


def number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidSystemError(key, f"expected a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise InvalidSystemError(key, f"must be finite, got {out}")
    return out


def check_band(band: Any, what: str = "band") -> tuple[float, float]:
    """Validate a frequency band ``(lo, hi)`` in Hz (``DesignError`` naming ``what``).

    Examples
    --------
    >>> check_band([9, 13.5])
    (9.0, 13.5)
    """
    from mountopt.errors import DesignError

    try:
        if isinstance(band, str | bytes):
            raise TypeError
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise DesignError(f"{what} must be two numbers LO HI (Hz), got {band!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise DesignError(f"{what} edges must be finite, got {lo} {hi}")
    if lo < 0:
        raise DesignError(f"{what} LO must not be negative, got {lo}")
    if lo >= hi:
        raise DesignError(f"{what} LO must be below HI, got LO={lo:g} >= HI={hi:g}")
    return lo, hi


def nonnegative(name: str | Keyword, value: Any, positive: bool = False) -> float:
    """A finite number ``>= 0`` (``> 0`` if ``positive``), else a DesignError naming it
    (a :class:`~mountopt.errors.Keyword` where it is an option: ``margin``)."""
    from mountopt.errors import DesignError

    if isinstance(value, bool):
        raise DesignError(name, f" must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DesignError(name, f" must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        need = "positive" if positive else "non-negative"
        raise DesignError(name, f" must be a {need} finite number, got {v}")
    return v


def percentage(value: Any, what: str) -> float:
    """A percentage strictly between 0 and 100, or a one-line :class:`DesignError`.

    Examples
    --------
    >>> percentage(99, "reliability")
    99.0
    """
    from mountopt.errors import DesignError

    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or not 0 < value < 100
    ):
        raise DesignError(f"{what} must be a percentage between 0 and 100, got {value!r}")
    return float(value)
