"""Modal design criteria: energy decoupling, per-mode frequency windows, mode separation."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from mountopt.criteria.base import Criterion, row
from mountopt.criteria.modes import (
    assignment_parameters,
    assignment_symbols,
    final_assignment,
    symbolic_shares,
)
from mountopt.errors import DesignError, did_you_mean
from mountopt.model.system import DOF_LABELS, DOF_NAMES, MountSystem

__all__ = ["FrequencyWindows", "MinEnergyShare", "MinSeparation"]

#: Checks on the final design allow this much (fractions of energy, Hz relative): ten
#: times IPOPT's feasibility tolerance, far below engineering resolution.
SHARE_ATOL = 1e-6
FREQ_RTOL = 1e-6


class MinEnergyShare(Criterion):
    """Every mode keeps at least ``percent`` of its kinetic energy in its own DOF.

    The DOF of each mode is assigned one-to-one from the start design of each solve (see
    :mod:`mountopt.criteria.modes`); the constraint is smooth in the lifted eigenvectors:
    ``(L^-T v)_d (L v)_d >= percent / 100``.

    Examples
    --------
    >>> MinEnergyShare(80).fraction
    0.8
    """

    name = "energy_share"

    def __init__(self, percent: float) -> None:
        if (
            not isinstance(percent, int | float)
            or not math.isfinite(percent)
            or not 0 < percent < 100
        ):
            raise DesignError(
                f"minimum energy share must be a percentage between 0 and 100, got {percent!r}"
            )
        self.percent = float(percent)
        self.fraction = self.percent / 100.0

    def build(self, ctx: Any) -> Iterable[tuple[Any, float, float]]:
        import casadi as ca

        W = assignment_symbols(ctx)
        shares = symbolic_shares(ctx, ctx.blocks[0])
        limit = ctx.parameter("min_energy_share", self.fraction)
        for k in range(6):
            own = ca.dot(W[k, :].T, shares[:, k])
            yield own - limit, 0.0, math.inf

    def start_parameters(
        self, nlp: Any, E0: np.ndarray, V0: np.ndarray, mu0: np.ndarray
    ) -> dict[str, float]:
        return assignment_parameters(nlp, V0)

    def _shares(self, system: MountSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        f, shares, dof = final_assignment(system)
        own = shares[dof, np.arange(6)]
        return f, dof, own

    def rows(
        self, system: MountSystem, E: np.ndarray, values: Mapping[str, float]
    ) -> list[dict[str, Any]]:
        limit = float(values.get("min_energy_share", self.fraction))
        f, dof, own = self._shares(system)
        return [
            row(
                "energy share (%)",
                f"mode {k + 1}: {DOF_NAMES[DOF_LABELS[dof[k]]]}, {f[k]:.3f} Hz",
                100 * own[k],
                f">= {100 * limit:g}",
                own[k] >= limit - SHARE_ATOL,
            )
            for k in range(6)
        ]


def _check_window(dof: str, window: Any) -> tuple[float, float]:
    if dof not in DOF_LABELS:
        raise DesignError(
            f"unknown DOF {dof!r} for a frequency window" + did_you_mean(dof, DOF_LABELS)
        )
    try:
        lo, hi = (float(v) for v in window)
    except (TypeError, ValueError):
        raise DesignError(f"window for {dof}: expected (LO, HI) in Hz, got {window!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or lo >= hi:
        raise DesignError(f"window for {dof}: need 0 <= LO < HI, got {lo:g} {hi:g}")
    return lo, hi


class FrequencyWindows(Criterion):
    """The mode whose dominant DOF is ``d`` lies in ``[lo_d, hi_d]`` Hz, per given ``d``.

    Which lifted mode is DOF ``d`` is decided at the start design of each solve; the check
    of the final design re-assigns its modes from its own energy distribution.

    Examples
    --------
    >>> FrequencyWindows({"z": (7.0, 9.0)}).windows
    {'z': (7.0, 9.0)}
    """

    name = "frequency_windows"

    def __init__(self, windows: Mapping[str, Any]) -> None:
        if not windows:
            raise DesignError("no frequency windows given")
        self.windows = {d: _check_window(d, w) for d, w in windows.items()}

    def build(self, ctx: Any) -> Iterable[tuple[Any, float, float]]:
        import casadi as ca

        W = assignment_symbols(ctx)
        f = ctx.blocks[0].frequencies()
        for dof, (lo, hi) in self.windows.items():
            d = DOF_LABELS.index(dof)
            yield ca.dot(W[:, d], f), lo, hi

    def start_parameters(
        self, nlp: Any, E0: np.ndarray, V0: np.ndarray, mu0: np.ndarray
    ) -> dict[str, float]:
        return assignment_parameters(nlp, V0)

    def rows(
        self, system: MountSystem, E: np.ndarray, values: Mapping[str, float]
    ) -> list[dict[str, Any]]:
        f, _, dof = final_assignment(system)
        out = []
        for name, (lo, hi) in self.windows.items():
            k = int(np.flatnonzero(dof == DOF_LABELS.index(name))[0])
            tol = FREQ_RTOL * hi
            out.append(
                row(
                    "frequency window (Hz)",
                    f"{DOF_NAMES[name]}: mode {k + 1}",
                    f[k],
                    f"in {lo:g} .. {hi:g}",
                    lo - tol <= f[k] <= hi + tol,
                )
            )
        return out


class MinSeparation(Criterion):
    """Adjacent natural frequencies at least ``hz`` apart: ``(f_i - f_j)^2 >= hz^2``, all pairs."""

    name = "separation"

    def __init__(self, hz: float) -> None:
        if not isinstance(hz, int | float) or not math.isfinite(hz) or hz <= 0:
            raise DesignError(f"minimum separation must be a positive number of Hz, got {hz!r}")
        self.hz = float(hz)

    def build(self, ctx: Any) -> Iterable[tuple[Any, float, float]]:
        f = ctx.blocks[0].frequencies()
        sep = ctx.parameter("min_separation", self.hz)
        for i in range(6):
            for j in range(i + 1, 6):
                yield (f[i] - f[j]) ** 2 - sep**2, 0.0, math.inf

    def rows(
        self, system: MountSystem, E: np.ndarray, values: Mapping[str, float]
    ) -> list[dict[str, Any]]:
        from mountopt.analysis.modal import natural_frequencies

        sep = float(values.get("min_separation", self.hz))
        gaps = np.diff(natural_frequencies(system))
        return [
            row(
                "separation (Hz)",
                f"modes {k + 1}-{k + 2}",
                g,
                f">= {sep:g}",
                g >= sep * (1 - FREQ_RTOL) - 1e-9,
            )
            for k, g in enumerate(gaps)
        ]
