"""The independent check: a final design seen through plain numpy/scipy, never the NLP.

:class:`CheckedDesign` is what every criterion's ``rows`` receives: the design as a
:class:`~mountopt.model.system.MountSystem`, its normalised changes, and its modes from
scipy ``eigh`` (computed once, shared by all criteria).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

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
    """A design of a design space, analysed independently (scipy ``eigh``)."""

    space: DesignSpace
    E: np.ndarray

    @cached_property
    def system(self) -> MountSystem:
        return self.space.system_at(self.E)

    @cached_property
    def modes(self) -> Modes:
        return Modes.of(self.system.stiffness_matrix(), self.system.mass_matrix())

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.modes.frequencies_hz
