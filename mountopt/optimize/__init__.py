"""Optimisation of mount positions, stiffnesses and orientations with CasADi and IPOPT."""

from mountopt.optimize.design import DEFAULT_SCALES, GROUPS, DesignSpace
from mountopt.optimize.result import OptimizationResult
from mountopt.optimize.solve import DEFAULT_WEIGHTS, Redesign, optimize

__all__ = [
    "DEFAULT_SCALES",
    "DEFAULT_WEIGHTS",
    "GROUPS",
    "DesignSpace",
    "OptimizationResult",
    "Redesign",
    "optimize",
]
