"""mountopt: design of vibration isolation systems (a rigid body on compliant mounts).

Reproduces and extends ENGSIM (Spiekermann, Radcliffe & Goodman, ASME J. Mech. Trans.
Autom. Des. 107, 1985): modal analysis of a six-DOF rigid body on linear mounts, and
optimisation of mount positions, stiffnesses and orientations with CasADi and IPOPT.

``import mountopt`` is light: the model and problem files load at once; analysis (scipy,
pandas) and optimisation (CasADi) load on first use.

Examples
--------
>>> import mountopt
>>> system = mountopt.load_problem("v6_diesel")
>>> mountopt.analyze(system).frequencies_hz.round(2).tolist()
[4.47, 5.97, 7.48, 9.87, 12.27, 16.45]
"""

from __future__ import annotations

from mountopt.errors import (
    DesignError,
    InaccurateSolutionWarning,
    InvalidSystemError,
    MountoptError,
    MountoptWarning,
    ProblemFileError,
    SolverError,
    UnrestrainedSystemError,
)
from mountopt.io.problem_file import dumps_problem, load_problem, loads_problem, save_problem
from mountopt.io.registry import shipped_problems
from mountopt.lazy import lazy_attributes
from mountopt.model.system import DOF_LABELS, MOUNT_AXES, Body, LoadCase, Mount, MountSystem

__version__ = "0.1.0"

# Heavier parts, imported on first attribute access (PEP 562).
_LAZY = {
    "ModalAnalysis": "mountopt.analysis.modal",
    "analyze": "mountopt.analysis.modal",
    "natural_frequencies": "mountopt.analysis.modal",
    "static_deflection": "mountopt.analysis.static",
    "check_restrained": "mountopt.model.restraint",
    "RedesignProblem": "mountopt.optimize.problem",
    "Redesign": "mountopt.optimize.solver",
    "sweep": "mountopt.studies.sweep",
}

__all__ = [
    "DOF_LABELS",
    "MOUNT_AXES",
    "Body",
    "DesignError",
    "InaccurateSolutionWarning",
    "InvalidSystemError",
    "LoadCase",
    "Mount",
    "MountSystem",
    "MountoptError",
    "MountoptWarning",
    "ProblemFileError",
    "SolverError",
    "UnrestrainedSystemError",
    "__version__",
    "dumps_problem",
    "load_problem",
    "loads_problem",
    "save_problem",
    "shipped_problems",
    *_LAZY,
]


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
