"""What defines a sweep, as plain JSON-able data.

A :class:`SweepSpec` holds the base :class:`~mountopt.optimize.problem.RedesignProblem`
(which carries the problem-file *text* and every option, criteria included, as JSON), the
kind, the grid and the multistart settings. Workers rebuild the NLP from it (parsing the TOML
with ``tomllib``, importing criteria by their import paths), so nothing a user supplied is
ever unpickled, and a metadata file with the spec reproduces the sweep.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from mountopt.errors import DesignError, Keyword, did_you_mean
from mountopt.model.design import GROUPS
from mountopt.optimize.problem import RedesignProblem, band_needed
from mountopt.studies.kinds import EPSILON_TIE_BREAK, SweepKind, get_kind

__all__ = [
    "EPSILON_TIE_BREAK",
    "SweepSpec",
    "default_grid",
    "problem_hash",
]


def problem_hash(text: str) -> str:
    """SHA-256 of a problem's canonical text."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def default_grid(
    kind: str, points: int, value_range: Sequence[float] | None, limit_max: float | None = None
) -> list[float]:
    """The default grid of a sweep kind (:meth:`~mountopt.studies.kinds.SweepKind.grid`).

    ``weights``: ``b/a`` log-spaced over ``value_range`` (default 1e-4 .. 1e2).
    ``epsilon``: limits linearly from 0 to ``value_range[1]`` (default ``limit_max``).
    ``clearance``: margins (Hz) linearly over ``value_range`` (default 0 .. 2 Hz).
    ``force``: size limits linearly over ``value_range`` (default 0 .. ``limit_max``).
    """
    return get_kind(kind).grid(points, value_range, limit_max)


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """Everything that determines a sweep's rows (timings aside)."""

    problem: RedesignProblem
    kind: str
    grid: tuple[float, ...]
    epsilon_on: str = "S"
    continuation: bool = False
    starts: int = 1
    seed: int = 0
    compile: bool | None = None  # how the NLP runs (not what it finds): not a resume setting

    def __post_init__(self) -> None:
        get_kind(self.kind)  # a one-line error with a suggestion
        object.__setattr__(self, "grid", tuple(float(v) for v in self.grid))
        if self.epsilon_on not in ("S", *GROUPS):
            hint = did_you_mean(self.epsilon_on, ("S", *GROUPS))
            raise DesignError("unknown ", Keyword("epsilon_on"), f" {self.epsilon_on!r}{hint}")
        if self.problem.band is None and self.kind_impl.requires_band:
            raise band_needed(f"the {self.kind} sweep")

    @property
    def kind_impl(self) -> SweepKind:
        """The registered :class:`~mountopt.studies.kinds.SweepKind` named ``kind``."""
        return get_kind(self.kind)

    @property
    def variant(self) -> str:
        return self.kind_impl.variant

    @property
    def parameter(self) -> str:
        return self.kind_impl.parameter

    @property
    def band(self) -> tuple[float, float] | None:
        return self.problem.band

    @property
    def problem_text(self) -> str:
        from mountopt.io.problem_file import dumps_problem

        return dumps_problem(self.problem.system)

    @property
    def problem_sha256(self) -> str:
        return problem_hash(self.problem_text)

    def point_settings(self, index: int) -> dict[str, Any]:
        """The swept value, the weights and margin, and the problem options of one point."""
        value = self.grid[index]
        p = self.problem
        a, b, margin, changes = self.kind_impl.point(self, value, *p.weights, p.margin)
        changes = {"variant": self.variant, **changes, "weights": (a, b), "margin": margin}
        return {"value": value, "a": a, "b": b, "margin": margin, "changes": changes}

    def value_at(self, row: Mapping[str, Any], index: int) -> float | None:
        """What point ``index`` minimises, for the design of ``row`` (another point's), or
        None if that design is not feasible for ``index`` (the neighbour check)."""
        return self.kind_impl.value_at(self, row, self.grid[index])

    def point_problem(self, index: int) -> RedesignProblem:
        return self.problem.replace(**self.point_settings(index)["changes"])

    def to_dict(self) -> dict[str, Any]:
        return {
            "problem": self.problem.to_dict(),
            "kind": self.kind,
            "grid": list(self.grid),
            "epsilon_on": self.epsilon_on,
            "continuation": self.continuation,
            "starts": self.starts,
            "seed": self.seed,
            "compile": self.compile,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, allow_nan=False)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SweepSpec:
        if not isinstance(d, Mapping) or "problem" not in d or "kind" not in d:
            raise DesignError("not a mountopt sweep specification (no problem or kind)")
        return cls(
            problem=RedesignProblem.from_dict(d["problem"]),
            kind=d["kind"],
            grid=tuple(d.get("grid", ())),
            epsilon_on=d.get("epsilon_on", "S"),
            continuation=bool(d.get("continuation", False)),
            starts=int(d.get("starts", 1)),
            seed=int(d.get("seed", 0)),
            compile=d.get("compile"),
        )

    @classmethod
    def from_json(cls, text: str) -> SweepSpec:
        return cls.from_dict(json.loads(text))

    def differences(self, other: SweepSpec) -> list[str]:
        """Settings in which two specs differ (for a refused resume)."""
        a, b = self.to_dict(), other.to_dict()
        a.pop("compile"), b.pop("compile")
        pa, pb = a.pop("problem"), b.pop("problem")
        out = []
        for k in sorted(set(pa) | set(pb)):
            if pa.get(k) != pb.get(k):
                out.append(
                    "problem" if k == "system" else f"{k}: {pb.get(k)!r} (file) vs {pa.get(k)!r}"
                )
        for k in sorted(a):
            if a[k] != b[k]:
                shown = "points" if k == "grid" and len(a[k]) != len(b[k]) else k
                if shown == "points":
                    out.append(f"points: {len(b[k])} (file) vs {len(a[k])}")
                else:
                    out.append(f"{k}: {b[k]!r} (file) vs {a[k]!r}")
        return out
