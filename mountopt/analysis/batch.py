"""Vectorised analysis of many designs at once (Monte Carlo, benchmarks, screening).

The same M/K assembly as everything else, on numpy arrays with a leading batch dimension:
``K`` for all designs is built in one pass over the mounts, then ``eigvalsh`` of the stacked
``L^-1 K L^-T`` gives all frequencies.
"""

from __future__ import annotations

import numpy as np

from mountopt.model.assembly import stiffness_matrix
from mountopt.model.eigen import hz, whiten, whitening
from mountopt.model.system import MountSystem

__all__ = ["frequencies_batch"]


def frequencies_batch(
    system: MountSystem,
    positions: np.ndarray | None = None,
    rates: np.ndarray | None = None,
    orientations: np.ndarray | None = None,
    chunk: int = 10_000,
) -> np.ndarray:
    """Natural frequencies (Hz, ascending) of many variants of ``system``.

    Parameters
    ----------
    system : MountSystem
        Supplies the body (mass matrix is shared) and the defaults.
    positions, rates, orientations : arrays ``(N, n_mounts, 3)``, optional
        Per-design mount positions (m), rates (N/m) and angles (deg); omitted ones are the
        system's. At least one gives the batch size ``N``.
    chunk : int
        Designs per vectorised pass (bounds the memory to ~chunk * 1 kB).

    Returns
    -------
    ndarray ``(N, 6)``

    Examples
    --------
    >>> from mountopt import load_problem
    >>> s = load_problem("v6_diesel")
    >>> f = frequencies_batch(s, rates=s.rates[None] * [[[1.0]], [[4.0]]])
    >>> bool(np.allclose(f[1], 2 * f[0]))
    True
    """
    given = [a for a in (positions, rates, orientations) if a is not None]
    if not given:
        raise ValueError("give at least one of positions, rates, orientations")
    n = int(np.shape(given[0])[0])
    linv = whitening(system.mass_matrix())
    out = np.empty((n, 6))
    for start in range(0, n, chunk):
        stop = min(start + chunk, n)
        pos = (
            system.positions[None]
            if positions is None
            else np.asarray(positions[start:stop], dtype=float)
        )
        k = system.rates[None] if rates is None else np.asarray(rates[start:stop], dtype=float)
        ang = (
            system.orientations[None]
            if orientations is None
            else np.asarray(orientations[start:stop], dtype=float)
        )
        m = len(system.mounts)
        K = stiffness_matrix(
            [pos[:, i] for i in range(m)],
            [k[:, i] for i in range(m)],
            [ang[:, i] for i in range(m)],
            system.body.cg,
        )
        K = np.broadcast_to(K, (stop - start, 6, 6))
        out[start:stop] = hz(np.linalg.eigvalsh(whiten(K, linv)))
    return out
