"""Design criteria beyond the paper, as smooth NLP constraints with numpy checks.

Pass any combination to :func:`mountopt.optimize.optimize` or :func:`mountopt.studies.sweep`
(``constraints=[...]``), with the paper's penalty or with clear-band. Each adds smooth
constraints to the NLP (exact derivatives), checks itself on the final design with plain
numpy/scipy, and reports a row per item in ``result.constraints``.

:class:`Criterion` is the contract (see :mod:`mountopt.optimize.criterion`): subclass it to
write your own; :func:`row` makes a report row.
"""

from mountopt.criteria.decoupling import MinEnergyShare, RobustDecoupling
from mountopt.criteria.force import MaxForce
from mountopt.criteria.frequencies import FrequencyRange, FrequencyWindows, MinSeparation, ModeOrder
from mountopt.criteria.rates import RateRatio
from mountopt.criteria.robust import RobustClearance
from mountopt.criteria.static import RollAxisAlignment, StaticDeflectionLimits
from mountopt.optimize.criterion import (
    BandClearance,
    Criterion,
    SizeLimit,
    clearance_edges,
    criterion_from_spec,
    row,
)

__all__ = [
    "BandClearance",
    "Criterion",
    "FrequencyRange",
    "FrequencyWindows",
    "MaxForce",
    "MinEnergyShare",
    "MinSeparation",
    "ModeOrder",
    "RateRatio",
    "RobustClearance",
    "RobustDecoupling",
    "RollAxisAlignment",
    "SizeLimit",
    "StaticDeflectionLimits",
    "clearance_edges",
    "criterion_from_spec",
    "row",
]
