"""The result of a redesign: immutable, checked with plain numpy/scipy, exportable."""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from mountopt.model.system import MOUNT_AXES, MountSystem
from mountopt.optimize.design import GROUPS, DesignSpace
from mountopt.optimize.penalties import count_in_band

__all__ = ["OptimizationResult"]


def _frozen(a: Any) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _records(df: pd.DataFrame) -> list[dict[str, Any]]:
    """DataFrame rows as dicts, with NaN as None (valid JSON)."""
    return df.astype(object).where(df.notna(), None).to_dict(orient="records")


@dataclass(frozen=True, eq=False)
class OptimizationResult:
    """A redesign and how it was found.

    The reported frequencies, ``F``, ``S`` and ``P`` come from an independent analysis of
    the final design (scipy ``eigh``), not from the NLP's variables; ``success`` is true only
    if IPOPT converged *and* that check agrees (see :mod:`mountopt.optimize.status`).

    Attributes
    ----------
    variant : str
        ``"penalty"`` or ``"clear-band"``.
    status : str
        One of :data:`mountopt.optimize.status.STATUSES`.
    success : bool
    message : str
        One line saying what happened.
    band : (float, float)
        The undesirable band (Hz).
    initial, final : MountSystem
        Start and redesigned systems (``final`` is the start design if nothing was found).
    E : ndarray
        Normalised changes of the final design.
    initial_frequencies_hz, frequencies_hz : ndarray
        Natural frequencies before and after (checked with eigh), ascending.
    F, S, P : float
        Band penalty, size-of-change penalty and ``a F + b S`` of the final design.
    starts : DataFrame
        One row per start: status, objective, F, S, iterations, time.
    """

    variant: str
    status: str
    success: bool
    message: str
    band: tuple[float, float]
    margin: float
    weights: tuple[float, float]
    deadband: float
    objective: str
    space: DesignSpace = field(repr=False)
    initial: MountSystem = field(repr=False)
    final: MountSystem = field(repr=False)
    E: np.ndarray = field(repr=False)
    initial_frequencies_hz: np.ndarray = field(repr=False)
    frequencies_hz: np.ndarray = field(repr=False)
    nlp_frequencies_hz: np.ndarray = field(repr=False)
    frequency_check_error_hz: float
    F: float
    S: float
    P: float
    initial_F: float
    iterations: int
    solve_time_s: float
    total_time_s: float
    return_status: str
    best_start: int
    starts: pd.DataFrame = field(repr=False)
    constraints: pd.DataFrame = field(repr=False, default_factory=pd.DataFrame)

    def __post_init__(self) -> None:
        for name in ("E", "initial_frequencies_hz", "frequencies_hz", "nlp_frequencies_hz"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    # --- derived ---------------------------------------------------------------------
    @property
    def in_band(self) -> np.ndarray:
        """Which final frequencies lie strictly inside the band."""
        lo, hi = self.band
        f = self.frequencies_hz
        return (f > lo) & (f < hi)

    @property
    def n_in_band(self) -> int:
        return int(count_in_band(self.frequencies_hz, *self.band))

    @property
    def initial_n_in_band(self) -> int:
        return int(count_in_band(self.initial_frequencies_hz, *self.band))

    @property
    def changes(self) -> pd.DataFrame:
        """The paper's Table 5: new values and changes of every free parameter.

        Stiffness rows list the three rates (N/m) of a mount with their common % change.
        """
        rows = []
        for j, p in enumerate(self.space.parameters):
            m0 = self.initial.mounts[p.mount_index]
            m1 = self.final.mounts[p.mount_index]
            if p.group == "stiffness":
                for i, axis in enumerate(MOUNT_AXES):
                    k0, k1 = m0.stiffness[i], m1.stiffness[i]
                    rows.append(
                        {
                            "mount": p.mount,
                            "group": p.group,
                            "parameter": axis,
                            "unit": "N/m",
                            "initial": k0,
                            "final": k1,
                            "change": k1 - k0,
                            "change_pct": 100.0 * (k1 - k0) / k0 if k0 else math.nan,
                            "E": self.E[j],
                        }
                    )
                continue
            if p.group == "position":
                v0, v1, unit = m0.position[p.component], m1.position[p.component], "m"
            else:
                v0, v1, unit = m0.orientation[p.component], m1.orientation[p.component], "deg"
            rows.append(
                {
                    "mount": p.mount,
                    "group": p.group,
                    "parameter": p.name,
                    "unit": unit,
                    "initial": v0,
                    "final": v1,
                    "change": v1 - v0,
                    "change_pct": math.nan,
                    "E": self.E[j],
                }
            )
        return pd.DataFrame(rows)

    @property
    def largest_changes(self) -> dict[str, float]:
        """Largest ``|change|`` per free group: m, fraction and deg."""
        out: dict[str, float] = {}
        groups = self.space.groups_of()
        for g in GROUPS:
            mask = groups == g
            if mask.any():
                out[g] = float(np.abs(self.E[mask] * self.space.scale_vector[mask]).max())
        return out

    @property
    def frequencies(self) -> pd.DataFrame:
        """Frequencies before and after, with in-band flags."""
        lo, hi = self.band
        f0, f1 = self.initial_frequencies_hz, self.frequencies_hz
        return pd.DataFrame(
            {
                "initial_hz": f0,
                "initial_in_band": (f0 > lo) & (f0 < hi),
                "final_hz": f1,
                "final_in_band": self.in_band,
            },
            index=pd.Index(range(1, 7), name="mode"),
        )

    # --- export ----------------------------------------------------------------------
    def to_dataframe(self) -> pd.DataFrame:
        """The changes table (see :attr:`changes`)."""
        return self.changes

    def to_csv(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write the changes table as CSV, atomically; never over an existing file unasked."""
        from mountopt.io.atomic import write_text_atomic

        buf = io.StringIO()
        self.changes.to_csv(buf, index=False)
        path = Path(path)
        write_text_atomic(path, buf.getvalue(), overwrite=overwrite)
        return path

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "variant": self.variant,
            "band_hz": list(self.band),
            "margin_hz": self.margin,
            "weights": {"a": self.weights[0], "b": self.weights[1]},
            "deadband": self.deadband,
            "objective": self.objective,
            "vary": list(self.space.vary),
            "mounts": list(self.space.mounts),
            "scales": dict(self.space.scales),
            "bounds": dict(self.space.bounds),
            "initial_frequencies_hz": self.initial_frequencies_hz.tolist(),
            "frequencies_hz": self.frequencies_hz.tolist(),
            "nlp_frequencies_hz": self.nlp_frequencies_hz.tolist(),
            "frequency_check_error_hz": self.frequency_check_error_hz,
            "in_band": self.in_band.tolist(),
            "n_in_band": self.n_in_band,
            "initial_F": self.initial_F,
            "F": self.F,
            "S": self.S,
            "P": self.P,
            "E": self.E.tolist(),
            "largest_changes": self.largest_changes,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "total_time_s": self.total_time_s,
            "return_status": self.return_status,
            "best_start": self.best_start,
            "n_starts": len(self.starts),
            "starts": _records(self.starts),
            "changes": _records(self.changes),
            "constraints": _records(self.constraints),
        }

    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write the final design as a problem file (same schema: analyse or optimise it again)."""
        from mountopt.io.problem_file import save_problem

        lo, hi = self.band
        header = (
            f"Redesign of {self.initial.name} by mountopt ({self.variant}, band {lo:g}-{hi:g} Hz): "
            f"{self.status}\nfrequencies (Hz): "
            + ", ".join(f"{f:.3f}" for f in self.frequencies_hz)
            + f"\nF = {self.F:.6g}, S = {self.S:.6g}"
        )
        return save_problem(self.final, path, overwrite=overwrite, header=header)
