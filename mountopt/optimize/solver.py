"""How a redesign is solved: the built NLP, the multistart, the check, the variant's loop.

:class:`Redesign` builds the NLP of a :class:`~mountopt.optimize.problem.RedesignProblem`
once (a fraction of a second for the V-6:
:data:`~mountopt.optimize.options.V6_BUILD_TIME_S`) and solves it for many data sets
(milliseconds each): other bands, weights, margins, size limits and bounds, from any starts.
:func:`optimize` is the one-call wrapper. Every answer is checked with LAPACK ``eigh`` of the
final design and by each criterion's numpy check; the reported frequencies and penalties
come from that check. What differs between variants (objective, check of the objective,
fallback, solve loop) is the variant's (:mod:`mountopt.optimize.variants`); what the result
says is :mod:`mountopt.optimize.summary`'s.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mountopt.errors import (
    DesignError,
    InaccurateSolutionWarning,
    Keyword,
    SolverError,
    check_count,
    check_seed,
    did_you_mean,
)
from mountopt.model.design import DesignSpace
from mountopt.model.system import MountSystem
from mountopt.optimize import status as st
from mountopt.optimize import summary
from mountopt.optimize.check import FREQUENCY_CHECK_RTOL, CheckedDesign
from mountopt.optimize.nlp import RawSolve, RedesignNLP
from mountopt.optimize.options import DEFAULT_MAX_ITER, DEFAULT_MAX_WALL_TIME_S, SolverOptions
from mountopt.optimize.parameters import ParameterValues
from mountopt.optimize.penalties import band_penalty, count_in_band, size_penalty
from mountopt.optimize.problem import RedesignProblem, warn_ignored
from mountopt.optimize.response_block import measure_values, statistic_of
from mountopt.optimize.result import (
    Design,
    OptimizationResult,
    Penalties,
    ResponseSummary,
    SolverStats,
)

__all__ = [
    "DEFAULT_MAX_ITER",
    "DEFAULT_MAX_WALL_TIME_S",
    "START_SPREAD",
    "CheckedStart",
    "Redesign",
    "SolverOptions",
    "optimize",
    "split_options",
    "start_points",
]

#: Random starts are drawn uniformly within +-this many units of normalised change (and
#: within the bounds).
START_SPREAD = 2.0
#: Where the fine grid finds more than the NLP's grid (see the variant's and the criteria's
#: ``refine``), the grid is refined and the problem solved again from the design found, at
#: most this many times.
MAX_REFINEMENTS = 5
#: Starts per multistart: 100,000 starts hold 100,000 designs and result rows (about a
#: minute per thousand on two cores); more is a study, not a multistart.
MAX_STARTS = 100_000


def start_points(
    space: DesignSpace, starts: int, seed: int | None, spread: float = START_SPREAD
) -> np.ndarray:
    """``starts`` normalised start designs: the original first, then seeded random ones."""
    why = "split a larger study into runs, or use a sweep"
    check_count(Keyword("starts"), starts, MAX_STARTS, why)
    check_seed(seed)
    rng = np.random.default_rng(seed)
    lo = np.maximum(space.lower, -spread)
    hi = np.minimum(space.upper, spread)
    out = np.zeros((starts, space.size))
    if starts > 1:
        out[1:] = rng.uniform(lo, hi, size=(starts - 1, space.size))
    return out


def split_options(options: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Keyword arguments into (problem options, solver options); unknown names are errors."""
    problem_names = RedesignProblem.option_names()
    solver_names = SolverOptions.option_names()
    problem, solver = {}, {}
    for k, v in options.items():
        if k in problem_names:
            problem[k] = v
        elif k in solver_names:
            solver[k] = v
        else:
            raise DesignError(
                f"unknown option {k!r}" + did_you_mean(k, (*problem_names, *solver_names))
            )
    return problem, solver


@dataclass(frozen=True)
class CheckedStart:
    """One start's IPOPT run and its independent check (what the multistart compares)."""

    raw: RawSolve
    status: str
    frequencies_hz: np.ndarray
    error_hz: float
    F: float
    S: float
    P: float
    objective: float
    violations: tuple[str, ...]
    design: CheckedDesign | None = None  # in this process only (not sent back by workers)

    def to_dict(self, nlp: RedesignNLP) -> dict[str, Any]:
        """Plain data (a worker's answer); the checked design stays behind."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d.pop("design")
        d["raw"] = _raw_to_dict(self.raw, nlp)
        d["frequencies_hz"] = np.asarray(self.frequencies_hz).tolist()
        d["violations"] = list(self.violations)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], nlp: RedesignNLP) -> CheckedStart:
        kw = {f.name: d[f.name] for f in dataclasses.fields(cls) if f.name in d}
        for f in dataclasses.fields(cls):
            if f.type == "float":
                kw[f.name] = float(kw[f.name])
        kw["raw"] = _raw_from_dict(d["raw"], nlp)
        kw["frequencies_hz"] = np.asarray(d["frequencies_hz"], dtype=float)
        kw["violations"] = tuple(d["violations"])
        return cls(**kw)


def _settings_or_none(problem: RedesignProblem) -> Any:
    """The problem's forced-response settings where it has excitations and a range (the
    file's [operating], or the problem's own rpm or frequency range)."""
    given = problem.rpm is not None or problem.frequency_hz is not None
    has_range = problem.system.operating or given
    if not problem.uses_response and not (problem.system.excitations and has_range):
        return None
    try:
        return problem.response_settings()
    except DesignError:
        return None


class Redesign:
    """A redesign problem with its NLP built once, solved for many data sets.

    Parameters
    ----------
    problem : RedesignProblem or MountSystem
        What to solve; a MountSystem with ``variant`` and problem options as keywords
        builds the problem here.
    variant : str, optional
        A registered variant (:data:`mountopt.optimize.variants.VARIANTS`): ``"penalty"``
        (the default), ``"clear-band"``, ``"force"``, ...
    options : SolverOptions, optional
        How to solve; keywords named like its fields override it.
    **kwargs
        Fields of :class:`~mountopt.optimize.problem.RedesignProblem` and
        :class:`SolverOptions`.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> redesign = Redesign(load_problem("v6_diesel"), "clear-band", vary=["orientation"])
    >>> [redesign.solve(band).n_in_band for band in [(9.0, 13.5), (10.0, 12.5)]]
    [0, 0]
    """

    def __init__(
        self,
        problem: RedesignProblem | MountSystem,
        variant: str | None = None,
        *,
        options: SolverOptions | None = None,
        **kwargs: Any,
    ) -> None:
        problem_kw, solver_kw = split_options(kwargs)
        if variant is not None:
            problem_kw["variant"] = variant
        self.problem = problem = RedesignProblem.of(problem, **problem_kw)
        self.options = (options or SolverOptions()).replace(**solver_kw)
        self.nlp = RedesignNLP(problem, self.options)
        self.initial_design = CheckedDesign(
            problem.space, np.zeros(problem.space.size), operating_point=problem.operating_point
        )
        self.initial_frequencies_hz = self.initial_design.frequencies_hz
        self._builds: dict[str, Redesign] = {}  # other structures: fallbacks, finer grids

    def build_for(self, problem: RedesignProblem) -> Redesign:
        """A build for ``problem`` with these options: this one if it serves it, else one
        built once and kept (a variant's fallback problem, a finer response grid, ...)."""
        try:
            self._serves(problem)
            return self
        except DesignError:
            pass
        key = problem.structure_key()
        if key not in self._builds:
            self._builds[key] = Redesign(problem, options=self.options)
        return self._builds[key]

    # --- the built structure -----------------------------------------------------------
    @property
    def space(self) -> DesignSpace:
        return self.problem.space

    @property
    def system(self) -> MountSystem:
        return self.problem.system

    @property
    def variant(self) -> str:
        return self.problem.variant

    def _serves(self, problem: RedesignProblem) -> None:
        """Raise unless this build can solve ``problem`` (same structure)."""
        built, asked = self.problem.structure(), problem.structure()
        flags = ("needs_deadband", "size_limit")
        for k in flags:  # a build with the dead band / size limit serves problems without
            if asked.pop(k) and not built[k]:
                what = "a dead band (deadband > 0)" if k == "needs_deadband" else "a size limit"
                raise DesignError(
                    f"this Redesign was built without {what}; build one with it "
                    "(e.g. Redesign(system, variant, deadband=...))"
                )
            built.pop(k)
        diff = sorted(k for k in built if built[k] != asked.get(k))
        if diff:
            raise DesignError(
                "these options change the NLP's structure and need a new Redesign: "
                + ", ".join(diff)
            )

    # --- solving -------------------------------------------------------------------------
    def solve(
        self,
        band: Sequence[float] | None = None,
        *,
        start_designs: np.ndarray | None = None,
        **overrides: Any,
    ) -> OptimizationResult:
        """Solve from the options' starts (or ``start_designs``); the best checked design.

        Parameters
        ----------
        band : (lo, hi), optional
            Undesirable band (Hz) of this solve; default the problem's.
        start_designs : array, optional
            Explicit normalised start designs, shape ``(k, size)`` (overrides ``starts``).
        **overrides
            Problem data (``weights``, ``deadband``, ``margin``, ``max_size``, ``bounds``,
            ...) and solver options of each solve (``starts``, ``seed``,
            ``raise_on_failure``, ...); those fixed at the build
            (:meth:`SolverOptions.build_option_names`) need a new Redesign.
        """
        t_total = time.perf_counter()
        problem_kw, solver_kw = split_options(overrides)
        fixed = sorted(
            k
            for k in set(solver_kw) & set(SolverOptions.build_option_names())
            if solver_kw[k] != getattr(self.options, k)
        )
        if fixed:
            raise DesignError(
                f"{', '.join(fixed)}: fixed when the NLP is built; pass it to a new "
                f"Redesign(..., {fixed[0]}=...)"
            )
        if band is not None:
            problem_kw["band"] = band
        problem = self.problem.replace(**problem_kw) if problem_kw else self.problem
        options = self.options.replace(**solver_kw) if solver_kw else self.options
        if start_designs is None:
            seeds = start_points(problem.space, options.starts, options.seed)
        else:
            seeds = np.atleast_2d(np.asarray(start_designs, dtype=float))
            if seeds.shape[1] != problem.space.size:
                raise DesignError(
                    f"start designs need {problem.space.size} columns, got {seeds.shape[1]}"
                )

        def multistart(p: RedesignProblem, o: SolverOptions, s: np.ndarray) -> OptimizationResult:
            return self._run(p, o, s, t_total)

        if problem.catalogue is not None:  # a discrete design space around the variant's NLP
            from mountopt.optimize.branch_bound import solve_catalogue

            return solve_catalogue(self, problem, options, seeds, multistart)
        return problem.variant_impl.solve(self, problem, options, seeds, multistart)

    def _run(
        self,
        problem: RedesignProblem,
        options: SolverOptions,
        seeds: np.ndarray,
        t_total: float,
        refinements: int = 0,
    ) -> OptimizationResult:
        """Multistart, check, fallback, grid refinement and the result, for one problem."""
        self._serves(problem)
        if problem.uses_band:
            problem.require_band()
        checked = self.run_starts(problem, options, seeds)
        best, status = _best_start(checked)
        chosen = checked[best]
        n_ok = sum(c.status in st.SUCCESS_STATUSES for c in checked)
        band = problem.band
        facts = summary.SolveFacts(
            starts=summary.StartCounts(
                total=len(checked),
                converged=n_ok,
                capped=sum(c.raw.status == st.ITERATION_LIMIT for c in checked),
                max_iter=self.options.max_iter,
                max_wall_time_s=self.options.max_wall_time_s,
            ),
            objective=chosen.objective,
            F=chosen.F,
            frequencies_hz=tuple(float(f) for f in chosen.frequencies_hz),
            n_in_band=int(count_in_band(chosen.frequencies_hz, *band)) if band else 0,
            nearest=summary.nearness(chosen.frequencies_hz, band),
            return_status=chosen.raw.return_status,
            violations=chosen.violations,
        )
        reported = chosen
        if n_ok == 0 and status == st.INFEASIBLE and options.find_best_penalty:
            fallback = problem.variant_impl.fallback(self, problem, options, seeds)
            if fallback is not None:
                reported, found = fallback
                facts = dataclasses.replace(facts, fallback=found)
        if problem.uses_response and n_ok and refinements < MAX_REFINEMENTS:
            refined = self._refined(problem, chosen)
            if refined is not None:
                # the fine grid found more than the NLP's grid: a grid with those points, and
                # again from the designs found (the best first; warm starts are cheap). A
                # grid of the same size is data, not structure: no new build.
                sub = self.build_for(refined)
                found = [c.raw.E for c in checked if c.status in st.SUCCESS_STATUSES]
                again = np.vstack([chosen.raw.E, *[E for E in found if E is not chosen.raw.E]])
                return sub._run(refined, options, again, t_total, refinements + 1)
        result = self._result(problem, status, facts, checked, best, reported, t_total, refinements)
        if result.status == st.OPTIMAL_INACCURATE:
            warnings.warn(
                "IPOPT stopped at its acceptable level, not its optimal tolerance: "
                + result.message,
                InaccurateSolutionWarning,
                stacklevel=4,
            )
        if options.raise_on_failure and result.status in (st.FAILED, st.CHECK_FAILED):
            raise SolverError(f"redesign failed ({result.status}): {result.message}", result)
        return result

    def run_starts(
        self,
        problem: RedesignProblem,
        options: SolverOptions,
        seeds: np.ndarray,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> list[CheckedStart]:
        """IPOPT and the check from every start: here, or spread over ``options.jobs``
        worker processes (the same code runs there; the answers do not depend on where).

        ``lower``, ``upper``: bounds of the normalised changes other than the problem's
        (data, not structure: e.g. a branch and bound's node), within them. The problem's
        are its design space's (with a catalogue, within its node's parts).
        """
        values = self.nlp.values_for(problem)
        lower = problem.lower if lower is None else np.maximum(problem.lower, lower)
        upper = problem.upper if upper is None else np.minimum(problem.upper, upper)
        jobs = min(options.jobs, len(seeds))
        if jobs <= 1:
            return [
                self._check(problem, self.nlp.solve(E0, values, lower, upper), values)
                for E0 in seeds
            ]
        from mountopt.optimize import parallel

        key = problem.structure_key()
        _BUILDS[key] = self  # inherited by forked workers; spawned ones build from the text
        text = json.dumps(
            {
                "problem": problem.to_dict(),
                "options": self.options.to_dict(),
                "lower": lower.tolist(),
                "upper": upper.tolist(),
            }
        )
        from mountopt.optimize.trust import trusted_modules

        trusted = trusted_modules()  # the workers trust what this process does
        chunks = np.array_split(np.arange(len(seeds)), min(len(seeds), CHUNKS_PER_JOB * jobs))
        out: list[CheckedStart | None] = [None] * len(seeds)
        from concurrent.futures.process import BrokenProcessPool

        method = parallel.start_method()  # how the pool below starts its workers
        pool = parallel.executor(jobs)
        try:
            futures = {
                pool.submit(_worker_starts, key, text, seeds[c].tolist(), trusted): c
                for c in chunks
                if c.size
            }
            for fut in cf.as_completed(futures):
                try:
                    done = fut.result()
                except BrokenProcessPool:
                    raise SolverError(parallel.broken_pool_message(method)) from None
                for i, d in zip(futures[fut], done, strict=True):
                    out[i] = CheckedStart.from_dict(d, self.nlp)
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            _BUILDS.pop(key, None)
        return [c for c in out if c is not None]

    def _check(
        self, problem: RedesignProblem, raw: RawSolve, values: ParameterValues
    ) -> CheckedStart:
        """The independent check of one IPOPT run (eigh, every criterion's numpy rows, the
        variant's objective)."""
        values = values.updated(raw.start_parameters)
        design = CheckedDesign(
            problem.space,
            raw.E,
            _settings_or_none(problem),
            operating_point=problem.operating_point,
        )
        f = design.frequencies_hz
        # the lifted eigenpairs against eigh of the same (static-rate) stiffness
        err = float(
            np.max(np.abs(np.sort(raw.nlp_frequencies_hz) - design.lifted_modes.frequencies_hz))
        )
        band = problem.band
        F = float(band_penalty(f, *band)) if band is not None else 0.0
        S = float(size_penalty(raw.E, problem.deadband))
        a, b = problem.weights
        P = a * F + b * S
        violations: list[str] = []
        if err > FREQUENCY_CHECK_RTOL * float(f.max()):
            violations.append(f"NLP frequencies differ from eigh by {err:.3g} Hz")
        for criterion in problem.criteria:
            msg = criterion.check(design, values)
            if msg:
                violations.append(msg)
        objective, bad = problem.variant_impl.checked_objective(
            self.nlp, problem, design, raw, values, (F, S, P)
        )
        violations += bad
        status = raw.status
        if status in st.SUCCESS_STATUSES and violations:
            status = st.CHECK_FAILED
        return CheckedStart(raw, status, f, err, F, S, P, objective, tuple(violations), design)

    def _refined(self, problem: RedesignProblem, c: CheckedStart) -> RedesignProblem | None:
        """The problem on a better NLP grid, or None where the grid agrees with the fine
        check: what the variant (for its objective's measure) and the criteria ask for goes
        into the grid."""
        design = c.design or CheckedDesign(
            problem.space,
            c.raw.E,
            _settings_or_none(problem),
            operating_point=problem.operating_point,
        )
        settings = problem.response_settings()
        variant = problem.variant_impl
        measure = variant.refinement_measure(settings)
        old = settings.values
        nlp_m = measure_values(design.response(measure, "nlp"), measure)
        own = variant.refine(problem, design, measure, nlp_m)
        if isinstance(own, RedesignProblem):
            return own
        add = list(own)
        values = self.nlp.values_for(problem).updated(c.raw.start_parameters)
        for criterion in problem.criteria:
            add += list(criterion.refinement(design, values))
        known = set(np.round(old, 12))
        add = sorted({round(v, 12) for v in add} - known)
        if not add:
            return None
        # the same number of points, so the same build: the range's ends, the points found,
        # then the old points where the measure is largest (where the peak can be)
        keep = [old[0], old[-1], *add[: settings.points - 2]]
        rest = [
            old[i]
            for i in np.argsort(-nlp_m)
            if round(old[i], 12) not in {round(k, 12) for k in keep}
        ]
        grid = sorted(keep + rest[: settings.points - len(keep)])
        return problem.replace(nlp_grid=tuple(float(v) for v in grid))

    def _result(
        self,
        problem: RedesignProblem,
        status: str,
        facts: summary.SolveFacts,
        checked: list[CheckedStart],
        best: int,
        reported: CheckedStart,
        t_total: float,
        refinements: int = 0,
    ) -> OptimizationResult:
        """The result: the design, its check and penalties are the reported start's (the
        best start, or the variant's fallback design); the statistics are the multistart's
        best start's."""
        band = problem.band
        design = reported.design or CheckedDesign(
            problem.space,
            reported.raw.E,
            _settings_or_none(problem),
            operating_point=problem.operating_point,
        )
        values = problem.parameter_values().updated(reported.raw.start_parameters)
        report = [r for c in problem.criteria for r in c.report(design, values)]
        chosen = checked[best]
        return OptimizationResult(
            problem=problem,
            status=status,
            success=status in st.SUCCESS_STATUSES,
            message=summary.message(problem, status, facts),
            design=Design(
                E=reported.raw.E,
                system=problem.space.system_at(
                    reported.raw.E, name=f"{problem.system.name}_redesign"
                ),
                frequencies_hz=reported.frequencies_hz,
                nlp_frequencies_hz=reported.raw.nlp_frequencies_hz,
                frequency_check_error_hz=reported.error_hz,
            ),
            penalties=Penalties(
                F=reported.F,
                S=reported.S,
                P=reported.P,
                objective=reported.objective,
                initial_F=float(band_penalty(self.initial_frequencies_hz, *band)) if band else 0.0,
            ),
            stats=SolverStats(
                iterations=chosen.raw.iterations,
                evaluations=chosen.raw.evaluations,
                solve_time_s=chosen.raw.solve_time_s,
                total_time_s=time.perf_counter() - t_total,
                build_time_s=self.nlp.build_time_s,
                return_status=chosen.raw.return_status,
                best_start=best,
                n_starts=len(checked),
                n_success=facts.starts.converged,
            ),
            start_rows=_start_rows(checked, band),
            constraint_rows=tuple(report),
            start_frequencies_hz=self.initial_frequencies_hz,
            response=self._response_summary(problem, design, refinements)
            if design.response_settings is not None
            else None,
            facts=facts,
        )

    def _response_summary(
        self, problem: RedesignProblem, design: CheckedDesign, refinements: int
    ) -> ResponseSummary:
        """The forced response of the final and the start design, from the fine-grid check."""
        settings = design.response_settings
        start = CheckedDesign(
            problem.space,
            np.zeros(problem.space.size),
            settings,
            operating_point=problem.operating_point,
        )
        fine, start = design.response(settings), start.response(settings)
        m = measure_values(fine, settings)
        grid = design.response(settings, "nlp")
        peak_rss, at = fine.peak()
        from mountopt.analysis.response import peak_at_range_end

        end = peak_at_range_end(fine, np.sqrt(m))
        return ResponseSummary(
            label=settings.label(),
            definition=settings.definition,
            unit=settings.unit,
            statistic=settings.statistic,
            axis=settings.axis,
            value=statistic_of(m, fine.values, settings.statistic),
            nlp_value=statistic_of(measure_values(grid, settings), grid.values, settings.statistic),
            initial_value=statistic_of(
                measure_values(start, settings), start.values, settings.statistic
            ),
            peak_force_n=peak_rss,
            initial_peak_force_n=start.peak()[0],
            peak_at=at,
            nlp_points=int(grid.values.size),
            fine_points=int(fine.values.size),
            refinements=refinements,
            in_nlp=problem.uses_response,
            peak_at_end=None if end is None else end.side,
            nearest_resonance=None if end is None else end.resonance,
            nearest_resonance_mode=None if end is None else end.mode,
        )


#: Starts go to the workers in this many chunks per worker: small enough that the last chunk
#: leaves the other workers idle briefly (at 1000 V-6 starts on 2 workers, 31 starts, about
#: 0.3 s, instead of 1.2 s with 4 per worker), large enough that a chunk's round trip (the
#: problem parsed from its text, about 2 ms) stays small.
CHUNKS_PER_JOB = 16
#: Builds a forked worker inherits from its parent (by structure key), and a worker's own.
_BUILDS: dict[str, Redesign] = {}


def _worker_starts(
    key: str, text: str, starts: list[list[float]], trusted: tuple[str, ...] = ()
) -> list[dict[str, Any]]:
    """In a worker: IPOPT and the check from each start; plain data back."""
    from mountopt.optimize.trust import trust_module

    trust_module(*trusted)
    d = json.loads(text)
    problem = RedesignProblem.from_dict(d["problem"])
    if key not in _BUILDS:
        _BUILDS.clear()
        _BUILDS[key] = Redesign(problem, options=SolverOptions(**{**d["options"], "jobs": 1}))
    redesign = _BUILDS[key]
    serial = redesign.options.replace(jobs=1)
    lower, upper = (np.asarray(d[k], dtype=float) for k in ("lower", "upper"))
    checked = redesign.run_starts(problem, serial, np.asarray(starts, dtype=float), lower, upper)
    return [c.to_dict(redesign.nlp) for c in checked]


def _raw_to_dict(raw: RawSolve, nlp: RedesignNLP) -> dict[str, Any]:
    d = {f.name: getattr(raw, f.name) for f in dataclasses.fields(raw)}
    for k in ("E", "x", "nlp_frequencies_hz"):
        d[k] = np.asarray(d[k]).tolist()
    d["block_frequencies_hz"] = [np.asarray(b).tolist() for b in raw.block_frequencies_hz]
    order = nlp.context.parameters
    d["start_parameters"] = [
        [order.index(h), np.asarray(v).tolist()] for h, v in raw.start_parameters.items()
    ]
    return d


def _raw_from_dict(d: dict[str, Any], nlp: RedesignNLP) -> RawSolve:
    order = nlp.context.parameters
    d = dict(d)
    for k in ("E", "x", "nlp_frequencies_hz"):
        d[k] = np.asarray(d[k], dtype=float)
    d["block_frequencies_hz"] = tuple(np.asarray(b, dtype=float) for b in d["block_frequencies_hz"])
    d["start_parameters"] = {
        order[i]: (tuple(v) if isinstance(v, list) else v) for i, v in d["start_parameters"]
    }
    return RawSolve(**d)


def _best_start(checked: list[CheckedStart]) -> tuple[int, str]:
    """The best verified start (lowest objective), else the one closest to feasible."""
    ok = [i for i, c in enumerate(checked) if c.status in st.SUCCESS_STATUSES]
    if ok:
        best = min(ok, key=lambda i: (checked[i].objective, i))
        return best, checked[best].status
    best = min(
        range(len(checked)),
        key=lambda i: (checked[i].raw.max_constraint_violation, checked[i].objective),
    )
    status = checked[best].status
    if any(c.status == st.INFEASIBLE for c in checked):
        status = st.INFEASIBLE
    return best, status


def _start_rows(
    checked: list[CheckedStart], band: tuple[float, float] | None
) -> tuple[dict[str, Any], ...]:
    """One plain row per start (``result.starts`` makes them a DataFrame when asked)."""
    return tuple(
        {
            "start": i,
            "status": c.status,
            "success": c.status in st.SUCCESS_STATUSES,
            "objective": c.objective,
            "F": c.F,
            "S": c.S,
            "P": c.P,
            "n_in_band": int(count_in_band(c.frequencies_hz, *band)) if band else 0,
            "iterations": c.raw.iterations,
            "evaluations": c.raw.evaluations,
            "solve_time_s": c.raw.solve_time_s,
            "frequency_check_error_hz": c.error_hz,
            "return_status": c.raw.return_status,
            "problems": "; ".join(c.violations),
            **{f"f{k + 1}_hz": v for k, v in enumerate(c.frequencies_hz)},
        }
        for i, c in enumerate(checked)
    )


def optimize(
    system: MountSystem | RedesignProblem, band: Sequence[float] | None = None, **options: Any
) -> OptimizationResult:
    """Redesign the mounts: build the problem, solve it, return the checked result.

    ``options`` are the fields of :class:`~mountopt.optimize.problem.RedesignProblem`
    (``variant``, ``vary``, ``mounts``, ``weights``, ``deadband``, ``scales``, ``bounds``,
    ``margin``, ``objective``, ``max_size``, ``constraints``, ...) and of
    :class:`SolverOptions` (``starts``, ``seed``, ``raise_on_failure``, ...).

    Returns
    -------
    OptimizationResult
        Checked with LAPACK ``eigh`` on the final design. Warns
        (:class:`~mountopt.errors.InaccurateSolutionWarning`) on an inaccurate solve, and
        (:class:`~mountopt.errors.IgnoredOptionWarning`) for an option the problem does not
        read (:meth:`~mountopt.optimize.problem.RedesignProblem.ignored_options`); raises
        :class:`~mountopt.errors.SolverError` on a failed one unless ``raise_on_failure`` is
        false. An infeasible clear-band returns ``status="infeasible"``, ``success=False``.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> r = optimize(load_problem("v6_diesel"), (9.0, 13.5), variant="clear-band",
    ...              vary=["orientation"])
    >>> r.success, r.n_in_band
    (True, 0)
    """
    problem_kw, solver_kw = split_options(options)
    if band is not None:
        problem_kw["band"] = band
    problem = RedesignProblem.of(system, **problem_kw)
    warn_ignored(problem, problem_kw)  # an option that changes nothing is said, once
    return Redesign(problem, options=SolverOptions(**solver_kw)).solve()
