"""Static equilibrium on nonlinear mounts: Newton with the exact tangent and a line search.

Small-rotation kinematics as for the linear model: a mount's deflection along its axes is
``d = B x`` with ``B = R^T T`` (:func:`~mountopt.model.assembly.mount_deflections`); the
nonlinearity is in each axis's force law ``f(d)``, a
:class:`~mountopt.model.curves.ForceDeflection` or a linear rate ``k d``. Equilibrium under a
load ``F`` (force at the C.G. and moment) is

    r(x) = sum_mounts B^T f(B x) - F = 0,

with the exact tangent stiffness ``K_t(x) = sum B^T diag(f'(B x)) B`` (the linear model's
``K`` with every rate replaced by its tangent). ``r`` is the gradient of the potential
``Pi(x) = sum E(B x) - F . x`` (``E`` each axis's strain energy), which is convex wherever the
curves rise, so each Newton step is taken along ``-K_t^-1 r`` with a backtracking line search
that accepts a step decreasing ``Pi`` (Armijo) or, where ``Pi`` is flat to round-off near the
solution, the residual (full steps alone can cycle about the curves' kinks in ``f''``): the
iteration converges from the linear model's deflection as start.

A support under a mount (``support_stiffness``, in series) shares each axis's deflection with
the rubber: ``d = u + f(u) / s``; the rubber deflects by ``u`` (found per axis by a safeguarded
scalar Newton), carries ``f(u)``, and the axis's tangent is ``f'(u) s / (f'(u) + s)``, the
series formula of the linear rates with the curve's tangent in place of ``k``. The table ends
(bump stops) are judged on the rubber's own deflection ``u``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mountopt.errors import NoEquilibriumError
from mountopt.model.assembly import mount_transform, rotation_matrix
from mountopt.model.system import MOUNT_AXES, MountSystem

__all__ = ["EquilibriumSolution", "ForceLaws", "solve_equilibrium"]

#: Newton stops when the residual is below this fraction of the load (or of the largest mount
#: force, if larger): equilibria are found to about machine precision ...
RESIDUAL_RTOL = 1e-12
#: ... or, at the round-off floor (a Newton step below 1e-13 of the displacement, or no
#: decrease of the potential left to find), with a residual below this fraction.
FLOOR_RTOL = 1e-9
MAX_ITERATIONS = 100
ARMIJO = 1e-4


@dataclass(frozen=True, eq=False)
class EquilibriumSolution:
    """An equilibrium: the C.G. displacement and, per mount (rows) and axis (columns), the
    deflection of the attachment point along the mount's axis, the rubber's own deflection,
    the force and the tangent rate."""

    displacement: np.ndarray  # (6,)
    deflection: np.ndarray  # (n, 3): B x, the attachment point
    rubber: np.ndarray  # (n, 3): the rubber's own (= deflection on a rigid support)
    force: np.ndarray  # (n, 3)
    tangent: np.ndarray  # (n, 3): d force / d deflection, supports in series
    rubber_tangent: np.ndarray  # (n, 3): the rubber's own tangent, d f / d u
    iterations: int
    residual: float  # |r|_inf, N and N m


class ForceLaws:
    """The force law of every mount axis of a system, evaluated together.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> laws = ForceLaws(load_problem("v6_diesel"))
    >>> laws.B.shape
    (4, 3, 6)
    """

    def __init__(self, system: MountSystem) -> None:
        cg = np.asarray(system.body.cg, dtype=float)
        self.system = system
        self.B = np.array(
            [
                rotation_matrix(np.asarray(m.orientation)).T
                @ mount_transform(np.asarray(m.position) - cg)
                for m in system.mounts
            ]
        )
        self.rates = system.rates
        self.curves = [[(m.curve or {}).get(a) for a in MOUNT_AXES] for m in system.mounts]
        self.supports = np.array(
            [
                np.full(3, np.inf) if m.support_stiffness is None else m.support_stiffness
                for m in system.mounts
            ],
            dtype=float,
        )

    def _rubber(self, i: int, a: int, d: float) -> float:
        """The rubber's deflection ``u`` with ``u + f(u) / s = d`` (monotone in ``u``)."""
        curve, s = self.curves[i][a], self.supports[i, a]
        lo, hi = min(d, 0.0), max(d, 0.0)  # f(0) = 0 and f increasing: the root is between
        u = d * s / (curve.origin_rate + s)
        for _ in range(200):
            g = u + float(curve.force_at(u)) / s - d
            if g > 0:
                hi = u
            else:
                lo = u
            step = g / (1.0 + float(curve.tangent_at(u)) / s)
            new = u - step
            if not lo <= new <= hi:
                new = 0.5 * (lo + hi)
            if abs(new - u) <= 1e-14 * max(abs(d), 1e-300):
                return new
            u = new
        return u

    def evaluate(self, x: np.ndarray) -> dict[str, Any]:
        """Deflections, rubber deflections, forces, tangents and strain energy at ``x``."""
        d = self.B @ np.asarray(x, dtype=float)  # (n, 3)
        u = d.copy()
        k_rubber = self.rates.astype(float).copy()
        force = self.rates * d
        energy = 0.5 * self.rates * d * d
        series = np.isfinite(self.supports)
        for i, row in enumerate(self.curves):
            for a, curve in enumerate(row):
                if curve is None:
                    continue
                if series[i, a]:
                    u[i, a] = self._rubber(i, a, float(d[i, a]))
                force[i, a], k_rubber[i, a], energy[i, a] = curve.values_at(u[i, a])
        tangent = k_rubber.copy()
        if series.any():
            s = np.where(series, self.supports, 1.0)
            linear = np.array([[c is None for c in row] for row in self.curves])
            lin_series = series & linear
            # linear axes on a support: the series rate, the rubber's share of d
            k_eff = self.rates * s / (self.rates + s)
            force = np.where(lin_series, k_eff * d, force)
            u = np.where(lin_series, force / np.where(self.rates > 0, self.rates, 1.0), u)
            energy = np.where(lin_series, 0.5 * k_eff * d * d, energy)
            tangent = np.where(series, k_rubber * s / (k_rubber + s), k_rubber)
            curved = series & ~linear
            energy = np.where(curved, energy + force * force / (2 * s), energy)
        return {
            "deflection": d,
            "rubber": u,
            "force": force,
            "tangent": tangent,
            "rubber_tangent": k_rubber,
            "energy": float(energy.sum()),
        }

    def residual(self, state: dict[str, Any], load: np.ndarray) -> np.ndarray:
        """``sum B^T f - F`` (6)."""
        return np.einsum("mai,ma->i", self.B, state["force"]) - load

    def tangent_matrix(self, state: dict[str, Any]) -> np.ndarray:
        """``K_t = sum B^T diag(f') B`` (6x6)."""
        return np.einsum("mai,ma,maj->ij", self.B, state["tangent"], self.B)


def solve_equilibrium(
    system: MountSystem,
    load: Any,
    case: str = "load",
    *,
    start: np.ndarray | None = None,
    max_iterations: int = MAX_ITERATIONS,
) -> EquilibriumSolution:
    """The equilibrium of ``system`` under ``load`` (``[force; moment]``, N and N m).

    Newton with the exact tangent and an Armijo line search on the potential, from ``start``
    (default: the linear model's deflection, ``K^-1 F`` with the rates at the origin).
    Raises :class:`~mountopt.errors.NoEquilibriumError` naming the case and the mount whose
    curve cannot carry its share (past the end of its table with a flat end slope, or
    furthest past its table) when there is none.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> engine = load_problem("transverse_progressive")
    >>> sol = solve_equilibrium(engine, engine.static_loads()["drive_away"], "drive_away")
    >>> sol.iterations, bool(sol.residual < 1e-9)
    (4, True)
    """
    laws = ForceLaws(system)
    load = np.asarray(load, dtype=float)
    x = (
        np.linalg.solve(system.stiffness_matrix(), load)
        if start is None
        else np.asarray(start, dtype=float).copy()
    )
    state = laws.evaluate(x)
    r = laws.residual(state, load)
    scale = max(float(np.abs(load).max()), 1e-300)
    potential = state["energy"] - float(load @ x)
    for it in range(max_iterations + 1):
        force_scale = max(scale, float(np.abs(state["force"]).max()))
        if float(np.abs(r).max()) <= RESIDUAL_RTOL * force_scale:
            return _solution(x, state, it, float(np.abs(r).max()))
        if it == max_iterations:
            break
        kt = laws.tangent_matrix(state)
        try:
            dx = np.linalg.solve(kt, -r)
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(dx)):
            break
        res = float(np.abs(r).max())
        at_floor = np.abs(dx).max() <= 1e-13 * max(np.abs(x).max(), 1e-300)
        if at_floor and res <= FLOOR_RTOL * force_scale:
            return _solution(x, state, it, res)
        slope = float(r @ dx)  # directional derivative of the potential, < 0 for K_t > 0
        if slope >= 0:
            break
        alpha = 1.0
        for _ in range(60):
            trial = x + alpha * dx
            trial_state = laws.evaluate(trial)
            trial_potential = trial_state["energy"] - float(load @ trial)
            if trial_potential <= potential + ARMIJO * alpha * slope:
                break
            # near the solution the potential is flat to round-off: there (and only there,
            # or full steps could cycle about a kink of the curves) a step that reduces the
            # residual is progress (Newton's quadratic convergence)
            flat = abs(trial_potential - potential) <= 1e-12 * max(abs(potential), 1e-300)
            trial_res = float(np.abs(laws.residual(trial_state, load)).max())
            if flat and trial_res <= (1.0 - ARMIJO * alpha) * res:
                break
            alpha *= 0.5
        else:
            # no decrease even for tiny steps: at the round-off floor of the potential. A
            # full step is still Newton's; keep it if it reduces the residual.
            trial = x + dx
            trial_state = laws.evaluate(trial)
            if np.abs(laws.residual(trial_state, load)).max() >= res:
                if res <= FLOOR_RTOL * force_scale:
                    return _solution(x, state, it, res)
                break
        new_r = laws.residual(trial_state, load)
        new_res = float(np.abs(new_r).max())
        if new_res > 0.5 * res and min(new_res, res) <= FLOOR_RTOL * force_scale:
            # Newton converges quadratically: a step that does not halve the residual is at
            # the round-off floor
            if new_res < res:
                x, state, res = trial, trial_state, new_res
            return _solution(x, state, it + 1, res)
        x, state, r = trial, trial_state, new_r
        potential = state["energy"] - float(load @ x)
    raise NoEquilibriumError(_diagnose(system, laws, state, case, float(np.abs(r).max())))


def _solution(x: np.ndarray, state: dict[str, Any], iterations: int, residual: float):
    return EquilibriumSolution(
        displacement=x,
        deflection=state["deflection"],
        rubber=state["rubber"],
        force=state["force"],
        tangent=state["tangent"],
        rubber_tangent=state["rubber_tangent"],
        iterations=iterations,
        residual=residual,
    )


def _diagnose(
    system: MountSystem, laws: ForceLaws, state: dict[str, Any], case: str, residual: float
) -> str:
    """Which mount cannot carry its share: past its table's end where the curve levels off,
    else furthest past its table."""
    worst: tuple[float, str] | None = None
    for i, row in enumerate(laws.curves):
        for a, curve in enumerate(row):
            if curve is None:
                continue
            u = float(state["rubber"][i, a])
            side = int(curve.beyond(u))
            if side == 0:
                continue
            end = curve.deflection[-1] if side > 0 else curve.deflection[0]
            slope = curve.end_slopes[1] if side > 0 else curve.end_slopes[0]
            flat = slope <= 1e-9 * curve.origin_rate  # PCHIP's flat end, to round-off
            span = curve.deflection[-1] - curve.deflection[0]
            past = abs(u - end) / span + (math.inf if flat else 0.0)
            f_end = curve.force[-1] if side > 0 else curve.force[0]
            name = system.mounts[i].name
            text = (
                f"mount {name!r} {MOUNT_AXES[a]} runs past the end of its table "
                f"({1e3 * end:g} mm) "
                + (
                    f"where its force levels off at {f_end:,.0f} N"
                    if flat
                    else f"to {1e3 * u:,.1f} mm"
                )
            )
            if worst is None or past > worst[0]:
                worst = (past, text)
    head = f"{system.name}: load case {case!r}: no equilibrium"
    if worst is not None:
        return f"{head}: {worst[1]}: the load is more than the curves carry"
    return f"{head} found (residual {residual:.3g} N after {MAX_ITERATIONS} Newton steps)"
