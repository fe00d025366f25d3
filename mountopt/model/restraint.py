"""Is the body held in all six DOF, and can its modes be computed accurately?

Two separate questions, so that a stiff mount is never called "singular":

1. *Restraint* is a question of geometry, not of stiffness size: ``K x = 0`` exactly when
   every loaded mount axis sees no deflection, ``(R^T T x)_a = 0`` for each axis with a
   positive rate. The rank of those unit rows (rotations scaled by the body's size, so m
   and rad weigh alike) tells which motions are free, whatever the rates' magnitudes.
2. *Conditioning*: the eigenvalues of ``L^-1 K L^-T`` are accurate to about
   ``eps * lambda_max``; the lowest frequency is then good to
   ``eps * lambda_max / lambda_min / 2`` (relative). Above :data:`MAX_EIGENVALUE_RATIO` that
   is worse than 1e-4 and the system is reported as ill-conditioned, with the ratio.
"""

from __future__ import annotations

import numpy as np

from mountopt.errors import (
    IllConditionedSystemError,
    InvalidSystemError,
    UnrestrainedSystemError,
)
from mountopt.model.assembly import mount_deflections, mount_stiffness_matrices
from mountopt.model.eigen import whiten, whitening
from mountopt.model.system import DOF_LABELS, MountSystem

__all__ = [
    "FREE_RTOL",
    "MAX_EIGENVALUE_RATIO",
    "check_conditioning",
    "check_finite",
    "check_restrained",
    "describe_motion",
    "free_motions",
]

#: A singular value of the scaled mount-axis rows below this fraction of the largest is a
#: free motion: round-off in unit rows is ~1e-16, and a real (if soft) restraint of a body
#: by mounts placed on it is many orders above.
FREE_RTOL = 1e-9
#: Largest ``lambda_max / lambda_min`` analysed: the lowest frequency is then accurate to
#: about ``2.2e-16 * 9e11 / 2 = 1e-4`` relative (a 1e15 N/m mount on the V-6 gives 2e10).
MAX_EIGENVALUE_RATIO = 9e11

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


def _length_scale(system: MountSystem) -> float:
    arms = system.positions - np.asarray(system.body.cg)
    return max(float(np.abs(arms).max()), 1e-3)


def check_finite(system: MountSystem) -> None:
    """Raise :class:`InvalidSystemError` if M or K overflow (each input is finite, but a
    position of 1e308 m squared is not); names the body or the first mount at fault.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> check_finite(load_problem("v6_diesel"))  # finite: returns None
    """
    s = system
    with np.errstate(all="ignore"):
        if not np.all(np.isfinite(s.mass_matrix())):
            raise InvalidSystemError("body", "the mass matrix overflows: check its magnitudes")
        parts = mount_stiffness_matrices(s.positions, s.rates, s.orientations, s.body.cg)
        for i, k in enumerate(parts):
            if not np.all(np.isfinite(k)):
                raise InvalidSystemError(
                    f"mounts[{i}]",
                    f"mount {s.mounts[i].name!r}: its stiffness matrix overflows (position "
                    "times rate squared is beyond floating point): check the magnitudes (units?)",
                )
        if not np.all(np.isfinite(np.sum(parts, axis=0))):
            raise InvalidSystemError("mounts", "the stiffness matrix overflows: check magnitudes")


def free_motions(system: MountSystem) -> np.ndarray:
    """A basis (columns, ``6 x k``) of the motions no mount resists; ``k = 0`` if held."""
    s = system
    deflection_maps = mount_deflections(s.positions, s.orientations, np.eye(6), s.body.cg)
    rows = [
        d[a]
        for d, m in zip(deflection_maps, s.mounts, strict=True)
        for a in range(3)
        if m.stiffness[a] > 0
    ]
    ell = _length_scale(system)
    scale = np.array([1.0, 1.0, 1.0, ell, ell, ell])
    c = np.array(rows) * scale  # columns in m: rotations times the body's size
    c = c / np.linalg.norm(c, axis=1, keepdims=True)
    _, sigma, vt = np.linalg.svd(c)
    sigma = np.concatenate([sigma, np.zeros(6 - sigma.size)])
    free = sigma <= FREE_RTOL * sigma[0]
    return (vt[free].T * scale[:, None]) if free.any() else np.zeros((6, 0))


def check_restrained(system: MountSystem) -> None:
    """Raise :class:`UnrestrainedSystemError` if some motion is free, naming it.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> check_restrained(load_problem("v6_diesel"))  # holds: returns None
    """
    basis = free_motions(system)
    if basis.shape[1] == 0:
        return
    mass = system.mass_matrix()
    if basis.shape[1] == 1:
        what = "one motion is free: " + describe_motion(basis[:, 0], mass)
    else:
        # Only the subspace is defined; name the DOFs that span it by their
        # (basis-independent) participation diag(B B^T M), B mass-orthonormal.
        chol = np.linalg.cholesky(basis.T @ mass @ basis)
        b = basis @ np.linalg.inv(chol).T
        part = np.diag(b @ b.T @ mass)
        order = [i for i in np.argsort(-part) if part[i] >= 0.1]
        names = ", ".join(_MOTION[DOF_LABELS[i]] for i in order)
        what = f"{basis.shape[1]} motions are free, spanned by {names}"
    raise UnrestrainedSystemError(
        "mounts", f"the mounts do not hold the body in all six DOF (K is singular): {what}"
    )


def check_conditioning(system: MountSystem) -> float:
    """``lambda_max / lambda_min`` of the system; :class:`IllConditionedSystemError` if too large.

    Call after :func:`check_restrained` (a free motion is a different error).
    """
    with np.errstate(all="ignore"):
        mass = system.mass_matrix()
        lam = np.linalg.eigvalsh(whiten(system.stiffness_matrix(), whitening(mass)))
    top = float(np.max(np.abs(lam)))
    if not np.all(np.isfinite(lam)) or lam[0] <= 0 or top / lam[0] > MAX_EIGENVALUE_RATIO:
        ratio = top / lam[0] if lam[0] > 0 else float("inf")
        shown = "unbounded" if not np.isfinite(ratio) else f"{ratio:.3g}"
        raise IllConditionedSystemError(
            "mounts",
            f"ill-conditioned: the eigenvalue ratio lambda_max / lambda_min is {shown} "
            f"(at most {MAX_EIGENVALUE_RATIO:.0e} can be analysed to 1e-4); check the "
            "magnitudes of mass, inertia and rates (units?)",
        )
    return top / float(lam[0])
