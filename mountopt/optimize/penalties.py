"""The paper's penalties (eqs. 6-8), for numpy arrays and CasADi expressions alike.

``F``: frequency-content penalty. Each natural frequency ``w`` inside the undesirable band
``(w1, w2)`` costs ``1 - cos(2 pi (w - w1) / (w2 - w1))`` (2 at the band centre, 0 at the
edges, continuous with a continuous first derivative); frequencies outside cost nothing.

``S``: size-of-change penalty with a dead band ``A``: ``sum (|E_j| - A)^2`` over the
normalised changes with ``|E_j| > A``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["band_bump", "band_penalty", "count_in_band", "penalty_terms", "size_penalty"]


def _is_casadi(x: Any) -> bool:
    return type(x).__module__.startswith("casadi")


def penalty_terms(frequencies_hz: Any, lo: Any, hi: Any) -> Any:
    """Per-frequency band penalty, same shape as ``frequencies_hz``."""
    if _is_casadi(frequencies_hz) or _is_casadi(lo) or _is_casadi(hi):
        import casadi as ca

        phase = 2.0 * math.pi * (frequencies_hz - lo) / (hi - lo)
        inside = ca.logic_and(frequencies_hz > lo, frequencies_hz < hi)
        return ca.if_else(inside, 1.0 - ca.cos(phase), 0.0)
    f = np.asarray(frequencies_hz, dtype=float)
    inside = (f > lo) & (f < hi)
    return np.where(inside, 1.0 - np.cos(2.0 * math.pi * (f - lo) / (hi - lo)), 0.0)


def band_bump(frequencies_hz: Any, lo: Any, hi: Any) -> Any:
    """A twice continuously differentiable ``p(f)`` with ``2 max(p, 0)^2`` = the paper's term.

    With ``u = (f - lo) / (hi - lo)``: ``p = sin(pi u)`` inside the band, continued by the
    straight lines ``pi u`` below and ``pi (1 - u)`` above (value, slope and curvature match
    at both edges). Since ``1 - cos(2 pi u) = 2 sin(pi u)^2``, the penalty of a frequency is
    ``2 max(p, 0)^2``. The optimiser uses this through an epigraph variable
    ``z >= max(p, 0)``, which keeps every function of the NLP twice differentiable (the
    paper's term itself jumps in curvature at the band edges).

    Examples
    --------
    >>> bool(abs(2 * max(band_bump(10.0, 9.0, 13.5), 0.0) ** 2
    ...          - float(band_penalty([10.0], 9.0, 13.5))) < 1e-12)
    True
    """
    if _is_casadi(frequencies_hz) or _is_casadi(lo) or _is_casadi(hi):
        import casadi as ca

        u = (frequencies_hz - lo) / (hi - lo)
        return ca.if_else(
            u <= 0.0, math.pi * u, ca.if_else(u >= 1.0, math.pi * (1.0 - u), ca.sin(math.pi * u))
        )
    u = (np.asarray(frequencies_hz, dtype=float) - lo) / (hi - lo)
    inner = np.sin(math.pi * np.clip(u, 0.0, 1.0))
    return np.where(u <= 0.0, math.pi * u, np.where(u >= 1.0, math.pi * (1.0 - u), inner))


def band_penalty(frequencies_hz: Any, lo: Any, hi: Any) -> Any:
    """The paper's frequency-content penalty ``F`` (eq. 7), summed over the last axis.

    Examples
    --------
    >>> float(band_penalty([4.0, 11.25, 20.0], 9.0, 13.5))  # one frequency at the centre
    2.0
    """
    terms = penalty_terms(frequencies_hz, lo, hi)
    if _is_casadi(terms):
        import casadi as ca

        return ca.sum1(terms)
    return np.sum(terms, axis=-1)


def size_penalty(E: Any, deadband: float = 0.0) -> Any:
    """The paper's size-of-change penalty ``S`` (eq. 8), summed over the last axis.

    Examples
    --------
    >>> float(size_penalty([0.5, -2.0, 3.0], deadband=1.0))
    5.0
    """
    excess = np.maximum(np.abs(np.asarray(E, dtype=float)) - deadband, 0.0)
    return np.sum(excess**2, axis=-1)


def count_in_band(frequencies_hz: Any, lo: float, hi: float) -> Any:
    """How many frequencies lie strictly inside ``(lo, hi)``."""
    f = np.asarray(frequencies_hz, dtype=float)
    return np.sum((f > lo) & (f < hi), axis=-1)
