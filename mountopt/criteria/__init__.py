"""Design criteria beyond the paper, as smooth NLP constraints with numpy checks.

Pass any combination to :func:`mountopt.optimize.optimize` (``constraints=[...]``), with the
paper's penalty or with clear-band. Each adds smooth constraints to the NLP (exact
derivatives), checks itself on the final design with plain numpy/scipy, and reports a row
per item in ``result.constraints``.
"""

from mountopt.criteria.modal import FrequencyWindows, MinEnergyShare, MinSeparation
from mountopt.criteria.robust import RobustClearance
from mountopt.criteria.static import RollAxisAlignment, StaticDeflectionLimits

__all__ = [
    "FrequencyWindows",
    "MinEnergyShare",
    "MinSeparation",
    "RobustClearance",
    "RollAxisAlignment",
    "StaticDeflectionLimits",
]
