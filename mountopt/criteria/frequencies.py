"""Where the frequencies lie: per-DOF windows and the separation of adjacent modes."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from mountopt.criteria.assignment import assignment_matrix, start_assignment, symbolic_shares
from mountopt.errors import DesignError, did_you_mean
from mountopt.model.system import DOF_LABELS, DOF_NAMES
from mountopt.optimize.check import CheckedDesign
from mountopt.optimize.criterion import Criterion, Row, row
from mountopt.optimize.parameters import NLPParameter, ParameterValues

__all__ = ["DOMINANT_SHARE", "FREQ_RTOL", "FrequencyWindows", "MinSeparation"]

#: Frequency checks on the final design allow this relative slack (10x IPOPT's tolerance).
FREQ_RTOL = 1e-6
#: A window's mode keeps more than this share of its energy in the window's DOF, so that it
#: *is* that DOF's mode (the largest share of the mode), not merely the column that was at
#: the start.
DOMINANT_SHARE = 0.5
SHARE_ATOL = 1e-6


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


def dominated_mode(design: CheckedDesign, d: int) -> int | None:
    """The mode dominated by DOF ``d`` (its largest share, above one half), or None."""
    fr = design.modes.fractions
    k = int(np.argmax(fr[d]))
    if int(np.argmax(fr[:, k])) == d and fr[d, k] >= DOMINANT_SHARE - SHARE_ATOL:
        return k
    return None


class FrequencyWindows(Criterion):
    """The mode dominated by DOF ``d`` lies in ``[lo_d, hi_d]`` Hz, per given ``d``.

    Which lifted column is DOF ``d`` is assigned at the start design of each solve; the
    column must also keep more than half of its kinetic energy in ``d``
    (:data:`DOMINANT_SHARE`), so a relabelled eigenpair (another DOF's mode moved into the
    window) cannot satisfy it. The check finds the final design's mode dominated by ``d``
    from its own energy distribution.

    Examples
    --------
    >>> FrequencyWindows({"z": (7.0, 9.0)}).windows
    {'z': (7.0, 9.0)}
    """

    name = "frequency_windows"

    def __init__(self, windows: Mapping[str, Any]) -> None:
        if not isinstance(windows, Mapping) or not windows:
            raise DesignError("no frequency windows given (a mapping DOF -> (LO, HI))")
        self.windows = {d: _check_window(d, w) for d, w in windows.items()}

    def to_params(self) -> dict[str, Any]:
        return {"windows": {d: list(w) for d, w in self.windows.items()}}

    def build(self, ctx: Any) -> Iterable[Row]:
        import casadi as ca

        W = assignment_matrix(ctx)
        f = ctx.main.frequencies()
        shares = symbolic_shares(ctx, ctx.main)
        for dof, (lo, hi) in self.windows.items():
            d = DOF_LABELS.index(dof)
            yield ca.dot(W[:, d], f), lo, hi
            own = ca.dot(W[:, d], shares[d, :].T)
            yield own, DOMINANT_SHARE, math.inf

    def start_parameters(self, start: Any) -> dict[NLPParameter, Any]:
        return start_assignment(start)

    def rows(self, design: CheckedDesign, values: ParameterValues) -> list[dict[str, Any]]:
        f = design.frequencies_hz
        out = []
        for name, (lo, hi) in self.windows.items():
            limit = f"in {lo:g} .. {hi:g}"
            k = dominated_mode(design, DOF_LABELS.index(name))
            if k is None:
                out.append(
                    row(
                        "frequency window (Hz)",
                        f"{DOF_NAMES[name]}: no mode dominated by it",
                        math.nan,
                        limit,
                        False,
                    )
                )
                continue
            tol = FREQ_RTOL * hi
            out.append(
                row(
                    "frequency window (Hz)",
                    f"{DOF_NAMES[name]}: mode {k + 1}",
                    f[k],
                    limit,
                    lo - tol <= f[k] <= hi + tol,
                )
            )
        return out


class MinSeparation(Criterion):
    """Adjacent natural frequencies at least ``hz`` apart: ``(f_i - f_j)^2 >= hz^2``, all pairs."""

    name = "separation"

    def __init__(self, hz: float) -> None:
        if (
            isinstance(hz, bool)
            or not isinstance(hz, int | float)
            or not math.isfinite(hz)
            or hz <= 0
        ):
            raise DesignError(f"minimum separation must be a positive number of Hz, got {hz!r}")
        self.hz = float(hz)
        self.limit = NLPParameter("min_separation", self.hz)

    def to_params(self) -> dict[str, Any]:
        return {"hz": self.hz}

    def build(self, ctx: Any) -> Iterable[Row]:
        f = ctx.main.frequencies()
        sep = ctx.parameter(self.limit)
        for i in range(6):
            for j in range(i + 1, 6):
                yield (f[i] - f[j]) ** 2 - sep**2, 0.0, math.inf

    def rows(self, design: CheckedDesign, values: ParameterValues) -> list[dict[str, Any]]:
        sep = float(values[self.limit])
        gaps = np.diff(design.frequencies_hz)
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
