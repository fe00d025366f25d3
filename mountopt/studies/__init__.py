"""Trade-off studies: Pareto sweeps over weights, size limits and clearance margins."""

from mountopt.studies.sweep import SweepResult, load_sweep, row_system, sweep

__all__ = ["SweepResult", "load_sweep", "row_system", "sweep"]
