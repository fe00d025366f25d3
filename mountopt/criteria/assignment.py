"""Which lifted mode is which DOF: a one-to-one assignment by kinetic energy, per start.

The lifted eigenpair columns of the NLP carry no mode numbers or names. At each start design
the columns are assigned one-to-one to DOF by their energy shares
(:func:`mountopt.model.eigen.assign_modes`); the assignment enters the NLP as a parameter
``W[k, d]`` (1 if column ``k`` is DOF ``d``), so criteria on "the bounce mode" read the right
column. The final design is named again from its own modes (scipy ``eigh``) for the check.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mountopt.model.eigen import assign_modes
from mountopt.optimize.parameters import NLPParameter

__all__ = ["ASSIGNMENT", "assignment_matrix", "start_assignment", "symbolic_shares"]

#: ``W`` flattened row by row: ``W[k, d] = 1`` if lifted column ``k`` is DOF ``d``.
ASSIGNMENT = NLPParameter(
    "assignment", tuple(np.eye(6).ravel().tolist()), "lifted column k is DOF d (6x6, row-major)"
)


def start_assignment(start: Any) -> dict[NLPParameter, tuple[float, ...]]:
    """The assignment parameter at a start point (its lifted columns' energy shares)."""
    dof = assign_modes(start.shares)
    w = np.zeros((6, 6))
    w[np.arange(6), dof] = 1.0
    return {ASSIGNMENT: tuple(w.ravel().tolist())}


def assignment_matrix(ctx: Any) -> Any:
    """6x6 SX matrix ``W[k, d]`` of the assignment parameter."""
    import casadi as ca

    w = ctx.parameter(ASSIGNMENT)
    return ca.vertcat(*[w[6 * k : 6 * k + 6].T for k in range(6)])


def symbolic_shares(ctx: Any, block: Any) -> Any:
    """Energy fractions ``(6 DOF, 6 columns)`` of a lifted block: ``(L^-T v)_i (L v)_i``."""
    from mountopt.model.eigen import whitened_shares

    return whitened_shares(block.V, ctx.linv)
