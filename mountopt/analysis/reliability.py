"""The probability that a design clears the band, under tolerances and the model's uncertainty.

What is uncertain (an :class:`Uncertainty`):

* production tolerances (:class:`~mountopt.analysis.montecarlo.Tolerances`, the names and
  units of ``analyze --tolerance``): every rate of every mount by a fraction of itself,
  every position coordinate (m) and every angle (deg), each ``uniform`` within
  +-tolerance or ``normal`` with the tolerance as one standard deviation;
* optionally correlated rates (``stiffness_correlation``: the rates of one production batch
  move together; every pair of rates, all mounts and axes, has this correlation);
* optionally the model's own uncertainty: the posterior covariance of an updated model
  (:class:`ModelCovariance`, the file ``mountopt update`` writes), normal, on top.

All of it is one random vector ``xi`` of perturbations (:func:`perturbation_names`): per
mount three relative rate changes, three position changes (m) and three angle changes (deg),
then, when the covariance holds body parameters, the body's mass, C.G. and inertia. Its
covariance (:func:`covariance_factor`) is what the first-order spread of the redesign NLP
uses; its draws (:func:`draw_perturbations`) are what the Monte Carlo uses, so both see the
same distribution.

:func:`verify_reliability` is the check of a reliability result: a vectorised Monte Carlo of
the design (100,000 draws by default, in chunks, the eigensolves batched and shared over the
cores) that counts the draws in which every frequency lies outside ``band +- margin`` and
every per-draw check holds, with the 95 % Wilson interval of that probability.

Examples
--------
>>> from mountopt import load_problem
>>> from mountopt.analysis.montecarlo import Tolerances
>>> u = Uncertainty(Tolerances(stiffness=0.05, distribution="normal"))
>>> r = verify_reliability(load_problem("v6_diesel"), u, (9.0, 13.5), samples=2000)
>>> r.probability < 0.01 and r.most_often_mode in (4, 5)
True
"""

from __future__ import annotations

import functools
import math
import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from statistics import NormalDist
from typing import Any

import numpy as np

from mountopt.analysis.montecarlo import Tolerances
from mountopt.errors import (
    DesignError,
    Keyword,
    PlausibilityWarning,
    check_count,
    check_seed,
    did_you_mean,
)
from mountopt.model.assembly import (
    mount_deflections,
    mount_transform,
    rotation_matrix,
    series_rates,
)
from mountopt.model.eigen import eigenvalue_of_hz, hz, whitening
from mountopt.model.system import MOUNT_AXES, MountSystem

__all__ = [
    "BODY_PARAMETERS",
    "TOLERANCE_KINDS",
    "Draws",
    "ModelCovariance",
    "ReliabilityCheck",
    "Uncertainty",
    "covariance_factor",
    "draw_perturbations",
    "drawn_designs",
    "eigenvalue_counts",
    "eigenvalue_gradient",
    "eigenvalue_spread",
    "first_order_spread",
    "mount_gradients",
    "perturbation_names",
    "verify_reliability",
    "wilson_interval",
]

#: What a unit on a ``--tolerance`` value may be (``position=1mm``), per name.
TOLERANCE_KINDS = {"position": "length", "orientation": "angle", "stiffness": "percent"}
#: Per mount, the perturbations in ``xi``: relative rate changes, then m, then deg.
MOUNT_PERTURBATIONS = (*MOUNT_AXES, "x", "y", "z", "theta_x", "theta_y", "theta_z")
#: The body's parameters a covariance may hold, in ``xi``'s order (as ``--fix`` and the
#: covariance file spell them): kg, m, kg m^2 (as the mass matrix holds them).
BODY_PARAMETERS = (
    "body.mass",
    "body.cg.x",
    "body.cg.y",
    "body.cg.z",
    "body.inertia.xx",
    "body.inertia.yy",
    "body.inertia.zz",
    "body.inertia.xy",
    "body.inertia.xz",
    "body.inertia.yz",
)
_INERTIA_INDEX = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
#: Largest Monte Carlo (the draws are processed in chunks: memory stays flat).
MAX_SAMPLES = 10_000_000
#: Draws per chunk: a chunk's arrays stay in the cache-friendly tens of megabytes.
CHUNK = 10_000
#: 95 % two-sided normal quantile of the probability's interval.
Z95 = NormalDist().inv_cdf(0.975)
#: A drawn rate never falls below this fraction of its nominal (a normal draw can cross zero).
MIN_RATE_FRACTION = 1e-3


# --- the model's own uncertainty ------------------------------------------------------------
@dataclass(frozen=True)
class ModelCovariance:
    """The covariance of a model's parameters (names as ``--fix`` spells them), as plain data.

    ``values`` are the parameters as the model holds them (a rate in N/m, a stiffness factor,
    m, deg, kg, kg m^2); ``matrix`` their covariance in those units; ``source`` names the file
    in errors. A rate's uncertainty is taken relative to its value (its coefficient of
    variation), so a redesigned rate keeps the relative uncertainty of the measured one;
    positions, angles and the body's parameters are absolute.
    """

    names: tuple[str, ...]
    values: tuple[float, ...]
    matrix: tuple[tuple[float, ...], ...]
    source: str = "<covariance>"
    #: How many parameter combinations the test determined (the file's ``rank``; None: not
    #: said). The spread of the others is the fit's prior, an assumption.
    rank: int | None = None

    def __post_init__(self) -> None:
        n = len(self.names)
        m = np.asarray(self.matrix, dtype=float)
        if len(self.values) != n or m.shape != (n, n):
            raise DesignError(
                f"{self.source}: {n} parameters need {n} values and a {n} x {n} matrix"
            )
        if not np.all(np.isfinite(m)) or not np.allclose(m, m.T, rtol=1e-9, atol=0.0):
            raise DesignError(f"{self.source}: covariance.matrix: must be finite and symmetric")

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> ModelCovariance:
        """Read the covariance file ``mountopt update`` writes (a one-line error otherwise)."""
        from mountopt.io.covariance import load_covariance

        c = load_covariance(path)
        rank = c.meta.get("rank")
        if rank is not None and (
            isinstance(rank, bool) or not isinstance(rank, int) or not 0 <= rank <= len(c.names)
        ):
            raise DesignError(
                f"{path}: rank: expected a whole number 0..{len(c.names)} (the parameter "
                f"combinations the test determines), got {rank!r}"
            )
        cov = cls(
            tuple(c.names),
            tuple(float(v) for v in c.values),
            tuple(tuple(float(x) for x in row) for row in np.asarray(c.matrix)),
            str(path),
            None if rank is None else int(rank),
        )
        if cov.rank is not None and cov.rank < len(cov.names):
            warnings.warn(
                f"{path}: the test determined {cov.rank} of the {len(cov.names)} parameter "
                "combinations; the spread of the rest is the fit's prior (update --prior), an "
                "assumption: a reliability under it may ask for large changes",
                PlausibilityWarning,
                stacklevel=2,
            )
        return cov

    def to_dict(self) -> dict[str, Any]:
        return {
            "names": list(self.names),
            "values": list(self.values),
            "matrix": [list(r) for r in self.matrix],
            "source": self.source,
            "rank": self.rank,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ModelCovariance:
        try:
            return cls(
                tuple(str(n) for n in d["names"]),
                tuple(float(v) for v in d["values"]),
                tuple(tuple(float(x) for x in r) for r in d["matrix"]),
                str(d.get("source", "<covariance>")),
                None if d.get("rank") is None else int(d["rank"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise DesignError(f"covariance: expected names, values and matrix ({exc})") from None

    @property
    def has_body(self) -> bool:
        return any(n.startswith("body.") for n in self.names)

    def mapping(self, system: MountSystem) -> np.ndarray:
        """``J`` with ``xi = J p`` for a change ``p`` of the file's parameters (one column
        each); a name the design does not have is a one-line error naming the file."""
        names = perturbation_names(system, self.has_body)
        index = {n: i for i, n in enumerate(names)}
        J = np.zeros((len(names), len(self.names)))
        mounts = system.mount_names
        for j, (name, value) in enumerate(zip(self.names, self.values, strict=True)):
            mount, _, what = name.rpartition(".")
            if name in index and what not in MOUNT_AXES:  # positions, angles, the body
                J[index[name], j] = 1.0
            elif mount in mounts and what in (*MOUNT_AXES, "stiffness"):
                if not value > 0:
                    raise DesignError(
                        f"{self.source}: parameter {name!r}: a rate or factor must be positive, "
                        f"got {value:g}"
                    )
                axes = MOUNT_AXES if what == "stiffness" else (what,)
                for axis in axes:  # relative: the coefficient of variation
                    J[index[f"{mount}.{axis}"], j] = 1.0 / value
            else:
                known = [*names, *(f"{m}.stiffness" for m in mounts)]
                hint = did_you_mean(name, known) or (
                    f" (mounts {', '.join(mounts)}; body.mass, body.cg.x, body.inertia.xx, ...)"
                )
                raise DesignError(
                    f"{self.source}: parameter {name!r} is not a parameter of the design{hint}"
                )
        return J

    def check_values(self, system: MountSystem) -> None:
        """Warn where the file's values are not the design's (a covariance of another model)."""
        held = _model_values(system)
        for name, value in zip(self.names, self.values, strict=True):
            mine = held.get(name)
            if mine is None:
                continue
            if not math.isclose(mine, value, rel_tol=1e-6, abs_tol=1e-9):
                warnings.warn(
                    f"{self.source}: {name} is {value:g} there and {mine:g} in the design: "
                    "the covariance belongs to another model (its relative spread is used)",
                    PlausibilityWarning,
                    stacklevel=3,
                )
                return


def _model_values(system: MountSystem) -> dict[str, float]:
    """The design's own value of every parameter a covariance file may name."""
    out: dict[str, float] = {}
    for m in system.mounts:
        for i, axis in enumerate(MOUNT_AXES):
            out[f"{m.name}.{axis}"] = float(m.stiffness[i])
        for i, c in enumerate("xyz"):
            out[f"{m.name}.{c}"] = float(m.position[i])
            out[f"{m.name}.theta_{c}"] = float(m.orientation[i])
        out[f"{m.name}.stiffness"] = 1.0
    body = system.body
    J = np.asarray(body.inertia, dtype=float)
    values = [body.mass, *body.cg, *(J[i, j] for i, j in _INERTIA_INDEX)]
    out.update(zip(BODY_PARAMETERS, map(float, values), strict=True))
    return out


# --- everything uncertain -------------------------------------------------------------------
@dataclass(frozen=True)
class Uncertainty:
    """Production tolerances, the rates' correlation and the model's covariance, together.

    Parameters
    ----------
    tolerances : Tolerances
        ``stiffness`` (a fraction of every rate), ``position`` (m), ``orientation`` (deg) and
        the ``distribution`` (``uniform`` within +-tolerance, ``normal`` with it as sigma).
    stiffness_correlation : float
        ``rho`` in [0, 1]: every pair of rates is correlated by ``rho`` (a production batch).
        Uniform rates keep their uniform marginals (a Gaussian copula whose correlation is
        ``2 sin(pi rho / 6)``, which gives the uniform draws the correlation ``rho``).
    covariance : ModelCovariance, optional
        The model's own uncertainty, normal, added to the tolerances.
    """

    tolerances: Tolerances = field(default_factory=lambda: Tolerances(stiffness=0.0))
    stiffness_correlation: float = 0.0
    covariance: ModelCovariance | None = None

    def __post_init__(self) -> None:
        rho = self.stiffness_correlation
        if isinstance(rho, bool) or not isinstance(rho, int | float) or not 0 <= rho <= 1:
            raise DesignError(f"stiffness correlation must be between 0 and 1, got {rho!r}")
        object.__setattr__(self, "stiffness_correlation", float(rho))

    @property
    def empty(self) -> bool:
        t = self.tolerances
        return not (t.stiffness or t.position or t.orientation) and self.covariance is None

    @property
    def has_body(self) -> bool:
        return self.covariance is not None and self.covariance.has_body

    def check(self, system: MountSystem) -> None:
        """One-line errors for what does not fit ``system`` (and warnings)."""
        if self.empty:
            raise DesignError(
                "no uncertainty: give ", Keyword("tolerance", "..."),
                " (stiffness=PCT position=LEN orientation=DEG) or ", Keyword("covariance", "..."),
            )  # fmt: skip
        if self.covariance is not None:
            self.covariance.mapping(system)
            self.covariance.check_values(system)

    def describe(self) -> str:
        """``normal, one sigma: rates 5 %, positions 1 mm, angles 1 deg; ...``"""
        t = self.tolerances
        parts = [
            f"rates {100 * t.stiffness:g} %" if t.stiffness else "",
            f"positions {1e3 * t.position:g} mm" if t.position else "",
            f"angles {t.orientation:g} deg" if t.orientation else "",
        ]
        shown = ", ".join(p for p in parts if p)
        how = "normal, one sigma" if t.distribution == "normal" else "uniform within +-tolerance"
        text = f"{how}: {shown}" if shown else ""
        if shown and self.stiffness_correlation:
            text += f", rates correlated {self.stiffness_correlation:g}"
        if self.covariance is not None:
            n = len(self.covariance.names)
            text += ("; " if text else "") + f"model covariance of {n} parameters"
            if self.covariance.rank is not None and self.covariance.rank < n:
                text += f" ({self.covariance.rank} determined by the test, the rest its prior)"
        return text

    def to_dict(self) -> dict[str, Any]:
        t = self.tolerances
        return {
            "tolerance": {
                "stiffness": t.stiffness,
                "position": t.position,
                "orientation": t.orientation,
            },
            "distribution": t.distribution,
            "correlation": {"stiffness": self.stiffness_correlation},
            "covariance": None if self.covariance is None else self.covariance.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Uncertainty:
        """From :meth:`to_dict`'s form (a variant's options)."""
        tol = dict(d.get("tolerance") or {})
        unknown = sorted(set(tol) - set(TOLERANCE_KINDS))
        if unknown:
            raise DesignError(
                f"unknown tolerance {unknown[0]!r}" + did_you_mean(unknown[0], TOLERANCE_KINDS)
            )
        corr = dict(d.get("correlation") or {})
        unknown = sorted(set(corr) - {"stiffness"})
        if unknown:
            raise DesignError(
                f"correlation of {unknown[0]!r}: only the rates (stiffness=RHO) are correlated"
            )
        distribution = d.get("distribution") or Tolerances().distribution
        cov = d.get("covariance")
        return cls(
            Tolerances.from_mapping({**tol, "distribution": distribution}),
            corr.get("stiffness", 0.0),
            None if cov is None else ModelCovariance.from_dict(cov),
        )


def perturbation_names(system: MountSystem, body: bool = False) -> list[str]:
    """The entries of ``xi``: ``MOUNT.compression`` ... ``MOUNT.theta_z`` per mount (rates as
    fractions, m, deg), then :data:`BODY_PARAMETERS` if ``body``."""
    names = [f"{m}.{p}" for m in system.mount_names for p in MOUNT_PERTURBATIONS]
    return names + (list(BODY_PARAMETERS) if body else [])


def _spread(t: Tolerances) -> float:
    """A tolerance's standard deviation per unit (uniform +-1: 1/sqrt 3; normal: 1)."""
    return 1.0 / math.sqrt(3.0) if t.distribution == "uniform" else 1.0


def covariance_factor(system: MountSystem, uncertainty: Uncertainty) -> np.ndarray:
    """``F`` with ``cov(xi) = F F^T`` (``n_xi x r``): the tolerances (their variance, the
    rates' common factor of a correlation) and the model's covariance, in ``xi``'s units."""
    n = len(system.mounts)
    body = uncertainty.has_body
    size = 9 * n + (len(BODY_PARAMETERS) if body else 0)
    t = uncertainty.tolerances
    c = _spread(t)
    rho = uncertainty.stiffness_correlation
    cols: list[np.ndarray] = []
    diag = np.zeros(size)
    for m in range(n):
        diag[9 * m : 9 * m + 3] = c * t.stiffness * math.sqrt(1.0 - rho)
        diag[9 * m + 3 : 9 * m + 6] = c * t.position
        diag[9 * m + 6 : 9 * m + 9] = c * t.orientation
    cols.append(np.diag(diag)[:, diag > 0])
    if rho and t.stiffness:
        common = np.zeros(size)
        for m in range(n):
            common[9 * m : 9 * m + 3] = c * t.stiffness * math.sqrt(rho)
        cols.append(common[:, None])
    if uncertainty.covariance is not None:
        cov = uncertainty.covariance
        lam, q = np.linalg.eigh(np.asarray(cov.matrix, dtype=float))
        keep = lam > max(float(lam.max()), 0.0) * 1e-14
        cols.append(cov.mapping(system) @ (q[:, keep] * np.sqrt(lam[keep])))
    return np.hstack(cols) if cols else np.zeros((size, 0))


def draw_perturbations(
    system: MountSystem, uncertainty: Uncertainty, rng: np.random.Generator, n: int
) -> np.ndarray:
    """``n`` draws of ``xi``, ``(n, n_xi)``: the tolerances as their distribution says (and
    correlated as asked), plus the model covariance's normal draws."""
    m = len(system.mounts)
    body = uncertainty.has_body
    xi = np.zeros((n, 9 * m + (len(BODY_PARAMETERS) if body else 0)))
    t = uncertainty.tolerances
    rho = uncertainty.stiffness_correlation
    view = xi[:, : 9 * m].reshape(n, m, 3, 3)  # (draw, mount, rate/position/angle, axis)
    if t.stiffness:
        if rho:
            rz = rho if t.distribution == "normal" else 2.0 * math.sin(math.pi * rho / 6.0)
            common = rng.standard_normal((n, 1, 1))
            z = math.sqrt(rz) * common + math.sqrt(1.0 - rz) * rng.standard_normal((n, m, 3))
            if t.distribution == "uniform":
                from scipy.special import ndtr

                z = 2.0 * ndtr(z) - 1.0
            view[:, :, 0] = t.stiffness * z
        else:
            view[:, :, 0] = t.stiffness * t.draw(rng, (n, m, 3))
    if t.position:
        view[:, :, 1] = t.position * t.draw(rng, (n, m, 3))
    if t.orientation:
        view[:, :, 2] = t.orientation * t.draw(rng, (n, m, 3))
    if uncertainty.covariance is not None:
        cov = uncertainty.covariance
        lam, q = np.linalg.eigh(np.asarray(cov.matrix, dtype=float))
        keep = lam > max(float(lam.max()), 0.0) * 1e-14
        factor = cov.mapping(system) @ (q[:, keep] * np.sqrt(lam[keep]))
        xi += rng.standard_normal((n, int(keep.sum()))) @ factor.T
    return xi


# --- the draws' modes ------------------------------------------------------------------------
@dataclass(eq=False)
class Draws:
    """One chunk of drawn designs: their whitened stiffness ``A = L^-1 K L^-T`` and, on first
    use, their frequencies and energy fractions. What a per-draw check receives."""

    system: MountSystem
    A: np.ndarray = field(repr=False)  # (n, 6, 6)
    linv: np.ndarray = field(repr=False)  # (6, 6), or (n, 6, 6) with the body uncertain

    @cached_property
    def frequencies_hz(self) -> np.ndarray:
        """``(n, 6)``, ascending per draw."""
        return hz(np.linalg.eigvalsh(self.A))

    @cached_property
    def fractions(self) -> np.ndarray:
        """Energy fractions ``(n, 6 DOF, 6 modes)`` of every draw (columns sum to one)."""
        lam, v = np.linalg.eigh(self.A)
        self.__dict__.setdefault("frequencies_hz", hz(lam))
        linv = self.linv
        chol = np.linalg.inv(linv)
        return (np.swapaxes(linv, -1, -2) @ v) * (chol @ v)

    def __len__(self) -> int:
        return int(self.A.shape[0])


def _tridiagonal(A: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Householder tridiagonal form of a stack of symmetric matrices ``(n, k, k)``: its
    diagonal and squared off-diagonal, one array of the ``n`` draws per entry (the batch
    last, so that every step is one vector operation over the draws)."""
    k = A.shape[-1]
    a = [[np.ascontiguousarray(A[:, i, j]) for j in range(k)] for i in range(k)]
    e2 = []
    for c in range(k - 2):
        rows = range(c + 1, k)
        x = [a[i][c] for i in rows]
        alpha = -np.copysign(np.sqrt(sum(xi * xi for xi in x)), x[0])
        v = [x[0] - alpha, *x[1:]]  # H = I - 2 v v^T / |v|^2 maps x to alpha e_1
        norm = np.sqrt(sum(vi * vi for vi in v))
        v = [vi / np.where(norm > 0, norm, 1.0) for vi in v]
        p = [sum(a[i][j] * vj for j, vj in zip(rows, v, strict=True)) for i in rows]
        vp = sum(vi * pi for vi, pi in zip(v, p, strict=True))
        w = [pi - vp * vi for vi, pi in zip(v, p, strict=True)]
        for ii, i in enumerate(rows):  # S <- H S H = S - 2 (v w^T + w v^T)
            for jj in range(ii, len(v)):
                j = c + 1 + jj
                a[i][j] = a[j][i] = a[i][j] - 2.0 * (v[ii] * w[jj] + w[ii] * v[jj])
        e2.append(alpha * alpha)
    e2.append(a[k - 1][k - 2] ** 2)
    return [a[i][i] for i in range(k)], e2


def eigenvalue_counts(A: np.ndarray, shifts: Sequence[float]) -> np.ndarray:
    """How many eigenvalues of each symmetric matrix of a stack ``(n, k, k)`` lie below each
    shift, ``(n, len(shifts))``: Sylvester's inertia of ``A - shift I`` from the Sturm
    sequence of a Householder tridiagonal form, without solving for the eigenvalues.

    Examples
    --------
    >>> eigenvalue_counts(np.diag([1.0, 4.0, 9.0])[None], [0.5, 5.0, 10.0]).tolist()
    [[0, 2, 3]]
    """
    A = np.asarray(A, dtype=float)
    if A.shape[-1] == 1:
        return (A[:, 0, 0][:, None] < np.asarray(shifts)[None, :]).astype(np.int64)
    d, e2 = _tridiagonal(A)
    return np.stack([_count_below(d, e2, float(s)) for s in shifts], axis=1)


def _count_below(d: list[np.ndarray], e2: list[np.ndarray], shift: float) -> np.ndarray:
    """Per draw, how many eigenvalues lie below ``shift``: the negative terms of the Sturm
    sequence of the tridiagonal form (Sylvester's inertia; LAPACK ``dstebz``'s recurrence,
    with its guard against a zero pivot)."""
    pivmin = np.finfo(float).tiny * np.maximum(1.0, np.max(e2, axis=0))
    q = d[0] - shift
    q = np.where(np.abs(q) < pivmin, -pivmin, q)
    count = (q < 0).astype(np.int64)
    for i in range(1, len(d)):
        q = d[i] - shift - e2[i - 1] / q
        q = np.where(np.abs(q) < pivmin, -pivmin, q)
        count += q < 0
    return count


def drawn_designs(system: MountSystem, xi: np.ndarray) -> Draws:
    """The designs of the perturbations ``xi`` (``(n, n_xi)``, :func:`perturbation_names`):
    ``A = L^-1 K L^-T`` of every draw and ``L^-1`` (shared, or per draw with the body).

    ``K = sum_i k_i d_i d_i^T`` over the rows ``d_i`` of each mount's deflection map
    ``D = R^T T`` (the model's :func:`~mountopt.model.assembly.rotation_matrix` and
    :func:`~mountopt.model.assembly.mount_transform`), so ``A`` is ``W^T diag(k) W`` with the
    whitened rows ``W = D L^-T``: a few small products per draw, every mount at once.
    """
    n, m = xi.shape[0], len(system.mounts)
    per = xi[:, : 9 * m].reshape(n, m, 3, 3)
    rates = system.rates[None] * np.maximum(1.0 + per[:, :, 0], MIN_RATE_FRACTION)
    if system.supports is not None:
        rates = series_rates(rates, system.supports[None])
    body = system.body
    cg = np.asarray(body.cg, dtype=float)
    if xi.shape[1] > 9 * m:  # the body's parameters too
        b = xi[:, 9 * m :]
        cg = (cg + b[:, 1:4])[:, None, :]
        mass = np.broadcast_to(system.mass_matrix(), (n, 6, 6)).copy()
        mass[:, :3, :3] += b[:, 0, None, None] * np.eye(3)
        for k, (i, j) in enumerate(_INERTIA_INDEX):
            mass[:, 3 + i, 3 + j] += b[:, 4 + k]
            if i != j:
                mass[:, 3 + j, 3 + i] += b[:, 4 + k]
        try:
            linv = np.linalg.inv(np.linalg.cholesky(mass))
        except np.linalg.LinAlgError:
            raise DesignError(
                "the model covariance draws a body whose mass matrix is not positive definite "
                "(a variance far too large for the mass or inertia)"
            ) from None
        whiten_t = np.swapaxes(linv, -1, -2)[:, None]
    else:
        linv = whitening(system.mass_matrix())
        whiten_t = linv.T
    R = rotation_matrix(system.orientations[None] + per[:, :, 2])  # (n, m, 3, 3)
    T = mount_transform(system.positions[None] + per[:, :, 1] - cg)  # (n, m, 3, 6)
    W = (np.swapaxes(R, -1, -2) @ T) @ whiten_t  # whitened deflection rows, (n, m, 3, 6)
    W = W.reshape(n, 3 * m, 6)
    A = np.swapaxes(W, -1, -2) @ (W * rates.reshape(n, 3 * m)[:, :, None])
    return Draws(system, 0.5 * (A + np.swapaxes(A, -1, -2)), linv)


def _threads() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


# --- the check --------------------------------------------------------------------------------
def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial probability (``k`` of ``n``), 95 % by default.

    Examples
    --------
    >>> lo, hi = wilson_interval(990, 1000)
    >>> round(lo, 4), round(hi, 4)
    (0.9817, 0.9946)
    """
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class ReliabilityCheck:
    """A Monte Carlo of a design: how often every frequency is outside the band (and every
    per-draw check holds), with its 95 % interval.

    ``mode_in_band``: per mode number (the k-th lowest frequency of each draw), the fraction
    of draws with that mode inside ``band +- margin``; ``failures``: per check (``band`` and
    each named per-draw check), the fraction of draws it fails.
    """

    probability: float
    interval: tuple[float, float]
    samples: int
    seed: int | None
    band: tuple[float, float]
    margin: float
    mode_in_band: tuple[float, ...]
    failures: Mapping[str, float]
    time_s: float
    uncertainty: str = ""

    @property
    def most_often_mode(self) -> int | None:
        """The mode (1-based) that falls into the band most often, None if none ever does."""
        k = int(np.argmax(self.mode_in_band))
        return k + 1 if self.mode_in_band[k] > 0 else None

    def meets(self, target: float) -> bool:
        """The rule of a reliability target: not below it beyond sampling error, i.e. the
        upper end of the 95 % interval reaches the target."""
        return self.interval[1] >= target

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON, in percent (``reliability_pct``, ``reliability_ci_pct``, ...)."""
        return {
            "reliability_pct": 100.0 * self.probability,
            "reliability_ci_pct": [100.0 * self.interval[0], 100.0 * self.interval[1]],
            "samples": self.samples,
            "seed": self.seed,
            "band_hz": list(self.band),
            "margin_hz": self.margin,
            "mode_in_band_pct": [100.0 * p for p in self.mode_in_band],
            "most_often_in_band_mode": self.most_often_mode,
            "failures_pct": {k: 100.0 * v for k, v in self.failures.items()},
            "time_s": self.time_s,
            "uncertainty": self.uncertainty,
        }


#: ``check(draws) -> bool array``: a per-draw requirement besides the band.
DrawCheck = Callable[[Draws], np.ndarray]


def verify_reliability(
    system: MountSystem,
    uncertainty: Uncertainty,
    band: Sequence[float],
    margin: float = 0.0,
    *,
    samples: int = 100_000,
    seed: int | None = 0,
    checks: Mapping[str, DrawCheck] | None = None,
    threads: int | None = None,
) -> ReliabilityCheck:
    """The probability that every frequency lies outside ``(lo - margin, hi + margin)`` and
    every ``checks`` entry holds, by a Monte Carlo of ``samples`` draws.

    The draws come in chunks of :data:`CHUNK`, each from its own generator spawned from the
    seed (``numpy.random.SeedSequence``: the same seed gives the same draws however many
    threads share the chunks); each chunk is drawn, assembled and solved as one batch
    (:class:`Draws`) on one of ``threads`` threads (default: one per core).
    """
    from concurrent.futures import ThreadPoolExecutor

    from mountopt.model.validate import check_band

    samples = check_count("samples", samples, MAX_SAMPLES, "draws are processed in chunks")
    check_seed(seed)
    lo, hi = check_band(band)
    checks = dict(checks or {})
    t0 = time.perf_counter()

    # the band in the eigenvalues' units (rad^2/s^2); no eigenvalue (A is positive definite)
    # lies below an edge at or below 0 Hz
    shifts = [eigenvalue_of_hz(e) if e > 0 else None for e in (lo - margin, hi + margin)]

    def solve(stream: np.random.SeedSequence, n: int) -> tuple[int, np.ndarray, dict[str, int]]:
        xi = draw_perturbations(system, uncertainty, np.random.default_rng(stream), n)
        draws = drawn_designs(system, xi)
        counts = eigenvalue_counts(draws.A, [0.0 if s is None else s for s in shifts])
        below_lo, below_hi = counts[:, 0], counts[:, 1]
        # modes below_lo + 1 .. below_hi (1-based, ascending) lie inside the band
        mode = np.arange(6)[None, :]
        inside = (mode >= below_lo[:, None]) & (mode < below_hi[:, None])
        ok = below_lo == below_hi
        fails = {"band": int((~ok).sum())}
        if checks:
            for name, check in checks.items():
                holds = np.asarray(check(draws), dtype=bool)
                fails[name] = int((~holds).sum())
                ok &= holds
        return int(ok.sum()), inside.sum(axis=0), fails

    sizes = [min(CHUNK, samples - start) for start in range(0, samples, CHUNK)]
    streams = np.random.SeedSequence(seed).spawn(len(sizes))  # one per chunk, wherever it runs
    n_threads = max(1, min(threads or _threads(), len(sizes)))
    with ThreadPoolExecutor(n_threads) as pool:  # numpy's kernels release the GIL
        results = list(pool.map(solve, streams, sizes))
    clear = sum(r[0] for r in results)
    in_band = np.sum([r[1] for r in results], axis=0)
    fails: dict[str, int] = {}
    for r in results:
        for k, v in r[2].items():
            fails[k] = fails.get(k, 0) + v
    return ReliabilityCheck(
        probability=clear / samples,
        interval=wilson_interval(clear, samples),
        samples=samples,
        seed=seed,
        band=(float(lo), float(hi)),
        margin=float(margin),
        mode_in_band=tuple(float(v) / samples for v in in_band),
        failures={k: v / samples for k, v in fails.items()},
        time_s=time.perf_counter() - t0,
        uncertainty=uncertainty.describe(),
    )


# --- first order: the spread of each frequency ------------------------------------------------
@functools.lru_cache(maxsize=64)
def _mount_gradient(cg: tuple[float, ...], support: tuple[float, ...] | None) -> Any:
    """CasADi ``(u, p, k, a) -> d(u^T K_mount u) / d xi_mount`` (9 entries) at ``xi = 0``.

    ``u`` a mode shape, ``p`` the mount's position, ``k`` its own rates, ``a`` its angles;
    ``xi_mount`` its relative rate changes (in series with its support), position (m) and
    angle (deg) changes. By automatic differentiation of the model's deflection map, so the
    first order sees exactly the assembly the analysis uses.
    """
    import casadi as ca

    from mountopt.model.backend import CasadiOps

    u, p, k, a = (ca.SX.sym(n, d) for n, d in (("u", 6), ("p", 3), ("k", 3), ("a", 3)))
    xi = ca.SX.sym("xi", 9)
    rates = series_rates(
        ca.vertcat(*[k[i] * (1 + xi[i]) for i in range(3)]),
        None if support is None else np.array(support),
    )
    d = mount_deflections([p + xi[3:6]], [a + xi[6:9]], u, np.array(cg), CasadiOps())[0]
    q = ca.dot(rates, d * d)
    g = ca.substitute(ca.jacobian(q, xi), xi, ca.DM.zeros(9))
    return ca.Function("mount_gradient", [u, p, k, a], [g.T])


def mount_gradients(system: MountSystem) -> list[Any]:
    """One :func:`_mount_gradient` per mount of ``system`` (its C.G. and each support; built
    once per distinct pair in a process)."""
    cg = tuple(float(c) for c in system.body.cg)
    supports = system.supports
    return [
        _mount_gradient(cg, None if supports is None else tuple(float(x) for x in supports[i]))
        for i in range(len(system.mounts))
    ]


def eigenvalue_gradient(
    system: MountSystem,
    shape: Any,
    eigenvalue: Any,
    positions: Sequence[Any],
    rates: Sequence[Any],
    angles: Sequence[Any],
    body: bool = False,
    functions: Sequence[Any] | None = None,
) -> Any:
    """``d lambda / d xi`` of one mode (a column, CasADi): ``u^T (dK - lambda dM) u`` for the
    mass-normalised ``shape`` ``u`` of a simple eigenvalue ``lambda`` (rad^2/s^2).

    ``positions``, ``rates``, ``angles``: per mount, of the design (numbers or CasADi
    expressions of the design changes); ``body``: also the body's parameters (mass, C.G.,
    inertia). ``functions``: the per-mount gradients (:func:`_mount_gradient`), if built.
    """
    import casadi as ca

    functions = mount_gradients(system) if functions is None else functions
    u = ca.vertcat(shape) if not isinstance(shape, np.ndarray) else ca.DM(shape)
    parts = [
        fn(u, p, k, a) for fn, p, k, a in zip(functions, positions, rates, angles, strict=True)
    ]
    if body:
        ut, ur = u[:3], u[3:]
        cg_part = -sum((g[3:6] for g in parts), ca.DM.zeros(3))  # the arm is p - cg
        inertia = [ur[i] * ur[j] * (1.0 if i == j else 2.0) for i, j in _INERTIA_INDEX]
        parts += [-eigenvalue * ca.sumsqr(ut), cg_part, -eigenvalue * ca.vertcat(*inertia)]
    return ca.vertcat(*parts)


def eigenvalue_spread(
    system: MountSystem, uncertainty: Uncertainty
) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues ``lambda`` (rad^2/s^2, ascending) and their first-order standard deviations
    ``sigma_lambda = |F^T d lambda / d xi|`` (:func:`covariance_factor`,
    :func:`eigenvalue_gradient`)."""
    from mountopt.model.eigen import modes

    lam, u = modes(system.stiffness_matrix(), system.mass_matrix())
    F = covariance_factor(system, uncertainty)
    args = (list(system.positions), list(system.rates), list(system.orientations))
    sigma = np.empty(6)
    for i in range(6):
        g = eigenvalue_gradient(system, u[:, i], lam[i], *args, body=uncertainty.has_body)
        sigma[i] = float(np.linalg.norm(F.T @ np.array(g).ravel()))
    return lam, sigma


def first_order_spread(system: MountSystem, uncertainty: Uncertainty) -> np.ndarray:
    """Standard deviation (Hz) of each natural frequency to first order (ascending modes):
    ``sigma_f = sigma_lambda / (8 pi^2 f)`` (:func:`eigenvalue_spread`).

    Exact for small spreads of simple eigenvalues; the Monte Carlo
    (:func:`verify_reliability`) is the answer for finite ones.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> u = Uncertainty(Tolerances(stiffness=0.05, distribution="normal"))
    >>> first_order_spread(load_problem("v6_diesel"), u).round(2).tolist()
    [0.05, 0.07, 0.08, 0.12, 0.17, 0.26]
    """
    lam, sigma = eigenvalue_spread(system, uncertainty)
    f = hz(lam)
    return sigma / (8.0 * math.pi**2 * np.maximum(f, 1e-300))
