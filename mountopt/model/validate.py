"""Validation of numbers and vectors given by users, with the key they came from."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from mountopt.errors import InvalidSystemError

__all__ = ["number", "vector"]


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
