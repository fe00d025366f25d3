"""Is the body held in all six DOF? If not, say which motion is free."""

from __future__ import annotations

import numpy as np

from mountopt.errors import UnrestrainedSystemError
from mountopt.model.system import DOF_LABELS, MountSystem

__all__ = ["RESTRAINT_RTOL", "check_restrained", "describe_motion"]

#: An eigenvalue of M^-1 K below this fraction of the largest counts as a free motion
#: (a frequency ratio of 1e-5), far above round-off (1e-16) and far below any real mount.
RESTRAINT_RTOL = 1e-10

_MOTION = {
    "x": "translation along x",
    "y": "translation along y",
    "z": "translation along z",
    "rx": "rotation about x",
    "ry": "rotation about y",
    "rz": "rotation about z",
}


def describe_motion(u: np.ndarray, mass_matrix: np.ndarray) -> str:
    """Name a 6-DOF motion by its kinetic-energy shares, largest first.

    For example ``"rotation about z 97%, translation along y 3%"``.
    """
    mu = mass_matrix @ u
    share = 100.0 * u * mu / float(u @ mu)
    order = np.argsort(-np.abs(share))
    parts = [f"{_MOTION[DOF_LABELS[i]]} {share[i]:.0f}%" for i in order if abs(share[i]) >= 5.0]
    return ", ".join(parts[:3])


def check_restrained(system: MountSystem) -> None:
    """Raise :class:`UnrestrainedSystemError` if ``K`` is singular, naming the free motions.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> check_restrained(load_problem("v6_diesel"))  # holds: returns None
    """
    mass = system.mass_matrix()
    chol = np.linalg.cholesky(mass)
    linv = np.linalg.inv(chol)
    a = linv @ system.stiffness_matrix() @ linv.T
    mu, v = np.linalg.eigh(0.5 * (a + a.T))
    top = max(float(np.abs(mu).max()), 1e-300)
    free = np.flatnonzero(mu <= RESTRAINT_RTOL * top)
    if free.size == 0:
        return
    basis = linv.T @ v[:, free]  # mass-normalised free motions
    if free.size == 1:
        what = "one motion is free: " + describe_motion(basis[:, 0], mass)
    else:
        # The free motions are only defined as a subspace; name the DOFs that span it by
        # their (basis-independent) participation diag(U U^T M).
        part = np.diag(basis @ basis.T @ mass)
        order = [i for i in np.argsort(-part) if part[i] >= 0.1]
        names = ", ".join(_MOTION[DOF_LABELS[i]] for i in order)
        what = f"{free.size} motions are free, spanned by {names}"
    raise UnrestrainedSystemError(
        "mounts", f"the mounts do not hold the body in all six DOF (K is singular): {what}"
    )
