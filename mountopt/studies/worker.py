"""One sweep point, run in a worker process (or in-process for a serial sweep).

The worker receives the spec as JSON text and a point index, rebuilds the redesign problem
from the spec (cached per process, one build per spec) and returns a plain dict: the row.
A failure of any kind becomes a row with ``status = "failed"`` and the error message.
"""

from __future__ import annotations

import time
import traceback
import warnings
from typing import Any

import numpy as np

from mountopt.studies.spec import EPSILON_TIE_BREAK, SweepSpec

__all__ = ["run_point", "solve_point"]

_CACHE: dict[str, Any] = {}


#: epsilon points whose band penalty falls below this (frequencies within ~1 mHz of the
#: band edges) get a second, clear-band solve under the same limit, which puts them
#: exactly outside (F = 0): the lexicographic step of the epsilon-constraint method.
CLEAR_STEP_F = 1e-6


def _redesign(spec: SweepSpec, variant: str | None = None):
    variant = variant or spec.variant
    key = spec.build_key() + variant
    if key not in _CACHE:
        from mountopt.optimize.constraints import SizeLimit
        from mountopt.optimize.solve import Redesign

        constraints = [SizeLimit()] if spec.kind == "epsilon" and spec.epsilon_on == "S" else []
        if not any(k.startswith(spec.build_key()) for k in _CACHE):
            _CACHE.clear()  # one spec at a time per worker is the common case
        _CACHE[key] = Redesign(
            spec.system(),
            variant,
            vary=spec.vary,
            mounts=spec.mounts,
            scales=spec.scales or None,
            bounds=spec.bounds or None,
            objective=spec.objective,
            deadband=spec.deadband > 0 or spec.objective == "size_penalty",
            constraints=constraints,
        )
    return _CACHE[key]


def point_settings(spec: SweepSpec, index: int) -> dict[str, Any]:
    """Weights, margin, limits and bounds of one point."""
    value = spec.grid[index]
    a, b, margin = spec.a, spec.b, spec.margin
    bounds = dict(spec.bounds) if spec.bounds else None
    params: dict[str, float] = {}
    if spec.kind == "weights":
        b = value * a
    elif spec.kind == "epsilon":
        a, b = 1.0, EPSILON_TIE_BREAK
        if spec.epsilon_on == "S":
            params["size_limit"] = value
        else:
            bounds = dict(bounds or {})
            bounds[spec.epsilon_on] = max(value, 1e-12)
    else:
        margin = value
    return {
        "a": a,
        "b": b,
        "margin": margin,
        "bounds": bounds,
        "parameters": params,
        "value": value,
    }


def solve_point(
    spec: SweepSpec, index: int, start: np.ndarray | None = None
) -> tuple[dict[str, Any], np.ndarray | None]:
    """Solve point ``index``; returns the row and the final normalised design (or None)."""
    from mountopt.studies.table import result_row

    settings = point_settings(spec, index)
    t0 = time.perf_counter()
    try:
        redesign = _redesign(spec)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the status column says it
            result = redesign.solve(
                spec.band,
                weights=(settings["a"], settings["b"]),
                deadband=spec.deadband,
                margin=settings["margin"],
                starts=spec.starts,
                seed=spec.seed,
                start_designs=None if start is None else _continued(redesign, spec, start),
                bounds=settings["bounds"],
                parameters=settings["parameters"],
                raise_on_failure=False,
                find_best_penalty=False,
            )
            if spec.kind == "epsilon" and result.success and result.F <= CLEAR_STEP_F:
                cleared = _redesign(spec, "clear-band").solve(
                    spec.band,
                    deadband=spec.deadband,
                    starts=spec.starts,
                    seed=spec.seed,
                    start_designs=np.vstack([result.E, np.zeros_like(result.E)]),
                    bounds=settings["bounds"],
                    parameters=settings["parameters"],
                    raise_on_failure=False,
                    find_best_penalty=False,
                )
                if cleared.success:
                    result = cleared
        return result_row(spec, index, settings, result), np.array(result.E)
    except Exception as exc:  # a failed point is a row, never a crashed sweep
        row = {
            "point": index,
            "kind": spec.kind,
            spec.parameter: settings["value"],
            "status": "failed",
            "success": False,
            "solve_time_s": time.perf_counter() - t0,
            "message": f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500],
        }
        if not isinstance(exc, ValueError | RuntimeError):
            row["message"] += " | " + traceback.format_exc(limit=2).replace("\n", " ")[:300]
        return row, None


def _continued(redesign: Any, spec: SweepSpec, previous: np.ndarray) -> np.ndarray:
    """Continuation: the previous point's design first, then the seeded random starts."""
    from mountopt.optimize.solve import start_points

    others = start_points(redesign.space, spec.starts, spec.seed)[1:]
    return np.vstack([previous, others])


def run_point(spec_json: str, index: int) -> dict[str, Any]:
    """Entry point for executors: the spec as JSON text, the point index; returns the row."""
    spec = SweepSpec.from_json(spec_json)
    row, _ = solve_point(spec, index)
    return row
