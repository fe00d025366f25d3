"""Trade-off plots from a sweep: band penalty against size of change, the front highlighted."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from mountopt.plotting.style import AFTER, BEFORE, INSIDE, new_axes

__all__ = ["plot_pareto"]


def _table(sweep: Any) -> pd.DataFrame:
    if isinstance(sweep, pd.DataFrame):
        return sweep
    if isinstance(sweep, str | Path):
        return pd.read_csv(sweep)
    return sweep.table  # SweepResult


def _truthy(col: pd.Series) -> pd.Series:
    return col.astype(str).str.lower().eq("true")


def plot_pareto(
    sweep: Any, ax: Any = None, *, chosen: int | None = None, label: str | None = None
) -> Any:
    """Every sweep row as a point, the Pareto front as a line, ``chosen`` (a point number)
    starred. Weighted-sum and epsilon sweeps plot ``F`` against ``S``; clearance sweeps plot
    the size of change against the margin. Accepts a table, a CSV path or a SweepResult."""
    t = full = _table(sweep)
    if "duplicate_of" in t.columns:  # the same design twice is one point on the plot
        dup = t["duplicate_of"]
        t = t[dup.isna() | dup.astype(str).str.strip().isin(["", "nan", "None"])]
    ax = new_axes(ax)
    ok = _truthy(t["success"])
    front = _truthy(t["pareto"])
    clearance = (t["kind"] == "clearance").all()
    force = (t["kind"] == "force").all() and "response_value" in t.columns
    x, y = ("margin_hz", "S") if clearance else ("S", "response_value" if force else "F")
    if (ok & ~front).any():
        ax.scatter(
            t.loc[ok & ~front, x], t.loc[ok & ~front, y], s=22, color=BEFORE, label="dominated"
        )
    if (~ok).any():
        ax.scatter(
            t.loc[~ok, x],
            t.loc[~ok, y],
            s=30,
            facecolors="none",
            edgecolors=INSIDE,
            label="not a success",
        )
    f = t[front].sort_values(x)
    ax.plot(f[x], f[y], "-o", color=AFTER, ms=4, lw=1.4, label=label or "Pareto front")
    if chosen is not None:
        row = full[full["point"] == chosen]  # a duplicate can be chosen: it is that design
        if row.empty:
            from mountopt.errors import DesignError

            raise DesignError(f"no point {chosen} in the sweep")
        ax.scatter(
            row[x],
            row[y],
            marker="*",
            s=260,
            color="#ffbf00",
            edgecolors="k",
            zorder=5,
            label=f"chosen: point {chosen}",
        )
    kind = str(t["kind"].iloc[0])
    size = "size of change S = sum E^2 (E = 1: 10 mm, 10 % or 10 deg at the default scales)"
    if clearance:
        ax.set_xlabel("clearance margin on both sides of the band (Hz)")
        ax.set_ylabel(size)
    else:
        ax.set_xlabel(size)
        ax.set_ylabel("transmitted force (the sweep's measure, N)" if force else "band penalty F")
    ax.set_title(
        f"Trade-off, {kind} sweep ({len(t)} points, {int(front.sum())} on the front)", fontsize=10
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, frameon=False)
    ax.figure.tight_layout()
    return ax
