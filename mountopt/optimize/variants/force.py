"""``force``: the least transmitted force over the operating range (the problem's measure and
statistic), with ``max_size`` as the limit on the change; a band, if given, is cleared too."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.optimize.criterion import BandClearance
from mountopt.optimize.response_block import local_maxima, measure_values, statistic_of
from mountopt.optimize.variants.base import NLPObjective, Rows, Variant

if TYPE_CHECKING:
    from mountopt.optimize.check import CheckedDesign
    from mountopt.optimize.criterion import Criterion
    from mountopt.optimize.nlp import NLPContext
    from mountopt.optimize.problem import RedesignProblem
    from mountopt.optimize.summary import Names, SolveFacts

__all__ = ["REFINE_POINTS", "REFINE_RTOL", "RESPONSE_CHECK_RTOL", "Force"]

#: The forced response is checked on a grid ten times finer than the NLP's; where its value
#: exceeds the NLP grid's by more than this (relative), the grid is refined and the problem
#: solved again from the design found (at most ``solver.MAX_REFINEMENTS`` times).
REFINE_RTOL = 1e-3
#: Fine-grid maxima added to the NLP grid per refinement.
REFINE_POINTS = 3
#: The NLP's lifted responses must agree with numpy on the NLP grid to this (relative).
RESPONSE_CHECK_RTOL = 1e-5
#: A grid of more points than this makes the build take seconds (benchmark case 11).
LONG_BUILD_POINTS = 41


class Force(Variant):
    """Minimise the peak (an epigraph over the grid) or the mean square of the measure."""

    name = "force"
    help = "least transmitted force over the operating range"
    requires_band = False
    uses_response = True
    reads_modes = False  # its objective is the forced response (a band adds its criterion)

    def implied_criteria(self, problem: RedesignProblem) -> tuple[Criterion, ...]:
        return (BandClearance(),) if problem.band is not None else ()

    def long_build(self, problem: RedesignProblem) -> bool:
        return problem.grid_points > LONG_BUILD_POINTS

    def objective(self, ctx: NLPContext, rows: Rows) -> NLPObjective:
        settings = ctx.problem.response_settings()
        measures = ctx.response(settings).grid_measure(settings)
        if settings.statistic == "peak":
            # epigraph: z >= every grid point's squared measure (scaled to ~1)
            # its start: the largest measure at the start (the lifted variables the measures
            # depend on at their own start values)
            at_start = ctx.start_function("m0", measures, list(ctx.variables))
            z = ctx.add_variables(
                "z_force", 1, lambda E0, p: np.array([np.max(at_start(E0, p)) * 1.001 + 1e-6])
            )
            for m in measures:
                rows(z - m, 0.0, math.inf)
            return NLPObjective(z)
        grid = ctx.response(settings).grid
        weights = np.diff(grid)
        trap = np.zeros(grid.size)
        trap[:-1] += weights / 2
        trap[1:] += weights / 2
        return NLPObjective(
            sum(float(t) * m for t, m in zip(trap / (grid[-1] - grid[0]), measures, strict=True))
        )

    def checked_objective(self, nlp, problem, design, raw, values, penalties):
        """The statistic on the fine grid; the NLP's lifted responses against numpy's on the
        NLP grid."""
        settings = problem.response_settings()
        fine = design.response(settings)
        objective = statistic_of(measure_values(fine, settings), fine.values, settings.statistic)
        nlp_grid = measure_values(design.response(settings, "nlp"), settings)
        p = nlp.context.parameter_vector(values)
        lifted = np.array(nlp.grid_measure_function(settings)(raw.x, p)).ravel()
        gap = float(np.max(np.abs(lifted - nlp_grid)) / max(float(nlp_grid.max()), 1e-300))
        bad = []
        if gap > RESPONSE_CHECK_RTOL:
            bad.append(f"NLP forced responses differ from numpy by {gap:.3g} (relative)")
        return objective, bad

    def refinement_measure(self, settings: Any) -> Any:
        return settings

    def refine(
        self, problem: RedesignProblem, design: CheckedDesign, settings: Any, nlp_measure: Any
    ) -> list[float] | RedesignProblem:
        """The fine grid's maxima above what the NLP grid sees (peak), or a finer grid where
        the mean square needs more points."""
        fine = design.response(settings)
        fine_m = measure_values(fine, settings)
        if settings.statistic == "peak":
            top = float(nlp_measure.max())
            idx = [i for i in local_maxima(fine_m) if fine_m[i] > top * (1 + REFINE_RTOL) ** 2]
            return [float(fine.values[i]) for i in idx[:REFINE_POINTS]]
        fine_v = statistic_of(fine_m, fine.values, "mean_square")
        nlp_v = statistic_of(nlp_measure, settings.values, "mean_square")
        from mountopt.optimize.response_block import MAX_NLP_GRID_POINTS

        finer = 2 * settings.points - 1
        if abs(fine_v - nlp_v) > REFINE_RTOL * fine_v and finer <= MAX_NLP_GRID_POINTS:
            # the integral needs more points: a finer linear grid (a new build)
            return problem.replace(grid_points=finer, nlp_grid=None)
        return []

    def success_message(self, problem: RedesignProblem, facts: SolveFacts, names: Names) -> str:
        s = problem.response_settings()
        return f"{s.label()} {facts.objective:.4g} {s.unit} (fine grid)"
