"""``optimize``: multistart IPOPT on the redesign NLP, each answer checked with eigh."""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from mountopt.analysis.modal import natural_frequencies
from mountopt.errors import DesignError, InaccurateSolutionWarning, SolverError
from mountopt.model.system import MountSystem
from mountopt.optimize import status as st
from mountopt.optimize.design import GROUPS, DesignSpace
from mountopt.optimize.nlp import NLPConstraint, RawSolve, RedesignNLP
from mountopt.optimize.penalties import band_penalty, count_in_band, size_penalty
from mountopt.optimize.result import OptimizationResult

__all__ = [
    "DEFAULT_DEADBAND",
    "DEFAULT_WEIGHTS",
    "FREQUENCY_CHECK_RTOL",
    "Redesign",
    "check_band",
    "optimize",
    "start_points",
]

#: The paper's weights a (band penalty) and b (size of change); b = 0.01 trades one unit
#: of F (half a frequency at the band centre) for 100 units of sum E^2.
DEFAULT_WEIGHTS = (1.0, 0.01)
DEFAULT_DEADBAND = 0.0
#: The NLP's frequencies must agree with eigh of the final design to this relative
#: tolerance (1e-4 Hz at 10 Hz): far above IPOPT's feasibility tolerance (~1e-8 relative),
#: far below any difference an engineer would see.
FREQUENCY_CHECK_RTOL = 1e-5
#: Random starts are drawn uniformly within +-this many units of normalised change (and
#: within the bounds).
START_SPREAD = 2.0


def check_band(band: Sequence[float]) -> tuple[float, float]:
    """Validate an undesirable band ``(lo, hi)`` in Hz."""
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise DesignError(f"band must be two numbers LO HI (Hz), got {band!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise DesignError(f"band edges must be finite, got {lo} {hi}")
    if lo < 0:
        raise DesignError(f"band LO must not be negative, got {lo}")
    if lo >= hi:
        raise DesignError(f"band LO must be below HI, got LO={lo:g} >= HI={hi:g}")
    return lo, hi


def _check_nonneg(name: str, value: Any, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DesignError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        need = "positive" if positive else "non-negative"
        raise DesignError(f"{name} must be a {need} finite number, got {v}")
    return v


def start_points(
    space: DesignSpace, starts: int, seed: int | None, spread: float = START_SPREAD
) -> np.ndarray:
    """``starts`` normalised start designs: the original first, then seeded random ones."""
    if not isinstance(starts, int | np.integer) or starts < 1:
        raise DesignError(f"starts must be a positive integer, got {starts!r}")
    rng = np.random.default_rng(seed)
    lo = np.maximum(space.lower, -spread)
    hi = np.minimum(space.upper, spread)
    out = np.zeros((starts, space.size))
    if starts > 1:
        out[1:] = rng.uniform(lo, hi, size=(starts - 1, space.size))
    return out


@dataclass(frozen=True)
class _Checked:
    raw: RawSolve
    status: str
    frequencies_hz: np.ndarray
    error_hz: float
    F: float
    S: float
    P: float
    objective: float
    violations: tuple[str, ...]


class Redesign:
    """A redesign problem built once (NLP, solver), solved for many data sets.

    Build costs ~0.1 s; each solve takes milliseconds. :func:`optimize` is the one-call
    wrapper; sweeps keep one ``Redesign`` per worker.

    Parameters
    ----------
    system : MountSystem
        The start design.
    variant : {"penalty", "clear-band"}
    vary, mounts, scales, bounds
        The design space, see :class:`~mountopt.optimize.design.DesignSpace`.
    objective : {"sum_squares", "size_penalty"}
        clear-band's measure of change (``sum E^2`` or the dead-banded ``S``).
    deadband : bool
        Build the dead band of ``S`` into the NLP (needed for a non-zero dead band).
    constraints : sequence of NLPConstraint
        Extra design criteria (see :mod:`mountopt.criteria`).
    """

    def __init__(
        self,
        system: MountSystem,
        variant: str = "penalty",
        *,
        vary: Sequence[str] = GROUPS,
        mounts: Sequence[str] | None = None,
        scales: Mapping[str, float] | None = None,
        bounds: Mapping[str, float] | None = None,
        objective: str = "sum_squares",
        deadband: bool = False,
        constraints: Sequence[NLPConstraint] = (),
        hessian: str = "exact",
        ipopt_options: Mapping[str, Any] | None = None,
        verbose: bool = False,
    ) -> None:
        self.system = system
        self.space = DesignSpace(
            system, vary=tuple(vary), mounts=mounts, scales=scales, bounds=bounds
        )
        self.variant = variant
        self.objective = objective
        self.constraints = tuple(constraints)
        self.nlp = RedesignNLP(
            self.space,
            variant,
            objective=objective,
            deadband=deadband,
            constraints=self.constraints,
            hessian=hessian,
            ipopt_options=ipopt_options,
            verbose=verbose,
        )
        self.initial_frequencies_hz = natural_frequencies(system)
        self._fallback: Redesign | None = None
        self._fallback_args = dict(
            vary=vary,
            mounts=mounts,
            scales=scales,
            bounds=bounds,
            deadband=deadband,
            constraints=[c for c in self.constraints if not getattr(c, "requires_band", False)],
            hessian=hessian,
            ipopt_options=ipopt_options,
        )

    # ------------------------------------------------------------------------------------
    def _check(
        self,
        raw: RawSolve,
        band: tuple[float, float],
        margin: float,
        a: float,
        b: float,
        deadband: float,
        values: Mapping[str, float],
    ) -> _Checked:
        system = self.space.system_at(raw.E)
        f = natural_frequencies(system)
        err = float(np.max(np.abs(np.sort(raw.nlp_frequencies_hz) - f)))
        F = float(band_penalty(f, *band))
        S = float(size_penalty(raw.E, deadband))
        P = a * F + b * S
        violations: list[str] = []
        if err > FREQUENCY_CHECK_RTOL * float(f.max()):
            violations.append(f"NLP frequencies differ from eigh by {err:.3g} Hz")
        if self.variant == "clear-band":
            lo, hi = band[0] - margin, band[1] + margin
            inside = f[(f > lo) & (f < hi)]
            if inside.size:
                violations.append(
                    "frequencies inside the band: " + ", ".join(f"{v:.4f}" for v in inside) + " Hz"
                )
        for con in self.constraints:
            check = getattr(con, "check", None)
            if check is not None:
                msg = check(system, raw.E, values)
                if msg:
                    violations.append(msg)
        if self.variant == "clear-band":
            objective = float(np.sum(raw.E**2)) if self.objective == "sum_squares" else S
        else:
            objective = P
        status = raw.status
        if status in st.SUCCESS_STATUSES and violations:
            status = st.CHECK_FAILED
        return _Checked(raw, status, f, err, F, S, P, objective, tuple(violations))

    def solve(
        self,
        band: Sequence[float],
        *,
        weights: Sequence[float] = DEFAULT_WEIGHTS,
        deadband: float = DEFAULT_DEADBAND,
        margin: float = 0.0,
        starts: int = 1,
        seed: int | None = 0,
        start_designs: np.ndarray | None = None,
        bounds: Mapping[str, float] | None = None,
        parameters: Mapping[str, float] | None = None,
        raise_on_failure: bool = True,
        find_best_penalty: bool = True,
    ) -> OptimizationResult:
        """Solve from ``starts`` starts and return the best checked design.

        Parameters
        ----------
        band : (lo, hi)
            Undesirable band, Hz.
        weights : (a, b)
            Weights of the band penalty ``F`` and the size-of-change penalty ``S``
            (``penalty`` variant).
        deadband : float
            Dead band ``A`` of ``S`` (normalised units); needs ``deadband=True`` at build
            unless zero.
        margin : float
            clear-band: keep frequencies this far (Hz) outside the band on both sides.
        starts, seed
            Multistart: the original design first, then ``starts - 1`` seeded random starts.
        start_designs : array, optional
            Explicit normalised start designs, shape ``(k, size)`` (overrides ``starts``).
        bounds : mapping, optional
            Per-group ``|change|`` limits for this solve (m, fraction, deg), overriding the
            build's.
        parameters : mapping, optional
            Values of extra constraints' NLP parameters.
        raise_on_failure : bool
            Raise :class:`~mountopt.errors.SolverError` (with ``.result``) if the best
            start's status is ``failed`` or ``check_failed``.
        find_best_penalty : bool
            clear-band, when no start clears the band: also minimise the band penalty within
            the bounds, so the result reports the best ``F`` reachable.
        """
        t_total = time.perf_counter()
        band = check_band(band)
        try:
            a, b = (float(w) for w in weights)
        except (TypeError, ValueError):
            raise DesignError(f"weights must be two numbers A B, got {weights!r}") from None
        a = _check_nonneg("weight a", a)
        b = _check_nonneg("weight b", b)
        if self.variant == "penalty" and a == 0 and b == 0:
            raise DesignError("weights a and b are both zero: nothing to minimise")
        deadband = _check_nonneg("deadband", deadband)
        if deadband > 0 and not self.nlp.deadband:
            raise DesignError("a non-zero dead band needs the problem built with deadband=True")
        margin = _check_nonneg("margin", margin)

        space = self.space
        solve_space = space if bounds is None else space.with_bounds(bounds)
        lower, upper = solve_space.lower, solve_space.upper
        if start_designs is None:
            seeds = start_points(solve_space, starts, seed)
        else:
            seeds = np.atleast_2d(np.asarray(start_designs, dtype=float))
            if seeds.shape[1] != space.size:
                raise DesignError(f"start designs need {space.size} columns, got {seeds.shape[1]}")

        values = {
            "f_lo": band[0],
            "f_hi": band[1],
            "a": a,
            "b": b,
            "deadband": deadband,
            "margin": margin,
        }
        values.update(parameters or {})
        checked: list[_Checked] = []
        for E0 in seeds:
            raw = self.nlp.solve(E0, values, lower, upper)
            checked.append(
                self._check(raw, band, margin, a, b, deadband, {**values, **raw.start_parameters})
            )

        ok = [i for i, c in enumerate(checked) if c.status in st.SUCCESS_STATUSES]
        if ok:
            best = min(ok, key=lambda i: (checked[i].objective, i))
            status = checked[best].status
        else:
            # no verified answer: report the start that came closest to feasible
            best = min(
                range(len(checked)),
                key=lambda i: (checked[i].raw.max_constraint_violation, checked[i].objective),
            )
            status = checked[best].status
            if any(c.status == st.INFEASIBLE for c in checked):
                status = st.INFEASIBLE
        chosen = checked[best]
        E = chosen.raw.E
        frequencies = chosen.frequencies_hz
        F, S, P = chosen.F, chosen.S, chosen.P
        message = self._message(status, chosen, band, margin, len(checked), len(ok))

        if (
            not ok
            and status == st.INFEASIBLE
            and find_best_penalty
            and self.variant == "clear-band"
        ):
            fallback = self._best_penalty(band, seeds, lower, upper, deadband, parameters)
            if fallback is not None:
                E, frequencies = fallback.raw.E, fallback.frequencies_hz
                F, S = fallback.F, fallback.S
                P = F
                message += (
                    f"; the lowest band penalty within the bounds is F = {F:.4g} with "
                    f"{int(count_in_band(frequencies, *band))} frequencies in the band "
                    "(design reported)"
                )

        table = pd.DataFrame(
            [
                {
                    "start": i,
                    "status": c.status,
                    "success": c.status in st.SUCCESS_STATUSES,
                    "objective": c.objective,
                    "F": c.F,
                    "S": c.S,
                    "P": c.P,
                    "n_in_band": int(count_in_band(c.frequencies_hz, *band)),
                    "iterations": c.raw.iterations,
                    "evaluations": c.raw.evaluations,
                    "solve_time_s": c.raw.solve_time_s,
                    "frequency_check_error_hz": c.error_hz,
                    "return_status": c.raw.return_status,
                    "problems": "; ".join(c.violations),
                    **{f"f{k + 1}_hz": v for k, v in enumerate(c.frequencies_hz)},
                }
                for i, c in enumerate(checked)
            ]
        )
        final = space.system_at(E, name=f"{self.system.name}_redesign")
        result = OptimizationResult(
            variant=self.variant,
            status=status,
            success=status in st.SUCCESS_STATUSES,
            message=message,
            band=band,
            margin=margin,
            weights=(a, b),
            deadband=deadband,
            objective=self.objective if self.variant == "clear-band" else "a*F+b*S",
            space=space,
            initial=self.system,
            final=final,
            E=E,
            initial_frequencies_hz=self.initial_frequencies_hz,
            frequencies_hz=frequencies,
            nlp_frequencies_hz=chosen.raw.nlp_frequencies_hz,
            frequency_check_error_hz=chosen.error_hz,
            F=F,
            S=S,
            P=P,
            initial_F=float(band_penalty(self.initial_frequencies_hz, *band)),
            iterations=chosen.raw.iterations,
            solve_time_s=chosen.raw.solve_time_s,
            total_time_s=time.perf_counter() - t_total,
            return_status=chosen.raw.return_status,
            best_start=best,
            starts=table,
            constraints=self._constraint_report(final, E, values),
        )
        if result.status == st.OPTIMAL_INACCURATE:
            warnings.warn(
                f"IPOPT stopped at its acceptable level, not its optimal tolerance: {message}",
                InaccurateSolutionWarning,
                stacklevel=2,
            )
        if raise_on_failure and result.status in (st.FAILED, st.CHECK_FAILED):
            raise SolverError(f"redesign failed ({result.status}): {message}", result)
        return result

    def _constraint_report(
        self, system: MountSystem, E: np.ndarray, values: Mapping[str, float]
    ) -> pd.DataFrame:
        rows = []
        for con in self.constraints:
            report = getattr(con, "report", None)
            if report is not None:
                rows.extend(report(system, E, values))
        return pd.DataFrame(rows)

    def _message(self, status: str, c: _Checked, band, margin, n_starts: int, n_ok: int) -> str:
        lo, hi = band
        n_in = int(count_in_band(c.frequencies_hz, lo, hi))
        starts = f"{n_ok} of {n_starts} starts converged"
        if status in st.SUCCESS_STATUSES:
            if self.variant == "clear-band":
                edge = f" (margin {margin:g} Hz)" if margin else ""
                return f"all frequencies outside {lo:g}-{hi:g} Hz{edge}; {starts}"
            return f"{n_in} frequencies in {lo:g}-{hi:g} Hz, F = {c.F:.4g}; {starts}"
        if status == st.INFEASIBLE:
            return (
                "infeasible: no start found a design that meets every constraint "
                f"within the bounds ({starts})"
            )
        if status == st.CHECK_FAILED:
            return "the final design failed the independent check: " + "; ".join(c.violations)
        return f"IPOPT stopped with {c.raw.return_status} ({starts})"

    def _best_penalty(self, band, seeds, lower, upper, deadband, parameters) -> _Checked | None:
        if self._fallback is None:
            self._fallback = Redesign(self.system, "penalty", **self._fallback_args)
        fb = self._fallback
        values = {"f_lo": band[0], "f_hi": band[1], "a": 1.0, "b": 1e-6, "deadband": deadband}
        values.update(parameters or {})
        best: _Checked | None = None
        for E0 in seeds:
            raw = fb.nlp.solve(E0, values, lower, upper)
            c = fb._check(raw, band, 0.0, 1.0, 0.0, deadband, values)
            if c.status in st.SUCCESS_STATUSES and (best is None or c.F < best.F):
                best = c
        return best


def optimize(
    system: MountSystem,
    band: Sequence[float],
    *,
    variant: str = "penalty",
    vary: Sequence[str] = GROUPS,
    mounts: Sequence[str] | None = None,
    weights: Sequence[float] = DEFAULT_WEIGHTS,
    deadband: float = DEFAULT_DEADBAND,
    scales: Mapping[str, float] | None = None,
    bounds: Mapping[str, float] | None = None,
    margin: float = 0.0,
    objective: str = "sum_squares",
    starts: int = 1,
    seed: int | None = 0,
    constraints: Sequence[NLPConstraint] = (),
    parameters: Mapping[str, float] | None = None,
    hessian: str = "exact",
    ipopt_options: Mapping[str, Any] | None = None,
    raise_on_failure: bool = True,
    verbose: bool = False,
) -> OptimizationResult:
    """Redesign the mounts so that natural frequencies leave an undesirable band.

    Parameters
    ----------
    system : MountSystem
        The start design.
    band : (lo, hi)
        Undesirable band in Hz (e.g. engine idle, ``(9, 13.5)``).
    variant : {"penalty", "clear-band"}
        ``penalty`` minimises the paper's ``P = a F + b S``; ``clear-band`` finds the
        smallest change (``sum E^2``, or ``S`` with ``objective="size_penalty"``) with every
        frequency outside ``[lo - margin, hi + margin]``.
    vary : sequence of {"position", "stiffness", "orientation"}
        Groups that may change (default all).
    mounts : sequence of str, optional
        Mounts that may change (default all).
    weights : (a, b)
        Penalty weights, default :data:`DEFAULT_WEIGHTS`.
    deadband : float
        Dead band ``A`` of the size-of-change penalty (normalised units), default 0.
    scales : mapping, optional
        Per-group scale of the normalised change (defaults 0.01 m, 0.10, 10 deg).
    bounds : mapping, optional
        Per-group hard limits on ``|change|`` (m, fraction, deg).
    margin : float
        clear-band: Hz to keep clear on both sides of the band.
    starts, seed
        Multistart (original design first, then seeded random starts).
    constraints, parameters
        Extra design criteria (:mod:`mountopt.criteria`) and their parameter values.

    Returns
    -------
    OptimizationResult
        Checked with scipy ``eigh`` on the final design. Warns
        (:class:`~mountopt.errors.InaccurateSolutionWarning`) on an inaccurate solve; raises
        :class:`~mountopt.errors.SolverError` on a failed one unless ``raise_on_failure`` is
        false. An infeasible clear-band returns ``status="infeasible"``, ``success=False``.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> r = optimize(load_problem("v6_diesel"), (9.0, 13.5), variant="clear-band",
    ...              vary=["orientation"])
    >>> r.success, r.n_in_band
    (True, 0)
    """
    redesign = Redesign(
        system,
        variant,
        vary=vary,
        mounts=mounts,
        scales=scales,
        bounds=bounds,
        objective=objective,
        deadband=_check_nonneg("deadband", deadband) > 0 or objective == "size_penalty",
        constraints=constraints,
        hessian=hessian,
        ipopt_options=ipopt_options,
        verbose=verbose,
    )
    return redesign.solve(
        band,
        weights=weights,
        deadband=deadband,
        margin=margin,
        starts=starts,
        seed=seed,
        parameters=parameters,
        raise_on_failure=raise_on_failure,
    )
