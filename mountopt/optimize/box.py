"""Boxes of designs and what is known of every design in them, for sure (no NLP).

A discrete search (:mod:`mountopt.optimize.branch_bound`) asks, of a box of normalised
changes ``lower <= E <= upper``, for a lower bound on the objective and for a proof that no
design in it can meet a criterion. What it can know without an NLP is a :class:`DesignBox`:
the box itself, and, when only rates vary in it (the geometry fixed), bounds on every
natural frequency. Those bounds are exact: ``K`` is a sum of positive semi-definite terms,
each a rate times a fixed matrix (a support in series, ``k s / (k + s)``, is increasing in
``k`` too), so ``K(lower) <= K(E) <= K(upper)`` in the Loewner order and, by Courant-Fischer,
each sorted eigenvalue of ``K u = lambda M u`` is non-decreasing in every rate: the k-th
frequency of every design in the box lies between the k-th frequencies of its two extreme
corners. With the geometry free this does not hold and the frequencies are not given; nor
with force-deflection curves (a part's or a mount's): each design has its own equilibrium, and
its modes are at the tangent rates there, which a box's corners do not bound.

The hooks that read a box are :meth:`Criterion.infeasible_within
<mountopt.optimize.criterion.Criterion.infeasible_within>` and :meth:`Variant.objective_bound
<mountopt.optimize.variants.Variant.objective_bound>`. On a box that is one design, with its
own frequencies, a bound is that design's value.

Every array has one row per box (a batch of boxes is checked at once).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FREQUENCY_BOUND_RTOL", "DesignBox"]

#: Corner frequencies are widened by this (relative) before they bound anything: eigh's
#: round-off is ~1e-15 relative, so a proof does not rest on the last digits.
FREQUENCY_BOUND_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class DesignBox:
    """Boxes ``lower <= E <= upper`` (``(B, n)``) and bounds known for every design in them.

    Attributes
    ----------
    lower, upper : ndarray ``(B, n)``
        The normalised changes' bounds.
    f_lower, f_upper : ndarray ``(B, 6)`` or None
        Bounds on each sorted natural frequency (Hz) of every design in the box; None where
        they are not known (the geometry free, or force-deflection curves).
    price : ndarray ``(B,)`` or None
        The least total price of the catalogue parts the box allows (None without prices).
    """

    lower: np.ndarray
    upper: np.ndarray
    f_lower: np.ndarray | None = None
    f_upper: np.ndarray | None = None
    price: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "lower", np.atleast_2d(np.asarray(self.lower, dtype=float)))
        object.__setattr__(self, "upper", np.atleast_2d(np.asarray(self.upper, dtype=float)))
        for name in ("f_lower", "f_upper"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, np.atleast_2d(np.asarray(value, dtype=float)))
        if self.price is not None:
            object.__setattr__(self, "price", np.atleast_1d(np.asarray(self.price, dtype=float)))

    @property
    def size(self) -> int:
        """How many boxes."""
        return int(self.lower.shape[0])

    @property
    def knows_frequencies(self) -> bool:
        return self.f_lower is not None and self.f_upper is not None

    def change_bound(self, deadband: float = 0.0) -> np.ndarray:
        """The least size of change ``S = sum (|E| - A)_+^2`` over each box, ``(B,)``.

        Examples
        --------
        >>> DesignBox([[1.0, -3.0, -1.0]], [[2.0, -2.0, 1.0]]).change_bound().tolist()
        [5.0]
        """
        nearest = np.maximum(np.maximum(self.lower, -self.upper), 0.0)  # |E| nearest to 0
        return np.sum(np.maximum(nearest - deadband, 0.0) ** 2, axis=-1)
