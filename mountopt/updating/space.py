"""What a model update may change: the fit groups, their priors and bounds, as one vector.

The fitted vector ``theta`` is in prior standard deviations: ``theta_j = (p_j - p0_j) /
sigma_j``, so the prior's residual is ``theta`` itself (for the inertia tensor, see below) and
every entry is of order one. Its parts:

* the mount groups of :class:`~mountopt.model.design.DesignSpace` (``position``,
  ``stiffness``, ``rates``, ``orientation``) with the priors as scales: the same design space,
  parameter names, ``--fix`` spelling, packaging boxes and bounds as a redesign;
* ``added``: the rates of every mount marked ``fit = true`` (a hose at a known point), one
  factor per axis on its first guess, prior 100 %;
* ``inertia``: mass, C.G. and the inertia tensor, kept a physical rigid body. The tensor is
  written as ``J = tr(S) I - S`` with the second moment of the mass ``S = C C^T`` (``C``
  lower triangular): every ``C`` gives a tensor some rigid body has (``J1 + J2 >= J3``), so no
  iterate can leave physics. Its prior acts on the six entries of ``J`` (10 % of the mean
  principal moment), and they are what is reported.

``K(theta)``, ``M(theta)`` and the C.G. are CasADi expressions of the one assembly
(:func:`mountopt.model.assembly.stiffness_matrix`), so their derivatives are exact.

A system with force-deflection curves is fitted at its operating point (the test measured
the mounted engine under its weight, or the named load case ``at``): ``K`` is the tangent
stiffness ``K_t(theta, x)`` at the equilibrium ``x(theta)`` (Newton on the exact curves, the
analysis' :func:`~mountopt.analysis.static.static_deflection`), and its derivative the total
one, ``dK_t/dtheta + dK_t/dx dx/dtheta`` with ``dx/dtheta = -K_t^-1 dr/dtheta`` from the
equilibrium residual ``r`` (:mod:`mountopt.model.nonlinear`): a rate factor scales the whole
curve and moves the preload, and the fit sees both. The body's mass, C.G. and inertia are not
fitted there (they move the load and the curves' reference), nor a curve on a support in
series (as in the redesign NLP); both are one-line errors.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from mountopt.errors import DesignError, Keyword, did_you_mean
from mountopt.model.assembly import stiffness_matrix
from mountopt.model.design import DesignSpace
from mountopt.model.system import MOUNT_AXES, Body, MountSystem

__all__ = [
    "DEFAULT_BOUNDS",
    "DEFAULT_PRIORS",
    "FIT_GROUPS",
    "FitParameter",
    "FitSpace",
    "default_fit",
]

#: Groups ``--fit`` takes: the redesign's four plus the body's inertia.
FIT_GROUPS = ("rates", "stiffness", "orientation", "position", "inertia")
MOUNT_GROUPS = ("position", "stiffness", "rates", "orientation")
#: What a fit varies when not told: the rates of every mount (see :func:`default_fit`).
DEFAULT_FIT = ("rates",)
#: Prior standard deviations around the nominal model: rates and stiffness as fractions,
#: angles in deg, positions and C.G. in m, mass as a fraction, the inertia entries as a
#: fraction of the mean principal moment, ``added`` elements as a fraction of their guess.
DEFAULT_PRIORS: Mapping[str, float] = {
    "rates": 0.30,
    "stiffness": 0.30,
    "orientation": 10.0,
    "position": 0.010,
    "added": 1.0,
    "mass": 0.05,
    "cg": 0.010,
    "inertia": 0.10,
}
#: Hard limits on ``|change|`` of the mount groups (m, fraction, deg); rates also stay above
#: 5 % of nominal (the redesign's floor).
DEFAULT_BOUNDS: Mapping[str, float] = {
    "position": 0.05,
    "stiffness": 4.0,
    "rates": 4.0,
    "orientation": 45.0,
}
#: How far the body's parameters may go, in prior standard deviations (mass 5 % -> +-40 %).
BODY_BOUND_SIGMAS = 8.0
#: Fitted elements stay between these factors of their first guess.
ADDED_RANGE = (1e-3, 50.0)
GROUP_UNIT = {
    "rates": "N/m",
    "stiffness": "factor",
    "orientation": "deg",
    "position": "m",
    "added": "N/m",
    "mass": "kg",
    "cg": "m",
    "inertia": "kg m^2",
}
INERTIA_ENTRIES = (
    ("xx", 0, 0),
    ("yy", 1, 1),
    ("zz", 2, 2),
    ("xy", 0, 1),
    ("xz", 0, 2),
    ("yz", 1, 2),
)


def default_fit(system: MountSystem) -> tuple[str, ...]:
    """The groups fitted when none are given: :data:`DEFAULT_FIT`, or none when the model has
    mounts marked ``fit = true`` (then only those elements' rates are fitted: the unknowns a
    user marked, not every mount besides).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> default_fit(load_problem("v6_diesel"))
    ('rates',)
    """
    return () if any(m.fit for m in system.mounts) else DEFAULT_FIT


@dataclass(frozen=True)
class FitParameter:
    """One reported parameter: its name (``--fix`` spelling), group, unit and nominal value."""

    name: str
    group: str
    unit: str
    nominal: float
    prior_std: float  # in the parameter's unit


def _split_fix(fix: Sequence[str]) -> tuple[list[str], set[str]]:
    """``--fix`` items for the mounts (the design space's) and for the body (``body.*``)."""
    mounts, body = [], set()
    for item in fix:
        if item == "body" or item.startswith("body."):
            body.add(item)
        else:
            mounts.append(item)
    return mounts, body


BODY_FIX = ("body", "body.mass", "body.cg", "body.cg.x", "body.cg.y", "body.cg.z", "body.inertia")


class FitSpace:
    """The parameters of a model update and the model as a function of them.

    Parameters
    ----------
    system : MountSystem
        The nominal model; mounts with ``fit = true`` are added elements.
    fit : sequence of str, optional
        Groups: ``rates`` (per axis), ``stiffness`` (per mount), ``orientation``,
        ``position``, ``inertia``. Added elements are always fitted. Default
        :func:`default_fit`.
    mounts : sequence of str, optional
        Mounts whose groups are fitted (default every mount not marked ``fit``).
    fix : sequence of str, optional
        As in a redesign (``1.x``, ``3.theta_z``, ``2.lateral``, ``2.orientation``, ``2``),
        plus ``body.mass``, ``body.cg``, ``body.cg.x``, ``body.inertia``.
    priors, bounds : mapping, optional
        Overrides of :data:`DEFAULT_PRIORS` and :data:`DEFAULT_BOUNDS`.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> space = FitSpace(load_problem("v6_diesel"), ["rates"])
    >>> space.size, space.names[:3]
    (12, ['1.compression', '1.lateral', '1.fore_aft'])
    """

    def __init__(
        self,
        system: MountSystem,
        fit: Sequence[str] | None = None,
        mounts: Sequence[str] | None = None,
        fix: Sequence[str] = (),
        priors: Mapping[str, float] | None = None,
        bounds: Mapping[str, float] | None = None,
        at: str | None = None,
    ) -> None:
        from mountopt.analysis.operating_point import check_case

        #: The load case of the operating point (``"gravity"`` unless named); it matters
        #: only for a system with curves.
        self.case = check_case(system, at)
        if fit is None:
            fit = default_fit(system)
        fit = (fit,) if isinstance(fit, str) else tuple(fit)
        for g in fit:
            if g not in FIT_GROUPS:
                hint = did_you_mean(g, FIT_GROUPS)
                raise DesignError(Keyword("fit"), f": unknown group {g!r}{hint}")
        self.system = system
        self.fit = tuple(g for g in FIT_GROUPS if g in fit)
        self.priors = dict(DEFAULT_PRIORS)
        for g, v in dict(priors or {}).items():
            if g not in DEFAULT_PRIORS:
                hint = did_you_mean(g, DEFAULT_PRIORS)
                raise DesignError(Keyword("priors"), f": unknown group {g!r}{hint}")
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise DesignError(f"prior for {g!r} must be a positive number, got {v!r}")
            self.priors[g] = float(v)
        self.bounds = dict(DEFAULT_BOUNDS)
        for g, v in dict(bounds or {}).items():
            if g not in DEFAULT_BOUNDS:
                hint = did_you_mean(g, DEFAULT_BOUNDS)
                raise DesignError(Keyword("bounds"), f": unknown group {g!r}{hint}")
            self.bounds[g] = float(v)
        mount_fix, body_fix = _split_fix(tuple(fix))
        for item in body_fix:
            if item not in BODY_FIX:
                hint = did_you_mean(item, BODY_FIX)
                raise DesignError(Keyword("fix"), f" {item!r}: unknown body parameter{hint}")
        for item in mount_fix:  # the design space checks the rest; the mount always
            mount = item.rpartition(".")[0] or item
            if item not in system.mount_names and mount not in system.mount_names:
                hint = did_you_mean(mount, system.mount_names)
                body = did_you_mean(item, BODY_FIX)  # "mass": body.mass
                if body.startswith("; did you") and not hint.startswith("; did you"):
                    hint = body
                raise DesignError(Keyword("fix"), f" {item!r}: unknown mount {mount!r}{hint}")
        added = [i for i, m in enumerate(system.mounts) if m.fit]
        ordinary = [m.name for m in system.mounts if not m.fit]
        chosen = ordinary if mounts is None else list(mounts)
        for name in chosen:
            if name not in system.mount_names:
                hint = did_you_mean(name, system.mount_names)
                raise DesignError(Keyword("mounts"), f": unknown mount {name!r}{hint}")
        groups = [g for g in MOUNT_GROUPS if g in self.fit]
        self.mount_space: DesignSpace | None = None
        if groups and chosen:
            try:
                self.mount_space = DesignSpace(
                    system,
                    vary=groups,
                    mounts=chosen,
                    scales={g: self.priors[g] for g in groups},
                    bounds={g: self.bounds[g] for g in groups},
                    fix=mount_fix,
                )
            except DesignError as exc:
                if "nothing left to vary" not in str(exc):
                    raise
        # added elements: one factor per axis with a nonzero guess, unless fixed
        held = set(mount_fix)
        self.added: list[tuple[int, int]] = []
        for i in added:
            m = system.mounts[i]
            if m.name in held:
                continue
            for a, axis in enumerate(MOUNT_AXES):
                if m.stiffness[a] > 0 and f"{m.name}.{axis}" not in held:
                    self.added.append((i, a))
        self.body_parts: list[str] = []  # mass, cg.x, cg.y, cg.z, inertia
        if "inertia" in self.fit and "body" not in body_fix:
            if "body.mass" not in body_fix:
                self.body_parts.append("mass")
            for c in "xyz":
                if "body.cg" not in body_fix and f"body.cg.{c}" not in body_fix:
                    self.body_parts.append(f"cg.{c}")
            if "body.inertia" not in body_fix:
                self.body_parts.append("inertia")
        if self.size == 0:
            raise DesignError(
                "nothing to fit: name groups with ", Keyword("fit", "[...]"), " (rates, stiffness, "
                "orientation, position, inertia) or mark an element fit = true",
            )  # fmt: skip
        if system.has_curves:
            self._check_operating_point()

    def _check_operating_point(self) -> None:
        """One-line errors for what a fit at an operating point does not take."""
        if self.body_parts:
            raise DesignError(
                "fit inertia: the body's mass, C.G. and inertia are not fitted on a system "
                "with force-deflection curves (they move the operating point); fit rates, "
                "stiffness, orientation or position, or ",
                Keyword("fix", "['body']"),
            )
        for m in self.system.mounts:
            if m.curve and m.support_stiffness is not None:
                raise DesignError(
                    f"mount {m.name!r}: a force-deflection curve on a support in series is not "
                    "in the fit (the analysis takes it); give the support as a rigid one or the "
                    "axis a linear rate to fit"
                )

    @property
    def is_operating(self) -> bool:
        """True where the fit is at an operating point (a system with curves)."""
        return self.system.has_curves

    # --- the vector ------------------------------------------------------------------------
    @property
    def n_mount(self) -> int:
        return 0 if self.mount_space is None else self.mount_space.size

    @property
    def n_body(self) -> int:
        return sum(6 if p == "inertia" else 1 for p in self.body_parts)

    @property
    def size(self) -> int:
        return self.n_mount + len(self.added) + self.n_body

    @cached_property
    def parameters(self) -> list[FitParameter]:
        """The reported parameters, one per entry of ``theta``, in its order."""
        out = []
        system = self.system
        for p in [] if self.mount_space is None else self.mount_space.parameters:
            if p.group == "rates":
                k0 = system.mounts[p.mount_index].stiffness[p.axes[0]]
                out.append(FitParameter(f"{p.mount}.{p.name}", "rates", "N/m", k0, p.scale * k0))
            elif p.group == "stiffness":
                out.append(
                    FitParameter(f"{p.mount}.stiffness", "stiffness", "factor", 1.0, p.scale)
                )
            else:
                unit = GROUP_UNIT[p.group]
                out.append(FitParameter(f"{p.mount}.{p.name}", p.group, unit, p.initial, p.scale))
        for i, a in self.added:
            m = system.mounts[i]
            k0 = m.stiffness[a]
            prior = self.priors["added"] * k0
            out.append(FitParameter(f"{m.name}.{MOUNT_AXES[a]}", "added", "N/m", k0, prior))
        body = system.body
        for part in self.body_parts:
            if part == "mass":
                prior = self.priors["mass"] * body.mass
                out.append(FitParameter("body.mass", "mass", "kg", body.mass, prior))
            elif part.startswith("cg."):
                c = "xyz".index(part[-1])
                out.append(FitParameter(f"body.{part}", "cg", "m", body.cg[c], self.priors["cg"]))
            else:
                j = body.inertia_matrix
                for name, r, c in INERTIA_ENTRIES:
                    out.append(
                        FitParameter(
                            f"body.inertia.{name}", "inertia", "kg m^2", float(j[r, c]),
                            self.inertia_prior,
                        )
                    )  # fmt: skip
        return out

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    @property
    def groups(self) -> list[str]:
        return [p.group for p in self.parameters]

    @cached_property
    def inertia_prior(self) -> float:
        """Prior std of each inertia entry (kg m^2): a fraction of the mean principal moment."""
        return self.priors["inertia"] * float(np.trace(self.system.body.inertia_matrix)) / 3.0

    @cached_property
    def _chol0(self) -> np.ndarray:
        j = self.system.body.inertia_matrix
        s = 0.5 * np.trace(j) * np.eye(3) - j
        # a flat body (J1 + J2 = J3) has a singular S: a whisker of thickness keeps C defined
        s = s + 1e-9 * np.trace(j) * np.eye(3)
        return np.linalg.cholesky(s)

    @property
    def _chol_scale(self) -> float:
        # one unit of theta moves J by about one prior std: dJ ~ 2 |C| dC
        return self.inertia_prior / (2.0 * float(np.sqrt(np.max(np.diag(self._chol0) ** 2))))

    @cached_property
    def lower(self) -> np.ndarray:
        lo, _ = self._bounds
        return lo

    @cached_property
    def upper(self) -> np.ndarray:
        _, hi = self._bounds
        return hi

    @cached_property
    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = [], []
        if self.mount_space is not None:
            lo += list(self.mount_space.lower)
            hi += list(self.mount_space.upper)
        s = self.priors["added"]
        for _ in self.added:
            lo.append((ADDED_RANGE[0] - 1.0) / s)
            hi.append((ADDED_RANGE[1] - 1.0) / s)
        lo += [-BODY_BOUND_SIGMAS] * self.n_body
        hi += [BODY_BOUND_SIGMAS] * self.n_body
        if "mass" in self.body_parts:  # the mass stays above a fifth of nominal
            k = self.n_mount + len(self.added)
            lo[k] = max(lo[k], (0.2 - 1.0) / self.priors["mass"])
        return np.array(lo, dtype=float), np.array(hi, dtype=float)

    # --- the model as a function of theta --------------------------------------------------
    def design(self, theta: Any) -> dict[str, Any]:
        """Positions, rates, angles (per mount), mass, C.G. and inertia for ``theta``
        (CasADi or numpy, the same code)."""
        symbolic = type(theta).__module__.startswith("casadi")
        if symbolic:
            import casadi as ca

            vec = ca.vertcat

            def part(a: int, b: int) -> Any:
                return theta[a:b]
        else:
            theta = np.asarray(theta, dtype=float)

            def vec(*xs: Any) -> Any:
                return np.array(xs, dtype=object)

            def part(a: int, b: int) -> Any:
                return theta[a:b]

        system = self.system
        nm = self.n_mount
        if self.mount_space is not None:
            positions, rates, angles = self.mount_space.design_arrays(part(0, nm))
            positions, rates, angles = list(positions), list(rates), list(angles)
        else:
            positions = [_const(m.position, symbolic) for m in system.mounts]
            rates = [_const(m.stiffness, symbolic) for m in system.mounts]
            angles = [_const(m.orientation, symbolic) for m in system.mounts]
        s = self.priors["added"]
        by_mount: dict[int, dict[int, Any]] = {}
        for j, (i, a) in enumerate(self.added):
            by_mount.setdefault(i, {})[a] = theta[nm + j]
        for i, axes in by_mount.items():
            k0 = system.mounts[i].stiffness
            rates[i] = vec(*[k0[a] * (1.0 + s * axes[a]) if a in axes else k0[a] for a in range(3)])
        body = system.body
        mass: Any = body.mass
        cg: list[Any] = list(body.cg)
        inertia: Any = body.inertia_matrix
        k = nm + len(self.added)
        for p in self.body_parts:
            if p == "mass":
                mass = body.mass * (1.0 + self.priors["mass"] * theta[k])
                k += 1
            elif p.startswith("cg."):
                c = "xyz".index(p[-1])
                cg[c] = body.cg[c] + self.priors["cg"] * theta[k]
                k += 1
            else:
                inertia = self._inertia(theta, k, symbolic)
                k += 6
        return {
            "positions": positions,
            "rates": rates,
            "angles": angles,
            "mass": mass,
            "cg": vec(*cg) if symbolic else np.array(cg, dtype=float),
            "inertia": inertia,
        }

    def _inertia(self, theta: Any, k: int, symbolic: bool) -> Any:
        """``J = tr(S) I - S``, ``S = C C^T``, ``C = C0 + scale * lower(theta[k:k+6])``."""
        idx = [(0, 0), (1, 1), (2, 2), (1, 0), (2, 0), (2, 1)]
        if symbolic:
            import casadi as ca

            C = ca.SX(ca.DM(self._chol0))
            for n, (r, c) in enumerate(idx):
                C[r, c] = self._chol0[r, c] + self._chol_scale * theta[k + n]
            S = C @ C.T
            return ca.trace(S) * ca.DM.eye(3) - S
        C = self._chol0.copy()
        for n, (r, c) in enumerate(idx):
            C[r, c] += self._chol_scale * theta[k + n]
        S = C @ C.T
        return np.trace(S) * np.eye(3) - S

    @cached_property
    def functions(self) -> Any:
        """CasADi functions of ``theta``: ``(K, M, cg, prior residual, values)`` stacked, alone
        and with its Jacobian (exact). At an operating point (:attr:`is_operating`) they take
        ``(theta, x)`` and give also the equilibrium residual and its Jacobians."""
        import casadi as ca

        th = ca.SX.sym("theta", self.size)
        d = self.design(th)
        if self.is_operating:
            return self._operating_functions(th, d)
        K = stiffness_matrix(d["positions"], d["rates"], d["angles"], d["cg"])
        M = self._mass_matrix(d)
        values = self._values(th, d)
        prior = self._prior(th, values)
        # one stacked output and its Jacobian: two conversions to numpy per call, not ten
        stacked = ca.vertcat(ca.vec(K), ca.vec(M), d["cg"], prior, values)
        return (
            ca.Function("fit_model", [th], [stacked]),
            ca.Function("fit_model_jacobian", [th], [stacked, ca.jacobian(stacked, th)]),
        )

    def _mass_matrix(self, d: Mapping[str, Any]) -> Any:
        import casadi as ca

        inertia = d["inertia"]
        if isinstance(inertia, np.ndarray):
            inertia = ca.DM(inertia)
        zero = ca.SX.zeros(3, 3)
        return ca.blockcat([[d["mass"] * ca.DM.eye(3), zero], [zero, inertia]])

    def _operating_functions(self, th: Any, d: Mapping[str, Any]) -> Any:
        """``(theta, x) -> (stacked, r)`` and its Jacobians in ``theta`` and ``x``: ``K`` is
        the tangent stiffness at ``x``, ``r`` the equilibrium residual under :attr:`case`."""
        import casadi as ca

        from mountopt.model.nonlinear import equilibrium_residual, tangent_stiffness

        x = ca.SX.sym("x", 6)
        laws = _FitDesign(self)
        load = np.asarray(self.system.static_loads()[self.case], dtype=float)
        K = tangent_stiffness(laws, th, x)
        r = equilibrium_residual(laws, th, x, load)
        values = self._values(th, d)
        prior = self._prior(th, values)
        stacked = ca.vertcat(ca.vec(K), ca.vec(self._mass_matrix(d)), d["cg"], prior, values)
        return (
            ca.Function("fit_model", [th, x], [stacked]),
            ca.Function(
                "fit_model_jacobian",
                [th, x],
                [
                    stacked,
                    ca.jacobian(stacked, th),
                    ca.jacobian(stacked, x),
                    ca.jacobian(r, th),
                    ca.jacobian(r, x),
                ],
            ),
        )

    def equilibrium(self, theta: np.ndarray) -> np.ndarray:
        """The C.G. displacement at the operating point of the model at ``theta`` (Newton on
        the exact curves, to the analysis' tolerance).

        Newton starts from the last equilibrium found (a fit asks at nearby ``theta`` one
        evaluation after another: 1-2 iterations instead of 4-5), and from the linear
        model's deflection, as the analysis does, if that start fails."""
        from mountopt.analysis.equilibrium import solve_equilibrium
        from mountopt.errors import NoEquilibriumError

        system = self.system_at(theta)
        load = system.static_loads()[self.case]
        last = getattr(self, "_last_equilibrium", None)
        x = None
        if last is not None:
            with contextlib.suppress(NoEquilibriumError):  # then from the linear start below
                x = solve_equilibrium(system, load, self.case, start=last).displacement
        if x is None:
            x = solve_equilibrium(system, load, self.case).displacement
        self._last_equilibrium = x
        return x

    def _values(self, th: Any, d: Mapping[str, Any]) -> Any:
        """Every reported parameter's value (its unit) as an expression of ``theta``."""
        import casadi as ca

        out = []
        nm = self.n_mount
        for j, p in enumerate(self.parameters):
            if j < nm:
                q = self.mount_space.parameters[j]  # type: ignore[union-attr]
                v = q.value(th[j])
                out.append(v * p.nominal if p.group == "rates" else v)
        for i, a in self.added:
            out.append(d["rates"][i][a])
        k = nm + len(self.added)
        for part in self.body_parts:
            if part == "mass":
                out.append(d["mass"])
                k += 1
            elif part.startswith("cg."):
                out.append(d["cg"]["xyz".index(part[-1])])
                k += 1
            else:
                out += [d["inertia"][r, c] for _, r, c in INERTIA_ENTRIES]
                k += 6
        return ca.vertcat(*out)

    def _prior(self, th: Any, values: Any) -> Any:
        """The prior's residual: ``theta``, but for the inertia entries ``(J - J0) / sigma``."""
        import casadi as ca

        if "inertia" not in self.body_parts:
            return th
        start = self.size - 6 if self.body_parts[-1] == "inertia" else None
        assert start is not None  # inertia is always the last body part
        j0 = np.array([p.nominal for p in self.parameters[start:]])
        return ca.vertcat(th[:start], (values[start:] - j0) / self.inertia_prior)

    def evaluate(self, theta: np.ndarray, jacobian: bool = True) -> dict[str, np.ndarray]:
        """Numbers of :attr:`functions` at ``theta``: K, M, cg, prior, values and (with
        ``jacobian``) their Jacobians ``dK`` (36 x n, column-major vec), ``dM``, ..."""
        value, with_jacobian = self.functions
        theta = np.asarray(theta, dtype=float)
        if self.is_operating:
            x = self.equilibrium(theta)
            if jacobian:
                v, j_th, j_x, r_th, r_x = (a.full() for a in with_jacobian(theta, x))
                # the equilibrium moves with theta: dx/dtheta = -(dr/dx)^-1 dr/dtheta
                v, j = v.ravel(), j_th - j_x @ np.linalg.solve(r_x, r_th)
            else:
                v, j = value(theta, x).full().ravel(), None
        elif jacobian:
            v, j = with_jacobian(theta)
            v, j = v.full().ravel(), j.full()
        else:
            v, j = value(theta).full().ravel(), None
        n = self.size
        cuts = np.cumsum([36, 36, 3, n])
        out: dict[str, np.ndarray] = {}
        for k, part in zip(("K", "M", "cg", "prior", "values"), np.split(v, cuts), strict=True):
            out[k] = part
        if j is not None:
            for k, part in zip(("K", "M", "cg", "prior", "values"), np.split(j, cuts), strict=True):
                out["d" + k] = part
        out["K"] = out["K"].reshape(6, 6, order="F")
        out["M"] = out["M"].reshape(6, 6, order="F")
        return out

    def system_at(self, theta: np.ndarray, **meta: str) -> MountSystem:
        """The updated model for ``theta`` (numbers), as a :class:`MountSystem`."""
        d = self.design(np.asarray(theta, dtype=float))
        system = self.system
        rates = np.array([np.asarray(r, dtype=float) for r in d["rates"]])
        new = system.with_design(
            positions=np.array([np.asarray(p, dtype=float) for p in d["positions"]]),
            rates=rates,
            orientations=np.array([np.asarray(a, dtype=float) for a in d["angles"]]),
            **meta,
        )
        if self.body_parts:
            j = np.asarray(d["inertia"], dtype=float)
            b = system.body
            body = Body(
                mass=float(d["mass"]),
                inertia=0.5 * (j + j.T),
                cg=tuple(float(v) for v in d["cg"]),
                gravity=b.gravity,
                dimensions=b.dimensions,
                crank_axis=b.crank_axis,
                inertia_check=b.inertia_check,
            )
            new = new.replace(body=body)
        return new


class _FitDesign:
    """A fit as :mod:`mountopt.model.nonlinear` reads a design: ``theta`` -> the mounts'
    positions, rates and angles (added elements included), on the nominal system."""

    def __init__(self, space: FitSpace) -> None:
        self.space = space
        self.system = space.system

    def design_arrays(self, theta: Any) -> tuple[Any, Any, Any]:
        d = self.space.design(theta)
        return d["positions"], d["rates"], d["angles"]


def _const(v: Sequence[float], symbolic: bool) -> Any:
    if symbolic:
        import casadi as ca

        return ca.DM(np.asarray(v, dtype=float).reshape(-1, 1))
    return np.asarray(v, dtype=float)
