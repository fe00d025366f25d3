"""Where the frequencies lie: per-DOF windows and the separation of adjacent modes."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from mountopt.criteria.assignment import assignment_matrix, start_assignment, symbolic_shares
from mountopt.errors import DesignError, did_you_mean
from mountopt.model.system import DOF_LABELS
from mountopt.optimize.check import CheckedDesign
from mountopt.optimize.criterion import (
    MODE_SEPARATION,
    Criterion,
    Row,
    mode_separation,
    row,
    separated_rows,
    separation_check,
)
from mountopt.optimize.flags import Flag
from mountopt.optimize.parameters import NLPParameter, ParameterValues

__all__ = [
    "DOMINANT_SHARE",
    "FREQ_RTOL",
    "FrequencyRange",
    "FrequencyWindows",
    "MinSeparation",
    "ModeOrder",
]

#: Frequency checks on the final design allow this relative slack (10x IPOPT's tolerance).
FREQ_RTOL = 1e-6
#: A window's mode keeps more than this share of its energy in the window's DOF, so that it
#: *is* that DOF's mode (the largest share of the mode), not merely the column that was at
#: the start.
DOMINANT_SHARE = 0.51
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
    from its own energy distribution. Which mode a DOF dominates is defined only for a mode
    apart from the others: it must be at least ``separation`` (relative, default
    :data:`~mountopt.optimize.criterion.MODE_SEPARATION`) from every other mode.

    Examples
    --------
    >>> FrequencyWindows({"z": (7.0, 9.0)}).windows
    {'z': (7.0, 9.0)}
    """

    name = "frequency_windows"
    cli = (
        Flag(
            "--window",
            "the mode dominated by DOF lies in LO..HI Hz, e.g. z=7:8.5 rx=14:20",
            type=str,
            metavar="DOF=LO:HI",
            nargs="+",
        ),
    )

    @classmethod
    def from_cli(cls, values: Any) -> list[Criterion]:
        items = values["window"]
        if not items:
            return []
        windows: dict[str, tuple[float, float]] = {}
        for item in items:
            dof, sep, rng = item.partition("=")
            lo, sep2, hi = rng.partition(":")
            if not sep or not sep2:
                raise DesignError(f"--window expects DOF=LO:HI (e.g. z=7:8.5), got {item!r}")
            dof = dof.strip()
            if dof in windows:
                raise DesignError(f"--window: {dof} is given twice")
            try:
                windows[dof] = (float(lo), float(hi))
            except ValueError:
                raise DesignError(
                    f"--window {dof}: LO and HI must be numbers, got {rng!r}"
                ) from None
        return [cls(windows)]

    def __init__(self, windows: Mapping[str, Any], separation: float = MODE_SEPARATION) -> None:
        if not isinstance(windows, Mapping) or not windows:
            raise DesignError("no frequency windows given (a mapping DOF -> (LO, HI))")
        self.windows = {d: _check_window(d, w) for d, w in windows.items()}
        self.separation = mode_separation(separation)

    def to_params(self) -> dict[str, Any]:
        return {
            "windows": {d: list(w) for d, w in self.windows.items()},
            "separation": self.separation,
        }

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
            yield from separated_rows(ctx.main.mu, W[:, d], self.separation)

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
                        f"{design.system.dof_names[name]}: no mode dominated by it",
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
                    f"{design.system.dof_names[name]}: mode {k + 1}",
                    f[k],
                    limit,
                    lo - tol <= f[k] <= hi + tol,
                )
            )
            out += separation_check(f, [k], self.separation, {k: name})
        return out


class MinSeparation(Criterion):
    """Adjacent natural frequencies at least ``hz`` apart: ``(f_i - f_j)^2 >= hz^2``, all pairs."""

    name = "separation"
    cli = (
        Flag("--min-separation", "adjacent natural frequencies at least HZ apart", metavar="HZ"),
    )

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

    def infeasible_within(self, box: Any, values: ParameterValues) -> np.ndarray | None:
        """A pair of adjacent modes closer than ``hz`` in every design: the gap of sorted
        modes ``k`` and ``k + 1`` is at most ``f_upper[k + 1] - f_lower[k]`` over the box (on
        a box that is one design, its own gaps: the check's tolerance). Without it a
        catalogue search would take every combination the other criteria pass through the
        NLP's full check, one after another."""
        if not box.knows_frequencies:
            return None
        sep = float(values[self.limit])
        widest = box.f_upper[:, 1:] - box.f_lower[:, :-1]
        return (widest < sep * (1 - FREQ_RTOL) - 1e-9).any(axis=1)

    def draw_check(self, values: ParameterValues) -> Any:
        """Per draw: every pair of adjacent frequencies ``hz`` apart."""
        sep = float(values[self.limit])
        return lambda draws: (
            np.diff(draws.frequencies_hz, axis=1) >= sep * (1 - FREQ_RTOL) - 1e-9
        ).all(axis=1)


def _pairs(order: Any) -> list[tuple[str, str]]:
    """``["z<ry", "rx<rz"]`` or pairs ``[("z", "ry")]`` -> pairs (lower, higher)."""
    out = []
    for item in order:
        if isinstance(item, str):
            lower, sep, higher = item.partition("<")
            if not sep:
                raise DesignError(f"mode order: expected DOF<DOF (e.g. z<ry), got {item!r}")
        else:
            lower, higher = item
        lower, higher = str(lower).strip(), str(higher).strip()
        for dof in (lower, higher):
            if dof not in DOF_LABELS:
                raise DesignError(
                    f"mode order: unknown DOF {dof!r}" + did_you_mean(dof, DOF_LABELS)
                )
        if lower == higher:
            raise DesignError(f"mode order: {lower} < {lower} is never true")
        out.append((lower, higher))
    if not out:
        raise DesignError("mode order: no pairs given")
    cycle = _cycle(out)
    if cycle:
        raise DesignError(
            "mode order: " + " ".join(f"{a}<{b}" for a, b in cycle) + f" contradict each "
            f"other ({cycle[0][0]} would lie below itself): no design meets them"
        )
    return out


def _cycle(pairs: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """A cycle of "below" pairs (``z<ry``, ``ry<z``), or [] if the order is consistent."""
    below: dict[str, list[str]] = {}
    for lower, higher in pairs:
        below.setdefault(lower, []).append(higher)

    def walk(node: str, path: list[str]) -> list[str]:
        for nxt in below.get(node, ()):
            if nxt in path:
                return [*path[path.index(nxt) :], nxt]
            found = walk(nxt, [*path, nxt])
            if found:
                return found
        return []

    for start in below:
        loop = walk(start, [start])
        if loop:
            return list(itertools.pairwise(loop))
    return []


class ModeOrder(Criterion):
    """The mode dominated by one DOF below the mode dominated by another (``z<ry``: bounce
    below pitch), each pair optionally ``gap_hz`` apart.

    As for windows, both columns keep more than half their energy in their DOF, so the order
    is between the modes that *are* those DOF, each at least ``separation`` (relative) from
    every other mode; the check finds them on the final design.

    Examples
    --------
    >>> ModeOrder(["z<ry"]).pairs
    [('z', 'ry')]
    """

    name = "mode_order"
    cli = (
        Flag(
            "--mode-order",
            "the mode dominated by one DOF below another's, e.g. z<ry (bounce below pitch)",
            type=str,
            metavar="DOF<DOF",
            nargs="+",
        ),
    )

    def __init__(
        self, pairs: Any, gap_hz: float = 0.0, separation: float = MODE_SEPARATION
    ) -> None:
        self.pairs = _pairs(pairs)
        if isinstance(gap_hz, bool) or not isinstance(gap_hz, int | float) or gap_hz < 0:
            raise DesignError(
                f"mode order: gap must be a non-negative number of Hz, got {gap_hz!r}"
            )
        self.gap_hz = float(gap_hz)
        self.separation = mode_separation(separation)

    def to_params(self) -> dict[str, Any]:
        return {
            "pairs": [list(p) for p in self.pairs],
            "gap_hz": self.gap_hz,
            "separation": self.separation,
        }

    def build(self, ctx: Any) -> Iterable[Row]:
        import casadi as ca

        W = assignment_matrix(ctx)
        f = ctx.main.frequencies()
        shares = symbolic_shares(ctx, ctx.main)
        dofs = sorted({d for p in self.pairs for d in p}, key=DOF_LABELS.index)
        for dof in dofs:
            d = DOF_LABELS.index(dof)
            yield ca.dot(W[:, d], shares[d, :].T), DOMINANT_SHARE, math.inf
            yield from separated_rows(ctx.main.mu, W[:, d], self.separation)
        for lower, higher in self.pairs:
            f_lo = ca.dot(W[:, DOF_LABELS.index(lower)], f)
            f_hi = ca.dot(W[:, DOF_LABELS.index(higher)], f)
            yield f_hi - f_lo, self.gap_hz, math.inf

    def start_parameters(self, start: Any) -> dict[NLPParameter, Any]:
        return start_assignment(start)

    def rows(self, design: CheckedDesign, values: ParameterValues) -> list[dict[str, Any]]:
        f = design.frequencies_hz
        out = []
        concerned: dict[int, str] = {}
        for lower, higher in self.pairs:
            k_lo = dominated_mode(design, DOF_LABELS.index(lower))
            k_hi = dominated_mode(design, DOF_LABELS.index(higher))
            names = design.system.dof_names
            item = f"{names[lower]} below {names[higher]}"
            if k_lo is None or k_hi is None:
                missing = lower if k_lo is None else higher
                out.append(
                    row(
                        "mode order (Hz)",
                        f"{item}: no mode dominated by {missing}",
                        math.nan,
                        "",
                        False,
                    )
                )
                continue
            gap = f[k_hi] - f[k_lo]
            ok = gap >= self.gap_hz - FREQ_RTOL * f[k_hi]
            out.append(
                row(
                    "mode order (Hz)",
                    f"{item}: modes {k_lo + 1} < {k_hi + 1}",
                    gap,
                    f">= {self.gap_hz:g}",
                    ok,
                )
            )
            concerned[k_lo], concerned[k_hi] = lower, higher
        return out + separation_check(f, concerned, self.separation, concerned)


class FrequencyRange(Criterion):
    """Every natural frequency within ``[lo, hi]`` Hz (e.g. all modes below 30 Hz)."""

    name = "frequency_range"
    cli = (
        Flag(
            "--frequency-range",
            "every natural frequency within LO..HI Hz (e.g. 0 30: all modes below 30 Hz)",
            metavar=("LO", "HI"),
            nargs=2,
        ),
    )

    @classmethod
    def from_cli(cls, values: Any) -> list[Criterion]:
        rng = values["frequency_range"]
        return [] if rng is None else [cls(*rng)]

    def __init__(self, lo: float, hi: float) -> None:
        try:
            lo, hi = float(lo), float(hi)
        except (TypeError, ValueError):
            raise DesignError(
                f"frequency range: LO and HI must be numbers, got {lo!r} {hi!r}"
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
            raise DesignError(f"frequency range: need 0 <= LO < HI, got {lo:g} {hi:g}")
        self.lo, self.hi = lo, hi

    def to_params(self) -> dict[str, Any]:
        return {"lo": self.lo, "hi": self.hi}

    def build(self, ctx: Any) -> Iterable[Row]:
        mu = ctx.main.mu
        mu_lo, mu_hi = ctx.mu_of(self.lo), ctx.mu_of(self.hi)
        for i in range(6):
            yield mu[i], float(mu_lo), float(mu_hi)

    def infeasible_within(self, box: Any, values: ParameterValues) -> np.ndarray | None:
        """The lowest mode above the range, or the highest below it, for every design."""
        if not box.knows_frequencies:
            return None
        tol = FREQ_RTOL * self.hi
        return (box.f_upper[:, 0] < self.lo - tol) | (box.f_lower[:, -1] > self.hi + tol)

    def rows(self, design: CheckedDesign, values: ParameterValues) -> list[dict[str, Any]]:
        f = design.frequencies_hz
        tol = FREQ_RTOL * self.hi
        limit = f"in {self.lo:g} .. {self.hi:g}"
        return [
            row("frequency range (Hz)", "lowest mode", f[0], limit, f[0] >= self.lo - tol),
            row("frequency range (Hz)", "highest mode", f[-1], limit, f[-1] <= self.hi + tol),
        ]

    def draw_check(self, values: ParameterValues) -> Any:
        """Per draw: the lowest and highest frequencies within the range."""
        tol = FREQ_RTOL * self.hi

        def check(draws: Any) -> Any:
            f = draws.frequencies_hz
            return (f[:, 0] >= self.lo - tol) & (f[:, -1] <= self.hi + tol)

        return check
