"""Optimisation of mount positions, stiffnesses and orientations with CasADi and IPOPT.

The rooms: :mod:`~mountopt.optimize.problem` (*what* is solved, one option set),
:mod:`~mountopt.optimize.solver` (*how*: the built NLP, multistart, checks),
:mod:`~mountopt.optimize.nlp` (the lifted eigenpair NLP), :mod:`~mountopt.optimize.criterion`
(the criterion contract), :mod:`~mountopt.optimize.variants` (one object per variant, in a
registry), :mod:`~mountopt.optimize.options` (how to solve), :mod:`~mountopt.optimize.result`,
:mod:`~mountopt.optimize.summary` (what a result says) and :mod:`~mountopt.optimize.status`.
Imported on first use: a module of the package (``mountopt.optimize.flags``) does not
import the solver.
"""

from mountopt.lazy import lazy_attributes

_NAMES = {
    "DEFAULT_SCALES": "mountopt.model.design",
    "DEFAULT_VARY": "mountopt.model.design",
    "GROUPS": "mountopt.model.design",
    "DesignSpace": "mountopt.model.design",
    "check_band": "mountopt.model.validate",
    "BandClearance": "mountopt.optimize.criterion",
    "Criterion": "mountopt.optimize.criterion",
    "SizeLimit": "mountopt.optimize.criterion",
    "row": "mountopt.optimize.criterion",
    "NLPParameter": "mountopt.optimize.parameters",
    "ParameterValues": "mountopt.optimize.parameters",
    "band_penalty": "mountopt.optimize.penalties",
    "count_in_band": "mountopt.optimize.penalties",
    "size_penalty": "mountopt.optimize.penalties",
    "DEFAULT_WEIGHTS": "mountopt.optimize.problem",
    "RedesignProblem": "mountopt.optimize.problem",
    "OptimizationResult": "mountopt.optimize.result",
    "Redesign": "mountopt.optimize.solver",
    "SolverOptions": "mountopt.optimize.solver",
    "optimize": "mountopt.optimize.solver",
    "start_points": "mountopt.optimize.solver",
    "trust_module": "mountopt.optimize.trust",
}
__all__ = sorted(_NAMES)
__getattr__, __dir__ = lazy_attributes(__name__, _NAMES, globals())
