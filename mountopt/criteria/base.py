"""What every design criterion shares: its check and its report come from the same rows."""

from __future__ import annotations

import abc
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from mountopt.model.system import MountSystem

__all__ = ["Criterion"]


class Criterion(abc.ABC):
    """Base of the criteria: subclasses give ``build(ctx)`` and ``rows(system, E, values)``.

    Each row is ``{"criterion", "item", "value", "limit", "ok"}``, computed on the final
    design with plain numpy/scipy; ``check`` lists the rows that fail (or returns None),
    ``report`` returns them all (``result.constraints``).
    """

    name = "criterion"
    #: Needs the band (dropped from the penalty solve that reports the best F when a
    #: clear-band problem is infeasible).
    requires_band = False

    @abc.abstractmethod
    def build(self, ctx: Any) -> Iterable[tuple[Any, float, float]]:
        """Constraint rows ``(expression, lower, upper)`` of the NLP."""

    @abc.abstractmethod
    def rows(
        self, system: MountSystem, E: np.ndarray, values: Mapping[str, float]
    ) -> list[dict[str, Any]]:
        """The criterion evaluated on a design with numpy/scipy, one row per item."""

    def check(self, system: MountSystem, E: np.ndarray, values: Mapping[str, float]) -> str | None:
        bad = [
            f"{r['criterion']} {r['item']}: {r['value']:.6g} not {r['limit']}"
            for r in self.rows(system, E, values)
            if not r["ok"]
        ]
        return "; ".join(bad) if bad else None

    def report(
        self, system: MountSystem, E: np.ndarray, values: Mapping[str, float]
    ) -> list[dict[str, Any]]:
        return self.rows(system, E, values)


def row(criterion: str, item: str, value: float, limit: str, ok: bool) -> dict[str, Any]:
    """One report row."""
    return {
        "criterion": criterion,
        "item": item,
        "value": float(value),
        "limit": limit,
        "ok": bool(ok),
    }
