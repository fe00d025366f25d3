"""Energy decoupling: every mode keeps a share of its kinetic energy in its own DOF."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from mountopt.criteria.assignment import assignment_matrix, start_assignment, symbolic_shares
from mountopt.errors import DesignError
from mountopt.model.system import DOF_LABELS, DOF_NAMES
from mountopt.optimize.check import CheckedDesign
from mountopt.optimize.criterion import Criterion, Row, row
from mountopt.optimize.parameters import NLPParameter, ParameterValues

__all__ = ["SHARE_ATOL", "MinEnergyShare"]

#: Checks on the final design allow this much (fractions of energy): ten times IPOPT's
#: feasibility tolerance, far below engineering resolution.
SHARE_ATOL = 1e-6


class MinEnergyShare(Criterion):
    """Every mode keeps at least ``percent`` of its kinetic energy in its own DOF.

    The DOF of each mode is assigned one-to-one from the start design of each solve (see
    :mod:`mountopt.criteria.assignment`); the constraint is smooth in the lifted
    eigenvectors: ``(L^-T v)_d (L v)_d >= percent / 100``. The check re-assigns the final
    design's modes from its own energy distribution.

    Examples
    --------
    >>> MinEnergyShare(80).fraction
    0.8
    """

    name = "energy_share"

    def __init__(self, percent: float) -> None:
        if (
            isinstance(percent, bool)
            or not isinstance(percent, int | float)
            or not math.isfinite(percent)
            or not 0 < percent < 100
        ):
            raise DesignError(
                f"minimum energy share must be a percentage between 0 and 100, got {percent!r}"
            )
        self.percent = float(percent)
        self.fraction = self.percent / 100.0
        self.limit = NLPParameter("min_energy_share", self.fraction)

    def to_params(self) -> dict[str, Any]:
        return {"percent": self.percent}

    def build(self, ctx: Any) -> Iterable[Row]:
        import casadi as ca

        W = assignment_matrix(ctx)
        shares = symbolic_shares(ctx, ctx.main)
        limit = ctx.parameter(self.limit)
        for k in range(6):
            yield ca.dot(W[k, :].T, shares[:, k]) - limit, 0.0, math.inf

    def start_parameters(self, start: Any) -> dict[NLPParameter, Any]:
        return start_assignment(start)

    def rows(self, design: CheckedDesign, values: ParameterValues) -> list[dict[str, Any]]:
        limit = float(values[self.limit])
        modes = design.modes
        f, dof, own = modes.frequencies_hz, modes.assignment, modes.own_shares
        return [
            row(
                "energy share (%)",
                f"mode {k + 1}: {DOF_NAMES[DOF_LABELS[dof[k]]]}, {f[k]:.3f} Hz",
                100 * own[k],
                f">= {100 * limit:g}",
                own[k] >= limit - SHARE_ATOL,
            )
            for k in range(6)
        ]
