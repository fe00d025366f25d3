"""The forced response inside the NLP: lifted complex responses on an operating grid.

CasADi has no complex type, so each grid slot (an operating point and one harmonic, with
frequency ``w``, load ``Q`` and the mounts' complex rates ``k_eff = k_r + i k_i``) carries the
real and imaginary parts of the C.G. motion ``x = x_r + i x_i`` as NLP variables, with the
real 2x2 block form of ``(K*(E, w) - w^2 M) x = Q`` as equations::

    sum_i D_i(E)^T Re(F_i) - w^2 M x_r = Q_r,    sum_i D_i(E)^T Im(F_i) - w^2 M x_i = Q_i,
    F_i = k_eff,i(E, w) * (D_i(E) x)   (the mount forces, complex, local axes)

written with the mount forces themselves (smaller than assembling ``K*``: the forces are the
measure anyway). ``D_i(E)`` and the design's rate factors come from the same assembly and
design space as the eigen blocks; frequencies, loads and the rate tables at the grid are NLP
parameters, so one build serves any operating range with the same number of points. Every
function is smooth; CasADi gives IPOPT exact first and second derivatives.

``form="symbolic"`` instead solves the 12x12 real system inside the expression graph
(``casadi.solve``), with no extra variables; the benchmark compares the forms.

``form="modal"`` is exact where the damping is proportional (:func:`proportional_loss_factor`:
one loss factor ``eta`` on every mount axis, no viscous damping, no ``dynamic`` tables, no
series supports, no curves). Then ``K*(w) = (1 + i eta) K`` and the main eigen block's lifted
pairs diagonalise it: with ``A = L^-1 K L^-T / s = V diag(mu) V^T`` and ``lambda = s mu``,

    x(w) = L^-T V diag(1 / ((1 + i eta) lambda_j - w^2)) V^T L^-1 Q(w),

explicit in ``(V, mu)`` (each ``1 / (a + i b)`` as ``(a - i b) / (a^2 + b^2)``): no variables
or equations per grid slot. The mount forces follow as in the other forms; the RSS is
``z^H G z`` in each slot's modal coordinates ``z`` with one Gram matrix ``G`` for all slots.

The measures (:data:`MEASURES`, :attr:`ResponseSettings.definition`): ``rss`` is
``sum |F_ia|^2`` over every mount axis's amplitude, explicit. The vector measures
(``resultant``, ``mount``, ``acceleration``) are the largest length over the cycle, the larger
semi-axis of the vector's ellipse, ``s^2 = (|v|^2 + |v^T v|) / 2``: not smooth where the
ellipse is a circle, so each grid slot carries a variable ``t >= s^2`` as the two smooth rows
``2 t - |v|^2 >= 0`` and ``(2 t - |v|^2)^2 >= |v^T v|^2`` (an epigraph: the minimum presses
``t`` down onto ``s^2`` where it matters); orders add ``t`` (root-sum-square of peaks).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mountopt.errors import DesignError, Keyword, check_count, did_you_mean
from mountopt.model.assembly import mount_transform, rotation_matrix
from mountopt.model.backend import CasadiOps
from mountopt.model.dynamic_stiffness import deflection_maps, rate_tables, series
from mountopt.model.system import MountSystem
from mountopt.optimize.parameters import NLPParameter

__all__ = [
    "AUTO_FORM",
    "FINE_FACTOR",
    "FORMS",
    "MEASURES",
    "STATISTICS",
    "ResponseBlock",
    "ResponseSettings",
    "local_maxima",
    "measure_values",
    "proportional_loss_factor",
    "resolve_form",
    "statistic_of",
]

MEASURES = ("rss", "resultant", "acceleration", "mount")
#: The independent check evaluates the response on a grid this many times finer than the
#: NLP's, and on at least FINE_MIN_POINTS points (so a coarse NLP grid is checked finely too).
FINE_FACTOR = 10
FINE_MIN_POINTS = 401
#: The NLP's operating points at most (each carries 12 variables and 12 equations; its
#: refinement doubles them up to 5 times from the default 21).
MAX_NLP_GRID_POINTS = 2000
STATISTICS = ("peak", "mean_square")
#: The response forms (:class:`ResponseBlock`); :data:`AUTO_FORM` picks one
#: (:func:`resolve_form`).
FORMS = ("modal", "lifted", "symbolic")
AUTO_FORM = "auto"


def proportional_loss_factor(system: MountSystem) -> tuple[float | None, str]:
    """The one loss factor ``eta`` of a system whose damping is proportional,
    ``K*(w) = (1 + i eta) K`` at every frequency, or ``(None, why not)``.

    Examples
    --------
    >>> from mountopt.io.problem_file import load_problem
    >>> proportional_loss_factor(load_problem("v6_diesel_idle"))
    (0.1, '')
    """
    if system.has_curves:
        return None, "the mounts' force-deflection curves make the modes depend on the load"
    if system.has_tables:
        return None, "a mount has frequency-dependent rates (dynamic)"
    if system.supports is not None:
        return None, "a mount sits on a compliant support (support_stiffness)"
    for m in system.mounts:
        if np.any(np.asarray(m.damping, dtype=float) != 0.0):
            return None, f"mount {m.name} has viscous damping"
    eta = np.array([np.broadcast_to(m.loss_factor, 3) for m in system.mounts], dtype=float)
    if np.any(eta != eta.flat[0]):
        return None, f"the loss factors differ ({eta.min():g} to {eta.max():g})"
    return float(eta.flat[0]), ""


def resolve_form(system: MountSystem, form: str, vector: bool = False) -> str:
    """The response form to build: :data:`AUTO_FORM` is "modal" where that is exact and the
    measure is the RSS, else "lifted"; an explicit "modal" where it is not exact is a
    :class:`DesignError` saying why.

    Why not for a vector measure (``vector``): its epigraph rows converged worse on the modal
    form (v6_diesel_idle, resultant, S <= 1, 2 starts: neither converged in 200 iterations,
    24 s; the lifted form 1 of 2, 7 s)."""
    if form == AUTO_FORM:
        exact = proportional_loss_factor(system)[0] is not None
        return "modal" if exact and not vector else "lifted"
    if form not in FORMS:
        raise DesignError(
            f"unknown response form {form!r}" + did_you_mean(form, (*FORMS, AUTO_FORM))
        )
    if form == "modal":
        why = proportional_loss_factor(system)[1]
        if why:
            raise DesignError(
                f"the modal response form needs proportional damping, but {why} in "
                f"{system.name}: use lifted (or auto)"
            )
    return form


@dataclass(frozen=True)
class ResponseSettings:
    """What the NLP sees of the forced response: axis, range, grid, excitation, measure."""

    axis: str  # "rpm" or "frequency_hz"
    range: tuple[float, float]
    points: int
    excitation: str | None = None
    measure: str = "rss"
    mount: str | None = None  # measure "mount"
    point: tuple[float, float, float] | None = None  # measure "acceleration" (default C.G.)
    statistic: str = "peak"
    grid: tuple[float, ...] | None = None  # the NLP's points, when refined (else linspace)

    def __post_init__(self) -> None:
        if self.measure not in MEASURES:
            hint = did_you_mean(self.measure, MEASURES)
            raise DesignError("unknown ", Keyword("measure"), f" {self.measure!r}{hint}")
        if self.statistic not in STATISTICS:
            hint = did_you_mean(self.statistic, STATISTICS)
            raise DesignError("unknown ", Keyword("statistic"), f" {self.statistic!r}{hint}")
        if self.measure == "mount" and not self.mount:
            raise DesignError("the measure 'mount' needs the mount's name (e.g. mount:3)")
        if isinstance(self.points, bool) or not isinstance(self.points, int) or self.points < 2:
            raise DesignError(f"NLP grid points must be an integer >= 2, got {self.points!r}")
        check_count(
            "NLP grid points",
            self.points,
            MAX_NLP_GRID_POINTS,
            "the build grows linearly, 7.7 s at 81 points: a finer check grid is automatic",
            minimum=2,
        )
        if self.grid is not None and len(self.grid) != self.points:
            raise DesignError(f"an NLP grid of {self.points} points, got {len(self.grid)}")

    @property
    def values(self) -> np.ndarray:
        """The NLP's operating points: the refined grid, else a linear one over the range."""
        if self.grid is not None:
            return np.asarray(self.grid, dtype=float)
        return np.linspace(self.range[0], self.range[1], self.points)

    @property
    def fine_values(self) -> np.ndarray:
        """The check's grid: :data:`FINE_FACTOR` times finer than the NLP's (at least
        :data:`FINE_MIN_POINTS`), with the NLP's own points added."""
        n = max(FINE_FACTOR * (self.points - 1) + 1, FINE_MIN_POINTS)
        fine = np.linspace(self.range[0], self.range[1], n)
        return np.unique(np.concatenate([fine, self.values]))

    @property
    def definition(self) -> str:
        """What the measure is, one line (and over the range, by the statistic)."""
        what = {
            "rss": "sqrt(sum |F|^2) over every mount axis's force amplitude",
            "resultant": "the resultant support force's largest |F(t)| over the cycle",
            "acceleration": "the point's acceleration's largest |a(t)| over the cycle",
            "mount": f"mount {self.mount}'s force vector's largest |F(t)| over the cycle",
        }[self.measure]
        over = "largest over the range" if self.statistic == "peak" else "RMS over the range"
        return f"{what}; orders root-sum-square; {over}"

    @property
    def is_vector(self) -> bool:
        """Whether the measure is a vector's peak over the cycle (an ellipse semi-axis)."""
        return self.measure != "rss"

    def with_measure(self, measure: str, statistic: str = "peak") -> ResponseSettings:
        import dataclasses

        return dataclasses.replace(self, measure=measure, mount=None, statistic=statistic)

    @property
    def unit(self) -> str:
        return "m/s^2" if self.measure == "acceleration" else "N"

    def label(self) -> str:
        what = {
            "rss": "RSS mount force",
            "resultant": "resultant support force",
            "acceleration": "acceleration",
            "mount": f"mount {self.mount} force",
        }[self.measure]
        return ("peak " if self.statistic == "peak" else "RMS ") + what


def harmonic_measures(response: Any, settings: ResponseSettings) -> list[np.ndarray]:
    """Per harmonic, the squared measure at every operating point of a numpy
    :class:`~mountopt.analysis.response.ForcedResponse` (what each NLP slot computes)."""
    from mountopt.analysis.response import ellipse_peak2

    if settings.measure == "rss":
        return [np.sum(np.abs(f) ** 2, axis=(1, 2)) for f in response.mount_forces_local]
    if settings.measure == "resultant":
        return [ellipse_peak2(f) for f in response.support_force]
    if settings.measure == "mount":
        i = response.system.mount_names.index(settings.mount)
        return [ellipse_peak2(f[:, i]) for f in response.mount_forces_local]
    where = settings.point or response.system.body.cg
    return [ellipse_peak2(a) for a in response.point_motion(where, "acceleration")]


def measure_values(response: Any, settings: ResponseSettings) -> np.ndarray:
    """The squared measure at every operating point (orders added: root-sum-square)."""
    if settings.measure == "rss":
        return response.rss_mount_force_n**2  # bit for bit the reported RSS
    return sum(harmonic_measures(response, settings))


def statistic_of(values_sq: np.ndarray, grid: np.ndarray, statistic: str) -> float:
    """Peak (``sqrt(max)``) or root-mean-square over the range (trapezoid) of a squared measure."""
    if statistic == "peak":
        return float(np.sqrt(np.max(values_sq)))
    width = float(grid[-1] - grid[0])
    return float(np.sqrt(np.trapezoid(values_sq, grid) / width))


def local_maxima(values: np.ndarray) -> np.ndarray:
    """Indices of the interior and end maxima of a sampled curve, largest first."""
    v = np.asarray(values, dtype=float)
    left = np.concatenate([[-np.inf], v[:-1]])
    right = np.concatenate([v[1:], [-np.inf]])
    idx = np.flatnonzero((v >= left) & (v >= right))
    return idx[np.argsort(-v[idx])]


def _slot_rates(
    factors: Sequence[Sequence[Any]], kr: Any, ki: Any, vc: Any, support: np.ndarray | None
) -> tuple[list[Any], list[Any]]:
    """Per mount, the 3 rate parts ``(Re, Im)`` of ``k_eff`` for design factors and base
    rates of one slot (``kr = k(f)``, ``ki = k(f) eta(f)``, ``vc = w c``); numpy or CasADi."""
    re, im = [], []
    for i, f in enumerate(factors):
        a = [f[ax] * kr[3 * i + ax] for ax in range(3)]
        b = [f[ax] * ki[3 * i + ax] + vc[3 * i + ax] for ax in range(3)]
        if support is not None and np.all(np.isfinite(support[i])):
            pairs = [series(a[ax], b[ax], float(support[i][ax])) for ax in range(3)]
            a, b = [p[0] for p in pairs], [p[1] for p in pairs]
        re.append(a)
        im.append(b)
    return re, im


class _ModalMotion:
    """The C.G. motion of one slot from the main eigen block's lifted pairs (form "modal",
    see the module docs): ``(w, Q_r, Q_i) -> (x_r, x_i)``, CasADi expressions; it keeps each
    slot's modal coordinates ``z`` for the RSS (:meth:`gram`)."""

    def __init__(self, ctx: Any, eta: float) -> None:
        import casadi as ca

        block = ctx.main
        self.ctx, self.V, self.eta = ctx, block.V, eta
        self.lam = block.scale * block.mu  # physical eigenvalues omega_j^2
        self.linv = ca.DM(ctx.linv)
        self.z: list[tuple[Any, Any]] = []
        self.rates: tuple[Any, Any, Any] | None = None  # maps, Re k, Im k (for the RSS)
        self._gram: Any = None

    def __call__(self, w: Any, qr: Any, qi: Any) -> tuple[Any, Any]:
        V, lam = self.V, self.lam
        pr, pi = V.T @ (self.linv @ qr), V.T @ (self.linv @ qi)  # modal loads
        a, b = lam - w**2, self.eta * lam  # (1 + i eta) lambda_j - w^2 = a + i b
        d = a * a + b * b
        zr, zi = (pr * a + pi * b) / d, (pi * a - pr * b) / d
        self.z.append((zr, zi))
        return self.linv.T @ (V @ zr), self.linv.T @ (V @ zi)

    def gram(self) -> Any:
        """``G = V^T W V`` with ``W = L^-1 (sum_i D_i^T diag(|k_i|^2) D_i) L^-T``: every
        slot's RSS is ``z^H G z``, one 6x6 matrix for all slots (the rates are the same at
        every frequency).

        ``W``'s upper triangle is lifted (21 variables, ``W(E) = W`` as scaled equations), as
        :meth:`~mountopt.optimize.nlp.NLPContext.stiffness` lifts ``K`` for many mounts: the
        design variables then reach the slots only through ``W``. Measured on the force
        redesign of v6_diesel_idle: the Jacobian 253k instructions instead of 303k, the
        Hessian 479k instead of 501k.
        """
        import casadi as ca

        if self._gram is not None:
            return self._gram
        ctx, (maps, kr, ki) = self.ctx, self.rates
        n = len(maps)
        k2 = sum((maps[i].T @ ca.diag(kr[i] ** 2 + ki[i] ** 2) @ maps[i] for i in range(n)), 0)
        w = self.linv @ k2 @ self.linv.T
        iu = np.triu_indices(6)
        upper = ca.vertcat(*[w[i, j] for i, j in zip(*iu, strict=True)])
        # scales: W at the start design (numpy), entries no smaller than 1e-3 of the largest
        system = ctx.space.system
        maps0 = np.array(deflection_maps(system.positions, system.orientations, system.body.cg))
        rates2 = system.rates**2 * (1.0 + self.eta**2)
        w0 = ctx.linv @ np.einsum("na,naj,nak->jk", rates2, maps0, maps0) @ ctx.linv.T
        scale = np.maximum(np.abs(w0[iu]), 1e-3 * float(np.abs(w0).max()))
        at_start = ctx.start_function("gram_start", [upper], [])
        lifted = ctx.add_variables("gram", 21, lambda E0, p: at_start(E0, p) / scale)
        ctx.add_equalities(upper / ca.DM(scale) - lifted)
        entries = lifted * ca.DM(scale)
        W = ca.SX.zeros(6, 6)
        for k, (i, j) in enumerate(zip(*iu, strict=True)):
            W[i, j] = W[j, i] = entries[k]
        self._gram = self.V.T @ W @ self.V
        return self._gram


class ResponseBlock:
    """Forced responses at every grid slot of a design space, in one of :data:`FORMS` or
    :data:`AUTO_FORM` (see the module docs)."""

    def __init__(self, ctx: Any, settings: ResponseSettings, form: str = AUTO_FORM) -> None:
        import casadi as ca

        from mountopt.analysis.response import frequency_response, harmonics

        space = ctx.space
        system: MountSystem = space.system
        form = resolve_form(system, form, settings.is_vector)
        self.settings, self.form = settings, form
        if settings.mount is not None and settings.mount not in system.mount_names:
            hint = did_you_mean(settings.mount, system.mount_names)
            raise DesignError(
                Keyword("measure"),
                f" mount:{settings.mount}: unknown mount {settings.mount!r}{hint}",
            )
        self.grid = grid = settings.values
        harm, _ = harmonics(system, settings.axis, grid, settings.excitation)
        self.n_grid, self.n_harm, self.n_mounts = grid.size, len(harm), len(system.mounts)
        n, slots = self.n_mounts, grid.size * len(harm)
        tag = ctx.unique_name("resp")
        self.W = NLPParameter(f"{tag}_w", (0.0,) * slots)
        self.Q = NLPParameter(f"{tag}_q", (0.0,) * (12 * slots))  # re, im per slot
        self.K = NLPParameter(f"{tag}_k", (0.0,) * (9 * n * slots))  # kr, ki, w c per slot
        w_all, q_all, k_all = ctx.parameter(self.W), ctx.parameter(self.Q), ctx.parameter(self.K)
        self.support = rate_tables(system, [0.0])[3]
        # scales from the start design (orders of magnitude only)
        start = frequency_response(
            system, values=grid, excitation=settings.excitation, **{settings.axis: settings.range}
        )
        self.x_scale = np.array(
            [max(float(np.abs(x[k]).max()), 1e-300) for k in range(grid.size) for x in start.x]
        )
        self.q_scale = np.array(
            [max(float(np.abs(h.load[k]).max()), 1e-300) for k in range(grid.size) for h in harm]
        )
        positions, _, angles = space.design_arrays(ctx.E)
        ops = CasadiOps()
        maps = deflection_maps(positions, angles, system.body.cg, ops)
        factors = space.factors(ctx.E)
        mass = ca.DM(system.mass_matrix())
        self._rotations = [rotation_matrix(a, ops) for a in angles]
        y = ctx.add_variables(f"{tag}_x", 12 * slots, self._start) if form == "lifted" else None
        self._y = y
        self._ctx = ctx
        modal = _ModalMotion(ctx, proportional_loss_factor(system)[0]) if form == "modal" else None
        self._modal = modal
        self.slots: list[tuple[Any, Any, Any, list[Any], list[Any]]] = []  # w, xr, xi, F_r, F_i
        for s_i in range(slots):
            w = w_all[s_i]
            qr, qi = q_all[12 * s_i : 12 * s_i + 6], q_all[12 * s_i + 6 : 12 * s_i + 12]
            kk = k_all[9 * n * s_i : 9 * n * (s_i + 1)]
            kr, ki = _slot_rates(factors, kk[: 3 * n], kk[3 * n : 6 * n], kk[6 * n :], self.support)
            kr = [ca.vertcat(*r) for r in kr]
            ki = [ca.vertcat(*r) for r in ki]
            if form == "lifted":
                xr = self.x_scale[s_i] * y[12 * s_i : 12 * s_i + 6]
                xi = self.x_scale[s_i] * y[12 * s_i + 6 : 12 * s_i + 12]
            elif form == "modal":
                xr, xi = modal(w, qr, qi)
                modal.rates = modal.rates or (maps, kr, ki)  # the same at every slot
            else:
                km_r = sum(
                    (maps[i].T @ ca.diag(kr[i]) @ maps[i] for i in range(n)), ca.SX.zeros(6, 6)
                )
                km_i = sum(
                    (maps[i].T @ ca.diag(ki[i]) @ maps[i] for i in range(n)), ca.SX.zeros(6, 6)
                )
                dyn = km_r - w**2 * mass
                sol = ca.solve(ca.blockcat([[dyn, -km_i], [km_i, dyn]]), ca.vertcat(qr, qi))
                xr, xi = sol[:6], sol[6:]
            res_r = -(w**2) * (mass @ xr) - qr
            res_i = -(w**2) * (mass @ xi) - qi
            fr_all, fi_all = [], []
            for i in range(n):
                dr, di = maps[i] @ xr, maps[i] @ xi
                fr = kr[i] * dr - ki[i] * di
                fi = kr[i] * di + ki[i] * dr
                fr_all.append(fr)
                fi_all.append(fi)
                res_r = res_r + maps[i].T @ fr
                res_i = res_i + maps[i].T @ fi
            if form == "lifted":  # the other forms' motion solves them already
                ctx.add_equalities(ca.vertcat(res_r, res_i) / self.q_scale[s_i])
            self.slots.append((w, xr, xi, fr_all, fi_all))
        self._measures: dict[Any, list[Any]] = {}
        self._m_scales: dict[Any, float] = {}
        self._start_response = start
        ctx.add_derived_values(self.parameter_values)

    def m_scale(self, settings: ResponseSettings) -> float:
        """The scale of a measure: its largest squared value on the grid at the start design."""
        key = (settings.measure, settings.mount, settings.point)
        if key not in self._m_scales:
            values = measure_values(self._start_response, settings)
            self._m_scales[key] = max(float(values.max()), 1e-300)
        return self._m_scales[key]

    def grid_measure(self, settings: ResponseSettings) -> list[Any]:
        """The squared measure of ``settings`` at every grid point, divided by its scale, for
        the NLP's rows (a vector measure through its epigraph variables); harmonics add as
        root-sum-square."""
        key = (settings.measure, settings.mount, settings.point)
        if key in self._measures:
            return self._measures[key]
        out = self._epigraph(settings) if settings.is_vector else self.grid_values(settings)
        self._measures[key] = out
        return out

    def _slot_vectors(self, settings: ResponseSettings) -> list[tuple[Any, Any]]:
        """Per slot, the real and imaginary parts of the measure's vector (vector measures)."""
        import casadi as ca

        system = self._ctx.space.system
        n = self.n_mounts
        out = []
        for w, xr, xi, fr, fi in self.slots:
            if settings.measure == "mount":
                i = system.mount_names.index(settings.mount)
                out.append((fr[i], fi[i]))
            elif settings.measure == "resultant":
                rot = self._rotations
                tr = sum((rot[i] @ fr[i] for i in range(n)), ca.SX.zeros(3, 1))
                ti = sum((rot[i] @ fi[i] for i in range(n)), ca.SX.zeros(3, 1))
                out.append((tr, ti))
            else:
                p = np.asarray(settings.point or system.body.cg, dtype=float)
                point_t = ca.DM(mount_transform(p - np.asarray(system.body.cg)))
                out.append((w**2 * (point_t @ xr), w**2 * (point_t @ xi)))
        return out

    def slot_values(self, settings: ResponseSettings) -> list[Any]:
        """Per slot, the squared measure divided by its scale, explicit (for rss smooth; for a
        vector the semi-axis formula with its square root: to evaluate, not to constrain)."""
        import casadi as ca

        scale = self.m_scale(settings)
        if not settings.is_vector and self._modal is not None:
            g = self._modal.gram()
            return [(ca.bilin(g, zr, zr) + ca.bilin(g, zi, zi)) / scale for zr, zi in self._modal.z]
        if not settings.is_vector:
            n = self.n_mounts
            return [
                sum(ca.sumsqr(fr[i]) + ca.sumsqr(fi[i]) for i in range(n)) / scale
                for _, _, _, fr, fi in self.slots
            ]
        out = []
        for vr, vi in self._slot_vectors(settings):
            n2, zr, zi = (
                ca.sumsqr(vr) + ca.sumsqr(vi),
                ca.sumsqr(vr) - ca.sumsqr(vi),
                2 * ca.dot(vr, vi),
            )
            out.append(0.5 * (n2 + ca.sqrt(zr**2 + zi**2)) / scale)
        return out

    def grid_values(self, settings: ResponseSettings) -> list[Any]:
        """The squared measure at every grid point, divided by its scale, explicit; harmonics
        add (root-sum-square)."""
        per_slot = self.slot_values(settings)
        h = self.n_harm
        return [sum(per_slot[k * h : k * h + h]) for k in range(self.n_grid)]

    def _epigraph(self, settings: ResponseSettings) -> list[Any]:
        """Vector measures: a variable ``t >= s^2`` per slot (two smooth rows, see the module
        docs); the grid point's measure is the sum of its slots' ``t``."""
        import casadi as ca

        ctx = self._ctx
        scale = self.m_scale(settings)
        lifted = [(self._y, self._start)] if self._y is not None else []
        explicit = self.slot_values(settings)
        at_start = ctx.start_function("slot_peaks", explicit, lifted)

        def start(E0: np.ndarray, p: np.ndarray) -> np.ndarray:
            return at_start(E0, p) * 1.001 + 1e-9

        t = ctx.add_variables(f"{ctx.unique_name('peak')}_t", len(explicit), start)
        for k, (vr, vi) in enumerate(self._slot_vectors(settings)):
            n2 = (ca.sumsqr(vr) + ca.sumsqr(vi)) / scale
            zr = (ca.sumsqr(vr) - ca.sumsqr(vi)) / scale
            zi = 2 * ca.dot(vr, vi) / scale
            ctx.extra_rows.append((2 * t[k] - n2, 0.0, math.inf))
            ctx.extra_rows.append(((2 * t[k] - n2) ** 2 - zr**2 - zi**2, 0.0, math.inf))
        h = self.n_harm
        return [sum(t[k * h + j] for j in range(h)) for k in range(self.n_grid)]

    def parameter_values(self, problem: Any) -> dict[NLPParameter, Any]:
        """Slot frequencies, loads and base rates of a problem's grid (numpy, the analysis's)."""
        from mountopt.analysis.response import harmonics

        settings = problem.response_settings()
        system = problem.system
        grid = settings.values
        if grid.size != self.n_grid:
            raise DesignError(f"the NLP was built for {self.n_grid} grid points, not {grid.size}")
        harm, _ = harmonics(system, settings.axis, grid, settings.excitation)
        if len(harm) != self.n_harm:
            raise DesignError("the excitations' harmonics changed: build the NLP again")
        n = self.n_mounts
        w = np.empty(self.n_grid * self.n_harm)
        q = np.empty((w.size, 12))
        k = np.empty((w.size, 9 * n))
        for j, h in enumerate(harm):
            slots = np.arange(self.n_grid) * self.n_harm + j
            f = h.frequency_hz
            k_tab, eta, c, _ = rate_tables(system, f)
            k_tab = np.broadcast_to(k_tab, (f.size, n, 3))
            w[slots] = 2 * np.pi * f
            q[slots, :6], q[slots, 6:] = h.load.real, h.load.imag
            k[slots, : 3 * n] = k_tab.reshape(f.size, -1)
            k[slots, 3 * n : 6 * n] = (k_tab * eta).reshape(f.size, -1)
            k[slots, 6 * n :] = (2 * np.pi * f[:, None, None] * c[None]).reshape(f.size, -1)
        return {self.W: w, self.Q: q.ravel(), self.K: k.ravel()}

    def _start(self, E0: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Lifted start values: the same equations solved with numpy at the start design."""
        ctx = self._ctx
        space = ctx.space
        n = self.n_mounts
        w_all, q_all, k_all = (ctx.value_in(p, h) for h in (self.W, self.Q, self.K))
        positions, _, angles = space.design_arrays(E0)
        maps = np.array(deflection_maps(positions, angles, space.system.body.cg))
        factors = space.factors(E0)
        mass = space.system.mass_matrix()
        out = np.empty(12 * w_all.size)
        for s_i, w in enumerate(w_all):
            kk = k_all[9 * n * s_i : 9 * n * (s_i + 1)]
            kr, ki = _slot_rates(factors, kk[: 3 * n], kk[3 * n : 6 * n], kk[6 * n :], self.support)
            keff = np.array(kr) + 1j * np.array(ki)
            dyn = np.einsum("na,naj,nak->jk", keff, maps, maps) - w**2 * mass
            q = q_all[12 * s_i : 12 * s_i + 6] + 1j * q_all[12 * s_i + 6 : 12 * s_i + 12]
            x = np.linalg.solve(dyn, q) / self.x_scale[s_i]
            out[12 * s_i : 12 * s_i + 12] = np.concatenate([x.real, x.imag])
        return out
