"""The sweep table: its columns, the Pareto flag, and CSV written row by row.

Columns (in this order):

``point``                     index of the grid point (0-based)
``kind``                      ``weights``, ``epsilon``, ``clearance`` or ``force`` (or a
                              registered kind of your own: its swept value's column follows
                              these four)
``b_over_a``                  weights sweep: the ratio b/a of the point
``epsilon``                   epsilon sweep: the limit of the point (``S``, or |change| of
                              the limited group in its units)
``margin_hz``                 clear-band margin of the point (Hz)
``max_size``                  force sweep: the size limit of the point (``S``)
``a``, ``b``                  weights used
``F``, ``S``, ``P``           band penalty, size of change, ``a F + b S`` (checked with eigh)
``n_in_band``                 frequencies strictly inside the band
``peak_force_n``              peak RSS mount force over the operating range (fine grid), when
                              the problem has excitations and a range
``response_value``            the force redesign's measure (fine grid), ``refinements`` of its
                              NLP grid
``f1_hz`` .. ``f6_hz``        natural frequencies of the final design, ascending
``max_change_position_m``, ``max_change_stiffness``, ``max_change_rates``,
``max_change_orientation_deg``
                              largest |change| per free group (m, fraction, deg)
``status``, ``success``       solver status (see :mod:`mountopt.optimize.status`)
``iterations``, ``solve_time_s``
``message``                   one line on what happened
``pareto``                    not dominated in (F, S) among successful rows (clearance
                              sweeps: in (-margin, S); force sweeps: in (force, S);
                              reliability sweeps: in (-verified probability, S)), a design
                              counted once; empty until the sweep completes
``duplicate_of``              the first point with the same design (every parameter within
                              1e-6 of a scale unit), else empty
``reliability_pct``, ``reliability_ci_pct_0``, ``reliability_ci_pct_1``
                              reliability sweep: the verified probability and its 95 % interval
``<mount>.position.x`` ...    the final value of every design parameter:
                              ``<mount>.position.{x,y,z}`` (m), ``<mount>.stiffness.factor``
                              and ``<mount>.rates.<axis>`` (rates / original rates),
                              ``<mount>.orientation.theta_{x,y,z}`` (deg)
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from mountopt.errors import Keyword
from mountopt.optimize.result import MAX_CHANGE_COLUMNS

__all__ = [
    "STARTS_OVER",
    "base_columns",
    "columns_for",
    "parameter_columns",
    "pareto_mask",
    "result_row",
]

#: The end of an error in a sweep's files: a new sweep replaces them (``sweep(force=True)``;
#: on the command line ``--force``, and ``mountopt sweep --force`` where ``pick`` reads them).
STARTS_OVER = (" (", Keyword("force", "True", command="sweep"), " starts over)")

FREQ_COLUMNS = [f"f{k}_hz" for k in range(1, 7)]
#: Every table's columns after the point, the kind and the kinds' swept values.
_RESULT_COLUMNS = [
    "a",
    "b",
    "F",
    "S",
    "P",
    "n_in_band",
    "peak_force_n",
    "response_value",
    "refinements",
    *FREQ_COLUMNS,
    *MAX_CHANGE_COLUMNS.values(),
    "status",
    "success",
    "iterations",
    "solve_time_s",
    "message",
    "pareto",
    "duplicate_of",
]


def swept_columns() -> list[str]:
    """The swept value's column of every registered kind (``b_over_a``, ``epsilon``,
    ``margin_hz``, ``max_size``, ...): every table has them all, empty where not swept."""
    from mountopt.studies.kinds import SWEEP_KINDS

    return list(dict.fromkeys(k.parameter for k in SWEEP_KINDS.values()))


def kind_columns() -> list[str]:
    """The registered kinds' own result columns (``reliability_pct``, ...), after the
    common ones."""
    from mountopt.studies.kinds import SWEEP_KINDS

    return list(dict.fromkeys(c for k in SWEEP_KINDS.values() for c in k.columns))


def base_columns() -> list[str]:
    """The columns before the design parameters' (see the module docs)."""
    return ["point", "kind", *swept_columns(), *_RESULT_COLUMNS, *kind_columns()]


def parameter_columns(space: Any) -> list[str]:
    """Column names of the design parameters' final values."""
    return [p.label for p in space.parameters]


def columns_for(space: Any) -> list[str]:
    return base_columns() + parameter_columns(space)


def result_row(spec: Any, index: int, settings: Mapping[str, Any], result: Any) -> dict[str, Any]:
    """A sweep row: the point and its settings, then the result's own row."""
    return {
        "point": index,
        "kind": spec.kind,
        **dict.fromkeys(swept_columns(), math.nan),
        "margin_hz": settings["margin"],
        **spec.kind_impl.row_values(settings),
        "a": settings["a"],
        "b": settings["b"],
        **result.to_row(),
        "pareto": None,
    }


#: Differences below this fraction of an objective's range count as ties: two solves of
#: the same design agree only to the solver's tolerance.
PARETO_TIE_RTOL = 1e-9


def pareto_mask(
    first: Sequence[float], second: Sequence[float], valid: Sequence[bool]
) -> np.ndarray:
    """Rows not dominated when minimising both objectives (invalid rows never are).

    Row j dominates row i if it is no worse in both objectives and better in one, by more
    than :data:`PARETO_TIE_RTOL` of the objective's range.

    Examples
    --------
    >>> pareto_mask([0, 1, 2, 1], [3, 1, 0, 2], [True] * 4).tolist()
    [True, True, True, False]
    """
    f = np.asarray(first, dtype=float)
    s = np.asarray(second, dtype=float)
    ok = np.asarray(valid, dtype=bool) & np.isfinite(f) & np.isfinite(s)
    out = np.zeros(f.size, dtype=bool)
    if not ok.any():
        return out
    tf = PARETO_TIE_RTOL * max(float(np.ptp(f[ok])), 1.0)
    ts = PARETO_TIE_RTOL * max(float(np.ptp(s[ok])), 1.0)
    for i in np.flatnonzero(ok):
        others = ok.copy()
        others[i] = False
        no_worse = (f <= f[i] + tf) & (s <= s[i] + ts)
        better = (f < f[i] - tf) | (s < s[i] - ts)
        out[i] = not np.any(others & no_worse & better)
    return out


#: Two rows are one design when every normalised change agrees to this.
DUPLICATE_ATOL = 1e-6


def duplicates(df: pd.DataFrame, space: Any) -> list[float]:
    """Per row, the point of the first earlier row with the same design (else NaN)."""
    cols = parameter_columns(space)
    E = np.array([space.changes_from_values(r) for r in df[cols].to_dict(orient="records")])
    ok = df["success"].astype(str).str.lower().eq("true").to_numpy()
    out: list[float] = []
    for i in range(len(df)):
        first = math.nan
        if ok[i]:
            for j in range(i):
                if ok[j] and np.max(np.abs(E[i] - E[j])) <= DUPLICATE_ATOL:
                    first = float(df["point"].iloc[j])
                    break
        out.append(first)
    return out


def add_pareto(df: pd.DataFrame, space: Any = None) -> pd.DataFrame:
    """Fill the ``pareto`` and ``duplicate_of`` columns (see the module docs)."""
    df = df.sort_values("point").reset_index(drop=True)
    success = df["success"].astype(str).str.lower().eq("true")
    if space is not None:
        df["duplicate_of"] = duplicates(df, space)
        success = success & df["duplicate_of"].isna()
    from mountopt.studies.kinds import SWEEP_KINDS, SweepKind

    kinds = set(df["kind"])
    one = SWEEP_KINDS.get(kinds.pop()) if len(kinds) == 1 else None
    first, second = (one or SweepKind()).pareto_objectives(df)  # mixed kinds: F and S
    df["pareto"] = pareto_mask(first, second, success)
    return df


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool | np.bool_):
        return "True" if v else "False"
    if isinstance(v, float | np.floating):
        return "" if math.isnan(v) else repr(float(v))
    return str(v)


class RowWriter:
    """Appends rows to a CSV as they come; every written row is complete and flushed.

    A new table's header is written atomically (replacing a link at the path, never writing
    through it); rows are appended to that regular file only (``O_NOFOLLOW``).
    """

    def __init__(self, path: Path, columns: Sequence[str], *, append: bool) -> None:
        from mountopt.io.atomic import open_append, write_text_atomic

        self.path = path
        self.columns = list(columns)
        header = _csv_line(self.columns)  # quoted: mount names may hold commas, newlines
        if append and path.is_symlink():
            # resuming through a link: the rows become a regular file at the path
            write_text_atomic(path, path.read_text(encoding="utf-8"), overwrite=True)
        if not (append and os.path.lexists(path) and path.stat().st_size > 0):
            write_text_atomic(path, header, overwrite=True)
        else:
            _cut_unfinished_line(path)
        self._fh = open_append(path)

    def write(self, row: Mapping[str, Any]) -> None:
        from mountopt.io.atomic import named_errors

        line = _csv_line([_cell(row.get(c)) for c in self.columns])
        with named_errors(self.path):  # a full disk says which file
            self._fh.write(line)  # one write per row: a kill leaves whole rows
            self._fh.flush()

    def close(self) -> None:
        from mountopt.io.atomic import named_errors

        with named_errors(self.path):  # closing flushes what a full disk refused
            self._fh.close()

    def __enter__(self) -> RowWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _csv_line(cells: Sequence[str]) -> str:
    """One CSV record, quoted where a cell needs it (a carriage return too)."""
    from mountopt.io.csv_text import csv_record

    return csv_record(cells)


def _cut_unfinished_line(path: Path) -> None:
    """Cut a last line that a kill left unfinished (no trailing newline), before appending."""
    with open(path, "rb+") as fh:
        data = fh.read()
        if data and not data.endswith(b"\n"):
            fh.truncate(data.rfind(b"\n") + 1)


#: Columns a sweep table must have, and the ones that hold text; every other column (the
#: results, the swept values, each design parameter's value) is checked to be a number.
REQUIRED_COLUMNS = ("point", "kind", "status", "success")
TEXT_COLUMNS = ("kind", "status", "success", "message", "pareto")


def read_rows(path: Path, grid_size: int | None = None) -> tuple[pd.DataFrame, list[str]]:
    """The rows of a (possibly partial) sweep CSV, checked, and notes on what was repaired.

    Never modifies the file. A row the file cannot have been written with (a missing
    header, a point that is not an integer, a number that is not one) is a one-line
    :class:`~mountopt.errors.DesignError` with the file and line; an unfinished last line
    (a killed run), points outside the grid and repeated points (a re-solved point: the last
    row counts) are repaired in the table returned, and said so in the notes.
    """
    from mountopt.errors import DesignError

    data = path.read_bytes()
    notes: list[str] = []
    if not data.strip():
        raise DesignError(f"{path}: empty file, not a sweep table", *STARTS_OVER)
    if not data.endswith(b"\n"):
        data = data[: data.rfind(b"\n") + 1]
        notes.append(f"{path}: the last line was unfinished (a run was cut): left out")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise DesignError(f"{path}: not a text file, not a sweep table") from None
    try:
        df = pd.read_csv(io.StringIO(text), keep_default_na=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DesignError(f"{path}: not a readable sweep table ({first})") from None
    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise DesignError(
            f"{path}: no sweep table header (missing columns {', '.join(missing)})", *STARTS_OVER
        )
    for col in [c for c in df.columns if c not in TEXT_COLUMNS]:
        raw = df[col]
        num = pd.to_numeric(raw, errors="coerce")
        bad = num.isna() & raw.notna() & raw.astype(str).str.strip().ne("")
        if col == "point":
            bad = bad | num.isna() | (num != num.round())
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            raise DesignError(
                f"{path}:{i + 2}: {col}: expected a number, got {raw.iloc[i]!r}: a corrupt row",
                *STARTS_OVER,
            )
        df[col] = num
    df["point"] = df["point"].astype(int)
    if grid_size is not None:
        outside = (df["point"] < 0) | (df["point"] >= grid_size)
        if outside.any():
            notes.append(
                f"{path}: {int(outside.sum())} rows for points outside the grid of "
                f"{grid_size}: left out"
            )
            df = df[~outside]
    repeated = df["point"].duplicated(keep="last")
    if repeated.any():
        notes.append(
            f"{path}: {int(repeated.sum())} points appear more than once (solved again): "
            "the last row of each counts"
        )
        df = df[~repeated]
    return df.reset_index(drop=True), notes


def write_table(path: Path, df: pd.DataFrame, columns: Iterable[str]) -> None:
    """The complete table, sorted by point, atomically replacing the file."""
    from mountopt.io.atomic import write_text_atomic

    cols = list(columns)
    lines = [_csv_line(cols)]
    for rec in df.sort_values("point").to_dict(orient="records"):
        lines.append(_csv_line([_cell(_plain(rec.get(c))) for c in cols]))
    write_text_atomic(path, "".join(lines), overwrite=True)


def _plain(v: Any) -> Any:
    if isinstance(v, float) and math.isnan(v):
        return None
    return v
