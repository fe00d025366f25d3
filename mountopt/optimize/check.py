"""The independent check: a final design seen through plain numpy/scipy, never the NLP.

:class:`CheckedDesign` is what every criterion's ``rows`` receives: the design as a
:class:`~mountopt.model.system.MountSystem`, its normalised changes, and its modes from
LAPACK ``eigh`` (numpy; computed once, shared by all criteria).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from mountopt.model.design import DesignSpace
from mountopt.model.eigen import Modes
from mountopt.model.system import MountSystem

__all__ = ["FREQUENCY_CHECK_RTOL", "CheckedDesign"]

#: The NLP's frequencies must agree with eigh of the final design to this relative
#: tolerance (1e-4 Hz at 10 Hz): far above IPOPT's feasibility tolerance (~1e-8 relative),
#: far below any difference an engineer would see.
FREQUENCY_CHECK_RTOL = 1e-5


@dataclass(frozen=True, eq=False)
class CheckedDesign:
    """A design of a design space, analysed independently (LAPACK ``eigh``)."""

    space: DesignSpace
    E: np.ndarray
    response_settings: Any = None  # the problem's forced-response grid, if it has one
    _responses: dict[Any, Any] = field(default_factory=dict, repr=False)
    #: the design itself where it is not exactly ``space.system_at(E)`` (a rounded design)
    given_system: MountSystem | None = None
    #: with force-deflection curves: the load case of the operating point (None: the weight)
    operating_point: str | None = None
    #: the linear system at that operating point where it is solved already (a catalogue
    #: leaf with curves solves it once, for its residual too)
    given_linear: MountSystem | None = None

    @cached_property
    def system(self) -> MountSystem:
        return self.given_system if self.given_system is not None else self.space.system_at(self.E)

    @cached_property
    def linear(self) -> MountSystem:
        """The linear system the modes and responses take: the design itself, or with
        force-deflection curves the design at its operating point (the equilibrium solved
        again by Newton on the exact curves, each curve axis at its tangent rate there)."""
        if not self.system.has_curves:
            return self.system
        if self.given_linear is not None:
            return self.given_linear
        from mountopt.analysis.operating_point import operating_point

        return operating_point(self.system, self.operating_point).linear

    @cached_property
    def modes(self) -> Modes:
        """The design's modes with the rates the analysis uses (supports in series; a mount
        table at each mode's own frequency: :func:`~mountopt.analysis.modal.rates_used`)."""
        system = self.linear
        if not system.has_tables:
            return self.lifted_modes
        from mountopt.analysis.modal import own_frequency_modes

        lam, u, _, _ = own_frequency_modes(system)
        return Modes(lam, u, system.mass_matrix())

    @cached_property
    def lifted_modes(self) -> Modes:
        """eigh of the stiffness the NLP lifts (the static rates, supports in series; with
        curves, the tangent rates at the operating point): what the NLP's eigenpairs are
        checked against."""
        return Modes.of(self.linear.stiffness_matrix(), self.linear.mass_matrix())

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.modes.frequencies_hz

    def response(self, settings: Any, grid: str = "fine") -> Any:
        """The numpy forced response of this design on the check's ``fine`` grid (ten times
        the NLP's) or on the NLP's own ``nlp`` grid; computed once per grid."""
        from mountopt.analysis.response import frequency_response

        values = settings.fine_values if grid == "fine" else settings.values
        key = (
            grid,
            settings.axis,
            settings.range,
            settings.excitation,
            values.size,
            tuple(np.round(values, 12)),
        )
        if key not in self._responses:
            self._responses[key] = frequency_response(
                self.linear,
                values=values,
                excitation=settings.excitation,
                **{settings.axis: settings.range},
            )
        return self._responses[key]
