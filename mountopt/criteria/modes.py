"""Which mode is which: a one-to-one assignment of modes to DOF by kinetic energy.

Each DOF's energy shares over all modes sum to 100 %, so two modes cannot both be mostly the
same DOF; the assignment that maximises the total dominant share
(:func:`scipy.optimize.linear_sum_assignment`) names every mode by one DOF. It equals "the
DOF with the largest share" whenever every mode has a share above 50 %.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mountopt.model.system import DOF_LABELS, MountSystem

__all__ = ["assign_modes", "assignment_parameters", "energy_shares", "symbolic_shares"]


def energy_shares(u: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Fractions (not %) of each mode's kinetic energy per DOF, ``(6 DOF, 6 modes)``."""
    mu = mass @ u
    return u * mu / np.sum(u * mu, axis=0)


def assign_modes(shares: np.ndarray) -> np.ndarray:
    """DOF index assigned to each mode (columns of ``shares``), one-to-one."""
    from scipy.optimize import linear_sum_assignment

    modes, dofs = linear_sum_assignment(-shares.T)
    out = np.empty(shares.shape[1], dtype=int)
    out[modes] = dofs
    return out


def assignment_name(k: int, d: int) -> str:
    return f"assign_{k}_{DOF_LABELS[d]}"


def assignment_parameters(nlp: Any, V0: np.ndarray) -> dict[str, float]:
    """NLP parameter values ``assign_k_d`` (1 if lifted mode column k is DOF d) at a start."""
    linv = nlp.context.Linv
    chol = np.linalg.inv(linv)
    u = linv.T @ V0
    shares = u * (chol @ V0)  # u_i (M u)_i with M u = L v; columns sum to 1
    dof = assign_modes(shares)
    return {assignment_name(k, d): float(dof[k] == d) for k in range(6) for d in range(6)}


def assignment_symbols(ctx: Any) -> Any:
    """6x6 SX matrix ``W[k, d]`` of the assignment parameters."""
    import casadi as ca

    rows = [
        ca.horzcat(*[ctx.parameter(assignment_name(k, d), 0.0) for d in range(6)]) for k in range(6)
    ]
    return ca.vertcat(*rows)


def symbolic_shares(ctx: Any, block: Any) -> Any:
    """Energy fractions ``(6 DOF, 6 columns)`` of a lifted block: ``(L^-T v)_i (L v)_i``."""
    import casadi as ca

    linv = ca.DM(ctx.Linv)
    chol = ca.DM(np.linalg.inv(ctx.Linv))
    return (linv.T @ block.V) * (chol @ block.V)


def final_assignment(system: MountSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frequencies (Hz), energy fractions and DOF assignment of a design, from eigh."""
    from mountopt.analysis.modal import solve_modes

    lam, u = solve_modes(system.mass_matrix(), system.stiffness_matrix())
    shares = energy_shares(u, system.mass_matrix())
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)
    return f, shares, assign_modes(shares)
