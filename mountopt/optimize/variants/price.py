"""``price``: the cheapest catalogue parts that meet every criterion (a band, if given, is
cleared too). Needs a catalogue with a price for every part (``catalogue=``,
``--catalogue``; the command line's ``--objective price``).

The price of a design is the sum of its mounts' parts' prices (every mount pays for its own
piece, ``same`` groups too). At a node of the search the rates are continuous within the
node's box, and the NLP minimises an affine underestimator of the node's parts' prices
(:meth:`~mountopt.optimize.catalogue.CatalogueLayout.price_model`, per mount, NLP data): at
one part per mount it is exactly the price. The proven bound of a node
(:meth:`Price.objective_bound`) is the least price of the parts it allows.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.errors import DesignError, Keyword
from mountopt.optimize.criterion import BandClearance
from mountopt.optimize.variants.base import NLPObjective, Rows, Variant

if TYPE_CHECKING:
    from mountopt.optimize.box import DesignBox
    from mountopt.optimize.criterion import Criterion
    from mountopt.optimize.nlp import NLPContext
    from mountopt.optimize.parameters import NLPParameter
    from mountopt.optimize.problem import RedesignProblem
    from mountopt.optimize.summary import Names, SolveFacts

__all__ = ["Price"]


def _model_value(space: Any, coefficients: Any, E: Any, scale: float = 1.0) -> Any:
    """``sum_m c0_m + c_m . factors_m`` (numpy or CasADi; the coefficients of a mount
    without a part are zero)."""
    c = coefficients
    total = 0.0
    for m, factors in enumerate(space.factors(E)):
        total = total + c[4 * m] + sum(c[4 * m + 1 + a] * factors[a] for a in range(3))
    return total / scale


class Price(Variant):
    """Minimise the total price of the catalogue parts (see the module docs)."""

    name = "price"
    help = "the cheapest catalogue parts that meet every criterion (needs --catalogue)"
    requires_band = False
    requires_catalogue = True
    reads_modes = False  # its objective is the parts' price (a band adds its criterion)

    def check(self, problem: RedesignProblem) -> None:
        if problem.catalogue is None:
            raise DesignError(
                "the price variant chooses catalogue parts: give ", Keyword("catalogue", "...")
            )
        missing = [p.name for p in problem.catalogue.parts if p.price is None]
        if missing:
            raise DesignError(
                f"part {missing[0]} of {problem.catalogue.name} has no price "
                f"({len(missing)} parts without one): the price variant needs every price"
            )

    def implied_criteria(self, problem: RedesignProblem) -> tuple[Criterion, ...]:
        return (BandClearance(),) if problem.band is not None else ()

    @staticmethod
    def handle(problem: Any) -> NLPParameter:
        from mountopt.optimize.catalogue import price_handle

        return price_handle(len(problem.system.mounts))

    def parameter_values(self, problem: RedesignProblem) -> dict[NLPParameter, Any]:
        layout = problem.catalogue_layout
        return {self.handle(problem): layout.price_model(problem.allowed_parts)}

    def objective(self, ctx: NLPContext, rows: Rows) -> NLPObjective:
        problem = ctx.problem
        c = ctx.parameter(self.handle(problem))
        # scaled to order one for IPOPT: the mean part price per mount
        prices = problem.catalogue.prices
        scale = float(np.mean(prices)) * len(problem.catalogue_layout.mounts) or 1.0
        return NLPObjective(_model_value(ctx.space, c, ctx.E, scale))

    def checked_objective(self, nlp, problem, design, raw, values, penalties):
        """The price model at the design: at one part per mount, the parts' price."""
        c = np.asarray(values[self.handle(problem)], dtype=float)
        return float(_model_value(problem.space, c, np.asarray(raw.E, dtype=float))), []

    def objective_bound(self, problem: RedesignProblem, box: DesignBox) -> np.ndarray:
        return box.price

    def success_message(self, problem: RedesignProblem, facts: SolveFacts, names: Names) -> str:
        from mountopt.optimize.summary import nearness_text

        currency = problem.catalogue.currency
        text = f"price {facts.objective:,.2f}{' ' + currency if currency else ''}"
        if problem.band is not None:
            lo, hi = problem.band
            text += f", all frequencies outside {lo:g}-{hi:g} Hz"
            text += nearness_text(facts.nearest, names)
        return text
