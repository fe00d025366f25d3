"""Plots for the workbench (matplotlib, an optional extra: ``pip install "mountopt[plot]"``).

Every function takes plain mountopt objects, draws on a given or new matplotlib ``Axes`` and
returns it (or the ``Figure``/animation), so notebooks can compose them and tests can
inspect what was drawn.
"""

from mountopt.plotting.energy import plot_energy
from mountopt.plotting.mode_shapes import animate_mode, body_box, plot_mode, save_animation
from mountopt.plotting.pareto import plot_pareto
from mountopt.plotting.report import build_report
from mountopt.plotting.response import plot_response, plot_time_history
from mountopt.plotting.spectrum import plot_spectrum

__all__ = [
    "animate_mode",
    "body_box",
    "build_report",
    "plot_energy",
    "plot_mode",
    "plot_pareto",
    "plot_response",
    "plot_spectrum",
    "plot_time_history",
    "save_animation",
]
