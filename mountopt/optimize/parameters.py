"""NLP parameters: data that change per solve without a rebuild, declared once with a default.

A handle (:class:`NLPParameter`) names a parameter and holds its default; the NLP build asks
the context for its symbol (``ctx.parameter(handle)``) and the checks read its value through
the same handle (``values[handle]``). Criteria declare their own handles the same way.

Examples
--------
>>> values = ParameterValues({F_LO: 9.0})
>>> values[F_LO], values[MARGIN]
(9.0, 0.0)
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "DEADBAND",
    "F_HI",
    "F_LO",
    "MARGIN",
    "SIZE_LIMIT",
    "WEIGHT_A",
    "WEIGHT_B",
    "NLPParameter",
    "ParameterValues",
]


@dataclass(frozen=True)
class NLPParameter:
    """A named NLP parameter with its default (a number, or a tuple for a vector)."""

    name: str
    default: float | tuple[float, ...] = 0.0
    doc: str = ""

    @property
    def size(self) -> int:
        return len(self.default) if isinstance(self.default, tuple) else 1

    def vector(self, value: Any) -> np.ndarray:
        """``value`` as a flat float array of this parameter's size."""
        out = np.asarray(value, dtype=float).ravel()
        if out.size != self.size:
            raise ValueError(f"parameter {self.name}: expected {self.size} values, got {out.size}")
        return out


#: Band edges (Hz); every variant that uses a band reads them.
F_LO = NLPParameter("f_lo", 0.0, "lower edge of the undesirable band (Hz)")
F_HI = NLPParameter("f_hi", 0.0, "upper edge of the undesirable band (Hz)")
#: The paper's weights a (band penalty) and b (size of change); b = 0.01 trades one unit
#: of F (half a frequency at the band centre) for 100 units of sum E^2.
WEIGHT_A = NLPParameter("a", 1.0, "weight of the band penalty F")
WEIGHT_B = NLPParameter("b", 0.01, "weight of the size-of-change penalty S")
DEADBAND = NLPParameter("deadband", 0.0, "dead band A of S (normalised units)")
MARGIN = NLPParameter("margin", 0.0, "Hz kept clear on both sides of the band")
SIZE_LIMIT = NLPParameter("size_limit", 1e12, "upper limit on the size of change S")


class ParameterValues(Mapping[NLPParameter, Any]):
    """Values of NLP parameters by handle; a handle without a value reads its default."""

    def __init__(self, values: Mapping[NLPParameter, Any] | None = None) -> None:
        self._values = dict(values or {})

    def __getitem__(self, handle: NLPParameter) -> Any:
        if handle in self._values:
            return self._values[handle]
        return handle.default

    def __contains__(self, handle: object) -> bool:
        return handle in self._values

    def __iter__(self) -> Iterator[NLPParameter]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def updated(self, other: Mapping[NLPParameter, Any]) -> ParameterValues:
        return ParameterValues({**self._values, **dict(other)})

    def __repr__(self) -> str:
        inner = ", ".join(f"{k.name}={v!r}" for k, v in self._values.items())
        return f"ParameterValues({inner})"
