"""Catalogue parts with force-deflection curves: each combination evaluated exactly.

With curves (a part's, or a mount's that no part replaces) every choice of parts moves the
static equilibrium, and the modes are at the operating point (``operating_point``: the weight,
or a load case): the frequency bounds of :mod:`mountopt.optimize.box` (monotone in the rates
at a fixed equilibrium) do not hold, and the redesign NLP (which scales a mount's own curve)
cannot take another part's curve. What stays valid is what needs no physics - the least price
of a node's parts, the least size of change over its box, a size limit - and each leaf's
exact evaluation, done here without an NLP:

1. the system with each catalogue mount its part (the part's rates and curves:
   :meth:`~mountopt.optimize.catalogue.CatalogueLayout.system_of`);
2. the equilibrium under the operating point's load case by Newton
   (:func:`~mountopt.analysis.operating_point.operating_point`), its residual recomputed here
   from the curves (:func:`equilibrium_residual`; a case the curves cannot carry makes the
   leaf infeasible, with the error's words);
3. the modes by ``eigh`` with each curve axis at its tangent rate there, and every criterion's
   numpy check (:meth:`~mountopt.optimize.criterion.Criterion.check`: the band, frequency
   ranges, travel limits per case, the parts' rated loads, ...);
4. the objective as the variant's :meth:`~mountopt.optimize.variants.Variant.objective_bound`
   of the one design with its own frequencies (its exact value).

The search (:mod:`mountopt.optimize.branch_bound`) is then best-first on the objective's
bounds with these exact leaves: its answer is proven optimal over the catalogue (to the gap).
:func:`curve_result` makes the search's answer an
:class:`~mountopt.optimize.result.OptimizationResult` without an NLP: its
``nlp_frequencies_hz`` are a second, independent eigensolve (``scipy.linalg.eigh(K, M)``, the
generalised LAPACK driver, against the check's Cholesky-whitened ``eigh``), and its solver
statistics say that no NLP ran.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.errors import NoEquilibriumError
from mountopt.model.assembly import mount_deflections
from mountopt.model.system import MOUNT_AXES, MountSystem
from mountopt.optimize.box import DesignBox
from mountopt.optimize.check import CheckedDesign

if TYPE_CHECKING:
    from mountopt.analysis.static import StaticDeflection
    from mountopt.optimize.catalogue import CatalogueLayout
    from mountopt.optimize.options import SolverOptions
    from mountopt.optimize.parameters import ParameterValues
    from mountopt.optimize.problem import RedesignProblem
    from mountopt.optimize.result import OptimizationResult
    from mountopt.optimize.solver import Redesign

__all__ = [
    "EQUILIBRIUM_CHECK_RTOL",
    "METHOD",
    "LeafCheck",
    "LeafEvaluator",
    "curve_result",
    "equilibrium_residual",
]

#: An equilibrium is accepted when its residual, recomputed from the curves, is below this
#: fraction of the load (or of the largest mount force): Newton stops at 1e-12 (or at its
#: round-off floor, 1e-9; :mod:`mountopt.analysis.equilibrium`).
EQUILIBRIUM_CHECK_RTOL = 1e-8
#: The search's method with curve parts (its facts' ``method``).
METHOD = "exact leaves (curve parts: Newton equilibrium, eigh at the operating point; no NLP)"


def equilibrium_residual(system: MountSystem, static: StaticDeflection) -> float:
    """The equilibrium's residual recomputed from the system (not from Newton's own
    bookkeeping): each attachment deflection ``B x`` from the displacement, each rubber
    deflection ``u`` checked against ``u + f(u) / s = B x`` on a series support, each force
    from its curve at ``u`` (or ``k_eff B x`` on a linear axis), and ``|sum B^T f - load|``
    over the largest of the load and the mount forces (relative, ``inf`` norm).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> from mountopt.analysis.static import static_deflection
    >>> s = load_problem("transverse_progressive")
    >>> equilibrium_residual(s, static_deflection(s)) < 1e-10
    True
    """
    cg = np.asarray(system.body.cg, dtype=float)
    B = np.array(mount_deflections(system.positions, system.orientations, np.eye(6), cg))
    d = B @ np.asarray(static.displacement, dtype=float)  # (n, 3)
    rates = system.static_rates  # supports in series (linear axes)
    sol = static.solution
    forces = rates * d
    mismatch = 0.0
    for i, m in enumerate(system.mounts):
        for a, axis in enumerate(MOUNT_AXES):
            curve = (m.curve or {}).get(axis)
            if curve is None:
                continue
            u = d[i, a] if sol is None else float(sol.rubber[i, a])
            f = float(curve.force_at(u))
            s = math.inf if m.support_stiffness is None else m.support_stiffness[a]
            compliance = u + (f / s if math.isfinite(s) else 0.0) - d[i, a]
            mismatch = max(mismatch, abs(compliance) * curve.origin_rate)  # as a force
            forces[i, a] = f
    load = np.asarray(static.load, dtype=float)
    r = np.einsum("mai,ma->i", B, forces) - load
    scale = max(float(np.abs(load).max()), float(np.abs(forces).max()), 1e-300)
    return max(float(np.abs(r).max()), mismatch) / scale


@dataclass(frozen=True, eq=False)
class LeafCheck:
    """One combination's exact evaluation."""

    combo: tuple[int, ...]
    ok: bool
    value: float  # the objective (inf where no equilibrium)
    E: np.ndarray
    violations: tuple[str, ...]
    residual: float  # the operating point's relative residual (NaN: none solved)
    design: CheckedDesign | None = None


class LeafEvaluator:
    """Exact leaves of one problem's catalogue (see the module docs), with a tally."""

    def __init__(self, problem: RedesignProblem, values: ParameterValues) -> None:
        from mountopt.optimize.solver import _settings_or_none

        self.problem = problem
        self.layout: CatalogueLayout = problem.catalogue_layout
        self.values = values
        self.settings = _settings_or_none(problem)
        self.case = problem.operating_point
        self.evaluated = 0
        self.largest_residual = 0.0
        self.no_equilibrium = 0

    def values_at(self, combo: Sequence[int]) -> ParameterValues:
        """The problem's NLP data at one part per group (the rated loads of those parts)."""
        layout = self.layout
        if not layout.has_load_limits():
            return self.values
        from mountopt.optimize.catalogue import load_handle

        node = tuple((int(p),) for p in combo)
        n = len(layout.space.system.mounts)
        return self.values.updated({load_handle(n): layout.load_limits(node)})

    def __call__(self, combo: Sequence[int]) -> LeafCheck:
        from mountopt.analysis.operating_point import operating_point

        combo = tuple(int(c) for c in combo)
        layout, problem = self.layout, self.problem
        self.evaluated += 1
        system = layout.system_of(combo)
        E = layout.changes_of(combo)
        try:
            op = operating_point(system, self.case)
        except NoEquilibriumError as exc:
            self.no_equilibrium += 1
            return LeafCheck(combo, False, math.inf, E, (str(exc),), math.nan)
        residual = math.nan
        violations: list[str] = []
        if op.static is not None:
            residual = equilibrium_residual(system, op.static)
            self.largest_residual = max(self.largest_residual, residual)
            if not residual <= EQUILIBRIUM_CHECK_RTOL:
                violations.append(
                    f"the equilibrium under {op.case!r} has a residual of {residual:.2g} of "
                    f"the load (more than {EQUILIBRIUM_CHECK_RTOL:g})"
                )
        design = CheckedDesign(
            problem.space,
            E,
            self.settings,
            given_system=system,
            operating_point=self.case,
            given_linear=op.linear,
        )
        values = self.values_at(combo)
        try:
            for criterion in problem.criteria:
                msg = criterion.check(design, values)
                if msg:
                    violations.append(msg)
        except NoEquilibriumError as exc:  # a travel limit's load case the curves cannot carry
            self.no_equilibrium += 1
            violations.append(str(exc))
        f = design.frequencies_hz
        price = None
        if layout.catalogue.has_prices:
            price = np.array([layout.price_of(combo)])
        point = DesignBox(E[None], E[None], f[None], f[None], price)
        value = float(problem.variant_impl.objective_bound(problem, point)[0])
        return LeafCheck(combo, not violations, value, E, tuple(violations), residual, design)

    def facts(self) -> dict[str, Any]:
        """The tally, for the search's facts."""
        return {
            "evaluated": self.evaluated,
            "largest_equilibrium_residual": self.largest_residual,
            "no_equilibrium": self.no_equilibrium,
            "operating_point": self.case or "gravity",
        }


def _second_eigensolve(system: MountSystem) -> np.ndarray:
    """Frequencies (Hz) by the generalised LAPACK driver ``scipy.linalg.eigh(K, M)``: a
    second route to the check's (Cholesky-whitened ``numpy.linalg.eigh``)."""
    from scipy.linalg import eigh

    from mountopt.model import eigen

    lam = eigh(system.stiffness_matrix(), system.mass_matrix(), eigvals_only=True)
    return eigen.hz(np.sort(lam))


def curve_result(
    redesign: Redesign,
    problem: RedesignProblem,
    options: SolverOptions,
    leaf: LeafCheck,
    search_time_s: float,
    t0: float,
) -> OptimizationResult:
    """The result of a curve-part search's answer (one combination, evaluated exactly): the
    design, its penalties and criteria rows from the independent check, no NLP statistics.
    The caller adds the parts and the search's facts
    (:func:`~mountopt.optimize.branch_bound.with_parts`)."""
    from mountopt.optimize import status as st
    from mountopt.optimize import summary
    from mountopt.optimize.penalties import band_penalty, count_in_band, size_penalty
    from mountopt.optimize.result import Design, OptimizationResult, Penalties, SolverStats

    node = tuple((p,) for p in leaf.combo)
    at_leaf = problem.replace(allowed_parts=node)
    design = leaf.design
    if design is None:  # no equilibrium: the design as chosen, its modes not defined
        raise NoEquilibriumError(leaf.violations[0])
    layout = problem.catalogue_layout
    system = layout.system_of(leaf.combo).replace(name=f"{problem.system.name}_redesign")
    f = design.frequencies_hz
    f2 = _second_eigensolve(design.linear)
    err = float(np.max(np.abs(f2 - design.lifted_modes.frequencies_hz)))
    band = problem.band
    F = float(band_penalty(f, *band)) if band is not None else 0.0
    S = float(size_penalty(leaf.E, problem.deadband))
    a, b = problem.weights
    status = st.OPTIMAL if leaf.ok else st.INFEASIBLE
    facts = summary.SolveFacts(
        starts=summary.StartCounts(
            total=0,
            converged=0,
            capped=0,
            max_iter=options.max_iter,
            max_wall_time_s=options.max_wall_time_s,
        ),
        objective=leaf.value,
        F=F,
        frequencies_hz=tuple(float(x) for x in f),
        n_in_band=int(count_in_band(f, *band)) if band else 0,
        nearest=summary.nearness(f, band),
        return_status="no NLP (exact evaluation)",
        violations=leaf.violations,
    )
    values = LeafEvaluator(problem, problem.parameter_values()).values_at(leaf.combo)
    report = [r for c in at_leaf.criteria for r in c.report(design, values)]
    initial = redesign.initial_frequencies_hz
    result = OptimizationResult(
        problem=at_leaf,
        status=status,
        success=status in st.SUCCESS_STATUSES,
        message="",
        design=Design(
            E=leaf.E,
            system=system,
            frequencies_hz=f,
            nlp_frequencies_hz=f2,
            frequency_check_error_hz=err,
        ),
        penalties=Penalties(
            F=F,
            S=S,
            P=a * F + b * S,
            objective=leaf.value,
            initial_F=float(band_penalty(initial, *band)) if band else 0.0,
        ),
        stats=SolverStats(
            iterations=0,
            evaluations=0,
            solve_time_s=search_time_s,
            total_time_s=time.perf_counter() - t0,
            build_time_s=redesign.nlp.build_time_s,
            return_status="no NLP (exact evaluation)",
            best_start=0,
            n_starts=0,
            n_success=0,
        ),
        start_rows=(),
        constraint_rows=tuple(report),
        start_frequencies_hz=initial,
        response=redesign._response_summary(at_leaf, design, 0)
        if design.response_settings is not None
        else None,
        facts=facts,
    )
    return result
