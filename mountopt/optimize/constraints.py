"""Extra constraints of the redesign NLP that are not design criteria of their own.

Each constraint adds rows ``lb <= g(E, V, mu; p) <= ub`` through ``build(ctx)``, may read
NLP parameters (set per solve, so one build serves a sweep), and checks itself on the final
design with plain numpy in ``check(system, E, values)`` (a message if violated, else None).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from mountopt.model.system import MountSystem
from mountopt.optimize.penalties import size_penalty

__all__ = ["SizeLimit"]

#: Slack allowed when a limit is checked on the final design: IPOPT's feasibility
#: tolerance is 1e-8 (absolute, per constraint); these are ten times that, and far below
#: anything of engineering meaning (S = 1e-7 is a change of 3e-4 scale units).
CHECK_RTOL = 1e-7
CHECK_ATOL = 1e-7


class SizeLimit:
    """Size of change ``S(E) <= size_limit`` (parameter ``size_limit``), for epsilon sweeps."""

    name = "size_limit"

    def __init__(self, deadband: float = 0.0) -> None:
        self.deadband = deadband

    def build(self, ctx: Any) -> Iterable[tuple[Any, float, float]]:
        limit = ctx.parameter("size_limit", 1e12)
        yield limit - ctx.size, 0.0, math.inf

    def check(self, system: MountSystem, E: np.ndarray, values: Mapping[str, float]) -> str | None:
        limit = float(values.get("size_limit", 1e12))
        s = float(size_penalty(E, float(values.get("deadband", 0.0))))
        if s > limit * (1 + CHECK_RTOL) + CHECK_ATOL:
            return f"size of change S = {s:.6g} exceeds its limit {limit:.6g}"
        return None
