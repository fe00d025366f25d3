"""What defines a sweep, as plain JSON-able data.

A :class:`SweepSpec` holds the problem as problem-file *text* (canonical TOML) and every
option as numbers and strings. Workers rebuild the NLP from it (parsing the TOML with
``tomllib``), so nothing a user supplied is ever unpickled, and a metadata file with the
spec reproduces the sweep.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from mountopt.errors import DesignError, did_you_mean
from mountopt.model.system import MountSystem

__all__ = ["KINDS", "SWEEP_PARAMETER", "SweepSpec", "default_grid", "problem_hash"]

KINDS = ("weights", "epsilon", "clearance")
#: Name of each kind's swept quantity (a column of the sweep table).
SWEEP_PARAMETER = {"weights": "b_over_a", "epsilon": "epsilon", "clearance": "margin_hz"}
#: Weight b used as a tie-break in epsilon-constraint points (minimise F, then S).
EPSILON_TIE_BREAK = 1e-6


def problem_hash(text: str) -> str:
    """SHA-256 of a problem's canonical text."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def default_grid(
    kind: str, points: int, value_range: Sequence[float] | None, limit_max: float | None = None
) -> list[float]:
    """The default grid of a sweep kind.

    ``weights``: ``b/a`` log-spaced over ``value_range`` (default 1e-4 .. 1e2).
    ``epsilon``: limits linearly from 0 to ``value_range[1]`` (default ``limit_max``).
    ``clearance``: margins (Hz) linearly over ``value_range`` (default 0 .. 2 Hz).
    """
    if not isinstance(points, int) or points < 1:
        raise DesignError(f"points must be a positive integer, got {points!r}")
    if kind == "weights":
        lo, hi = value_range or (1e-4, 1e2)
        if lo <= 0 or hi <= 0:
            raise DesignError(f"weights range must be positive (log-spaced), got {lo:g} {hi:g}")
        grid = np.geomspace(lo, hi, points) if points > 1 else np.array([lo])
    elif kind == "epsilon":
        lo, hi = value_range or (0.0, limit_max if limit_max is not None else 10.0)
        grid = np.linspace(lo, hi, points)
    else:
        lo, hi = value_range or (0.0, 2.0)
        grid = np.linspace(lo, hi, points)
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi < lo:
        raise DesignError(f"sweep range must be finite with 0 <= LO <= HI, got {lo:g} {hi:g}")
    return [float(v) for v in grid]


@dataclass(frozen=True)
class SweepSpec:
    """Everything that determines a sweep's rows (timings aside)."""

    problem_text: str
    problem_name: str
    band: tuple[float, float]
    kind: str
    grid: tuple[float, ...]
    vary: tuple[str, ...]
    mounts: tuple[str, ...] | None = None
    scales: Mapping[str, float] = field(default_factory=dict)
    bounds: Mapping[str, float] = field(default_factory=dict)
    starts: int = 1
    seed: int = 0
    a: float = 1.0
    b: float = 0.01
    deadband: float = 0.0
    margin: float = 0.0
    objective: str = "sum_squares"
    epsilon_on: str = "S"
    continuation: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise DesignError(f"unknown sweep kind {self.kind!r}" + did_you_mean(self.kind, KINDS))
        object.__setattr__(self, "band", tuple(float(v) for v in self.band))
        object.__setattr__(self, "grid", tuple(float(v) for v in self.grid))
        object.__setattr__(self, "vary", tuple(self.vary))
        if self.mounts is not None:
            object.__setattr__(self, "mounts", tuple(self.mounts))
        object.__setattr__(self, "scales", dict(self.scales or {}))
        object.__setattr__(self, "bounds", dict(self.bounds or {}))
        from mountopt.optimize.design import GROUPS

        if self.epsilon_on not in ("S", *GROUPS):
            raise DesignError(
                f"epsilon limit on {self.epsilon_on!r}"
                + did_you_mean(self.epsilon_on, ("S", *GROUPS))
            )

    @property
    def variant(self) -> str:
        return "clear-band" if self.kind == "clearance" else "penalty"

    @property
    def parameter(self) -> str:
        return SWEEP_PARAMETER[self.kind]

    @property
    def problem_sha256(self) -> str:
        return problem_hash(self.problem_text)

    def system(self) -> MountSystem:
        from mountopt.io.problem_file import loads_problem

        return loads_problem(self.problem_text, f"<sweep problem {self.problem_name}>")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["band"] = list(self.band)
        d["grid"] = list(self.grid)
        d["vary"] = list(self.vary)
        d["mounts"] = None if self.mounts is None else list(self.mounts)
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SweepSpec:
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: v for k, v in d.items() if k in known})

    @classmethod
    def from_json(cls, text: str) -> SweepSpec:
        return cls.from_dict(json.loads(text))

    def build_key(self) -> str:
        """What the NLP build depends on (not the grid): workers cache one build per key."""
        d = self.to_dict()
        for k in ("grid", "starts", "seed", "a", "b", "margin", "continuation"):
            d.pop(k)
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()

    def differences(self, other: SweepSpec) -> list[str]:
        """Settings in which two specs differ (for a refused resume)."""
        a, b = self.to_dict(), other.to_dict()
        out = []
        for k in sorted(a):
            if a[k] != b[k]:
                shown = "problem" if k == "problem_text" else k
                out.append(
                    shown if k == "problem_text" else f"{shown}: {b[k]!r} (file) vs {a[k]!r}"
                )
        return out
