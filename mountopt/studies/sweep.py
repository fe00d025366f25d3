"""Trade-off studies: weighted-sum, epsilon-constraint and clearance sweeps.

Every point is an independent solve from the start design (multistart if asked), run in
worker processes or on any :class:`concurrent.futures.Executor` (e.g. a Dask cluster's
``client.get_executor()``). Rows are written to the CSV as they finish; an interrupted sweep
keeps every completed point, and ``resume=True`` completes only the missing ones. When all
points are done the table is rewritten, sorted by point, with the ``pareto`` column filled.
Beside ``FILE.csv`` a ``FILE.meta.json`` records what reproduces it.

Worker processes are forked where that is safe, else started with ``forkserver`` or
``spawn``: a script that calls :func:`sweep` with ``jobs > 1`` should have the usual
``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import datetime as _dt
import errno
import json
import math
import os
import platform
import warnings
from collections.abc import Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from mountopt.errors import (
    ArgumentTypeError,
    DesignError,
    IgnoredOptionWarning,
    Keyword,
    OutputExistsError,
    check_count,
)
from mountopt.io.atomic import exclusive_lock, file_path, write_text_atomic
from mountopt.model.system import MountSystem
from mountopt.model.validate import check_band
from mountopt.optimize.problem import RedesignProblem, band_needed, warn_ignored
from mountopt.optimize.solver import SolverOptions, split_options
from mountopt.studies.kinds import get_kind
from mountopt.studies.kinds.base import MAX_POINTS, POINTS_WHY
from mountopt.studies.progress import Progress
from mountopt.studies.spec import SweepSpec
from mountopt.studies.table import (
    STARTS_OVER,
    RowWriter,
    add_pareto,
    columns_for,
    read_rows,
    write_table,
)
from mountopt.studies.worker import run_point, solve_point

__all__ = ["DEFAULT_POINTS", "SweepResult", "load_sweep", "metadata_path", "row_system", "sweep"]

DEFAULT_POINTS = 25
#: Solver options a sweep passes to every point (the others are the solver's defaults).
SWEEP_SOLVER_OPTIONS = ("starts", "seed")
#: Starts per sweep point unless given (see the README's measurement: one start left
#: fronts with criteria non-monotone; five found the best-of-20 answer at every point).
DEFAULT_SWEEP_STARTS = 5
#: Rounds of the neighbour check: a point whose neighbour's design is feasible for it and
#: better is solved again from that design.
NEIGHBOUR_ROUNDS = 3
#: "Better" means lower by more than this (relative), not by the solver's tolerance.
NEIGHBOUR_RTOL = 1e-6
#: A sweep of at least this many solves (points x starts) compiles its NLP unless told not
#: to: compiling costs ~13 s once per machine (then cached) and halves each V-6 solve
#: (16 -> 9 ms measured), so it pays from about 1,500 solves the first time, at once after.
AUTO_COMPILE_SOLVES = 1000


def metadata_path(csv_path: str | os.PathLike[str]) -> Path:
    """``results.csv`` -> ``results.meta.json``."""
    p = Path(csv_path)
    return p.with_name(p.stem + ".meta.json")


def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("mountopt", "casadi", "numpy", "scipy", "pandas"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "unknown"
    return out


def _metadata(spec: SweepSpec) -> dict[str, Any]:
    p = spec.problem
    return {
        "what": "mountopt sweep",
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "problem": p.system.name,
        "problem_sha256": spec.problem_sha256,
        "kind": spec.kind,
        "sweep_parameter": spec.parameter,
        "variant": spec.variant,
        "band_hz": None if spec.band is None else list(spec.band),
        "grid": list(spec.grid),
        "vary": list(p.space.vary),
        "mounts": list(p.space.mounts),
        "scales": dict(p.space.scales),
        "bounds": dict(p.bounds),
        "criteria": [c.to_spec() for c in p.constraints],
        "seed": spec.seed,
        "starts": spec.starts,
        "versions": _versions(),
        "spec": spec.to_dict(),
    }


@dataclass(frozen=True, eq=False)
class SweepResult:
    """A finished (or loaded) sweep: the table, the spec that made it, and notes on what was
    repaired (an unfinished line of a cut run, repeated or out-of-grid rows) or could not be
    written."""

    table: pd.DataFrame
    spec: SweepSpec
    path: Path | None = None
    notes: tuple[str, ...] = ()
    write_failed: bool = False

    def to_dataframe(self) -> pd.DataFrame:
        return self.table.copy()

    @property
    def pareto(self) -> pd.DataFrame:
        """The non-dominated rows, by increasing S."""
        mask = self.table["pareto"].astype(str).str.lower().eq("true")
        return self.table[mask].sort_values("S")

    def system(self, point: int) -> MountSystem:
        """The design of one row, as a system (write it with ``save_problem``)."""
        row = self.table.loc[self.table["point"] == point]
        if row.empty:
            where = "this sweep" if self.path is None else str(self.path)
            raise DesignError(
                f"{where}: no point {point} "
                f"(points {self.table['point'].min()}..{self.table['point'].max()})"
            )
        return row_system(row.iloc[0], self.spec)


def row_system(row: Mapping[str, Any] | pd.Series, spec: SweepSpec) -> MountSystem:
    """Turn a sweep row back into a :class:`MountSystem` (the start design plus its values)."""
    space = spec.problem.space
    base = spec.problem.system
    point = int(row["point"])
    return space.system_at(
        space.changes_from_values(row),
        name=f"{base.name}_{spec.kind}_{point}",
        title=f"{base.title} - {spec.kind} sweep point {point}",
    )


def load_sweep(csv_path: str | os.PathLike[str]) -> SweepResult:
    """Read a sweep CSV and its metadata file."""
    if not isinstance(csv_path, str | os.PathLike):
        raise ArgumentTypeError(f"load_sweep: expected a path to a sweep CSV, got {csv_path!r}")
    path = Path(csv_path)
    meta_file = metadata_path(path)
    if not path.exists():
        raise DesignError(f"{path}: no such sweep table")
    if path.is_dir():
        raise DesignError(f"{path}: is a folder, not a sweep table")
    if not meta_file.exists():
        raise DesignError(f"{meta_file}: missing; it is written beside the CSV by mountopt sweep")
    spec = read_metadata(meta_file)
    table, notes = read_rows(path, len(spec.grid))
    return SweepResult(table, spec, path, tuple(notes))


def read_metadata(meta_file: Path) -> SweepSpec:
    """The spec recorded beside a sweep table; a one-line error if it is broken."""
    try:
        meta = json.loads(meta_file.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise DesignError(f"{meta_file}: not a text file", *STARTS_OVER) from None
    except json.JSONDecodeError as exc:
        raise DesignError(
            f"{meta_file}: not valid JSON ({exc.msg} at line {exc.lineno})", *STARTS_OVER
        ) from None
    if not isinstance(meta, dict) or not isinstance(meta.get("spec"), dict):
        raise DesignError(f"{meta_file}: incomplete metadata, no 'spec'", *STARTS_OVER)
    try:
        return SweepSpec.from_dict(meta["spec"])
    except DesignError as exc:
        raise DesignError(f"{meta_file}: ", *(exc.parts or (str(exc),)), *STARTS_OVER) from None
    except (KeyError, TypeError, ValueError) as exc:
        raise DesignError(
            f"{meta_file}: incomplete metadata ({type(exc).__name__}: {exc})", *STARTS_OVER
        ) from None


def sweep(
    system: MountSystem | RedesignProblem,
    band: Sequence[float] | None = None,
    kind: str = "weights",
    *,
    points: int | None = None,
    grid: Sequence[float] | None = None,
    value_range: Sequence[float] | None = None,
    epsilon_on: str = "S",
    continuation: bool = False,
    out: str | os.PathLike[str] | None = None,
    resume: bool = False,
    force: bool = False,
    jobs: int | None = 1,
    executor: cf.Executor | None = None,
    progress: bool | None = None,
    compile: bool | None = None,
    **options: Any,
) -> SweepResult:
    """Run a trade-off sweep; one row per grid point.

    Parameters
    ----------
    system, band
        Start design (or a :class:`~mountopt.optimize.problem.RedesignProblem`) and the
        undesirable band (Hz).
    kind : str
        A registered sweep kind (:data:`mountopt.studies.kinds.SWEEP_KINDS`); built in:
        ``weights``: the paper's penalty with ``b/a`` over a log-spaced grid (``a`` fixed).
        ``epsilon``: minimise ``F`` subject to ``S <= eps`` (``epsilon_on="S"``) or to
        ``|change| <= eps`` of one group (``epsilon_on="orientation"`` etc.), eps from 0 to
        1.25 x the change that clears the band. ``clearance``: the smallest change that
        clears the band with a margin, over margins (Hz, default 0-2). ``force``: the least
        transmitted force (the problem's measure, over its operating range) under a size
        limit ``S <= s``, over limits (default 0 to twice the change that clears the band).
    points, grid, value_range
        Grid size (default 25, or on ``resume`` the sweep's own), an explicit grid, or the
        range of the default grid.
    epsilon_on : str
        What an epsilon sweep limits: ``"S"`` or a group name.
    continuation : bool
        Start each point from the previous point's design (serial only). Off by default:
        independent cold starts measured better (see the benchmark).
    out : path, optional
        CSV written row by row (and ``*.meta.json`` beside it).
    resume, force
        Complete the missing points of an existing ``out``, or replace it. Without either,
        an existing ``out`` is an error.
    jobs : int or None
        Worker processes (``None``: one per core; 1: in this process).
    executor : concurrent.futures.Executor, optional
        Run points on this executor instead (e.g. ``dask.distributed.Client.get_executor()``).
    progress : bool, optional
        Progress bar on stderr (default: only when stderr is a terminal).
    compile : bool, optional
        Compile the NLP (see :class:`~mountopt.optimize.solver.SolverOptions`); default: for
        sweeps of at least :data:`AUTO_COMPILE_SOLVES` solves, else a cached build if any.
    **options
        Redesign options as in :func:`mountopt.optimize.optimize` (``vary``, ``mounts``,
        ``scales``, ``bounds``, ``weights``, ``deadband``, ``margin``, ``objective``,
        ``constraints``, ...), and ``starts`` (default :data:`DEFAULT_SWEEP_STARTS`) and
        ``seed`` of every point's multistart.
    """
    kind_impl = get_kind(kind)
    problem_kw, solver_kw = split_options(options)
    extra = sorted(set(solver_kw) - set(SWEEP_SOLVER_OPTIONS))
    if extra:
        raise DesignError(f"sweep: {extra[0]!r} is not a sweep option (starts and seed are)")
    solver = SolverOptions(**{"starts": DEFAULT_SWEEP_STARTS, **solver_kw})
    if band is not None:
        problem_kw["band"] = check_band(band)
    ignored = []
    if problem_kw.get("variant", kind_impl.variant) != kind_impl.variant:
        ignored.append(f"variant is ignored: a {kind} sweep solves the {kind_impl.variant} variant")
    if epsilon_on != "S" and not kind_impl.uses_epsilon_on:
        ignored.append(f"epsilon_on is ignored: a {kind} sweep has no limit (kind='epsilon' has)")
    for line in ignored:
        warnings.warn(line, IgnoredOptionWarning, stacklevel=2)
    given = dict(problem_kw)
    problem_kw["variant"] = kind_impl.variant
    base = RedesignProblem.of(system, **problem_kw)
    if base.band is None and kind_impl.requires_band:  # the kind's words, not its variant's
        raise band_needed(f"the {kind} sweep")
    warn_ignored(base, given)
    if base.uses_band:
        base.require_band()
    if continuation and (executor is not None or (jobs or os.cpu_count() or 1) > 1):
        executor_too = () if executor is None else (" and no executor",)
        raise DesignError(
            Keyword("continuation"), " runs the points in order: use ", Keyword("jobs", "1"),
            *executor_too,
        )  # fmt: skip
    if jobs is not None:
        check_count(Keyword("jobs"), jobs)
    if points is not None:
        check_count(Keyword("points"), points, MAX_POINTS, POINTS_WHY)
    if grid is not None and not isinstance(grid, str | bytes):
        check_count("grid values", max(len(grid), 1), MAX_POINTS, POINTS_WHY)
    run = _Run(None if out is None else file_path(out), resume, force, jobs, executor, progress)
    if run.out is not None:  # a folder is never a table, --force or not: before any file
        for path in (run.out, run.meta_file):
            if path.is_dir():
                raise IsADirectoryError(errno.EISDIR, "is a folder, not a sweep table", str(path))
    with contextlib.ExitStack() as stack:
        if run.out is not None:  # one writer at a time, from the first look at the file
            stack.enter_context(exclusive_lock(run.out))
        existing = _existing_spec(run)
        grid = _grid(kind, base, points, grid, value_range, epsilon_on, solver, existing, run)
        if compile is None and len(grid) * solver.starts >= AUTO_COMPILE_SOLVES:
            from mountopt.optimize.compiled import compiler

            compile = True if compiler() else None
        spec = SweepSpec(
            problem=base,
            kind=kind,
            grid=tuple(grid),
            epsilon_on=epsilon_on,
            continuation=bool(continuation),
            starts=int(solver.starts),
            seed=int(solver.seed),
            compile=compile,
        )
        return _sweep_locked(spec, run, existing)


@dataclass(frozen=True)
class _Run:
    """How a sweep runs (not what it finds: that is its :class:`SweepSpec`)."""

    out: Path | None
    resume: bool
    force: bool
    jobs: int | None
    executor: cf.Executor | None
    progress: bool | None

    @property
    def meta_file(self) -> Path | None:
        return None if self.out is None else metadata_path(self.out)


def _existing_spec(run: _Run) -> SweepSpec | None:
    """The spec of the table being resumed (an existing table needs ``resume`` or ``force``)."""
    if run.out is None or not os.path.lexists(run.out):
        return None
    if not (run.resume or run.force):
        what = "is a link" if os.path.islink(run.out) else "exists"
        raise OutputExistsError(
            f"{run.out}: {what}; resume it (",
            Keyword("resume", "True"),
            ") or replace it (",
            Keyword("force", "True"),
            ")",
        )
    if run.resume and run.meta_file.exists():
        return read_metadata(run.meta_file)
    return None


def _grid(
    kind: str,
    base: RedesignProblem,
    points: int | None,
    grid: Sequence[float] | None,
    value_range: Sequence[float] | None,
    epsilon_on: str,
    solver: SolverOptions,
    existing: SweepSpec | None,
    run: _Run,
) -> Sequence[float]:
    """The sweep's grid: as given, the resumed sweep's automatic one, or the kind's default
    (an automatic kind's range found by solving)."""
    if grid is not None:
        return grid
    kind_impl = get_kind(kind)
    automatic = kind_impl.automatic and value_range is None
    if automatic and existing is not None and existing.kind == kind:
        if points is not None and points != len(existing.grid):
            raise DesignError(
                f"{run.meta_file}: cannot resume with {points} points: the sweep has "
                f"{len(existing.grid)}",
                *STARTS_OVER,
            )
        return existing.grid  # the automatic grid the sweep started with
    if automatic:
        value_range = kind_impl.automatic_range(base, epsilon_on, solver.starts, solver.seed)
    return kind_impl.grid(DEFAULT_POINTS if points is None else points, value_range)


def _sweep_locked(spec: SweepSpec, run: _Run, existing_spec: SweepSpec | None) -> SweepResult:
    """Write the metadata, run the missing points and the neighbour check, and the table."""
    out_path, meta_file, jobs, executor = run.out, run.meta_file, run.jobs, run.executor
    notes: list[str] = []
    # validate every option before any file is touched, by building once here
    from mountopt.studies.worker import cached_redesign

    space = cached_redesign(spec.point_problem(0), spec.compile).space
    columns = columns_for(space)
    n_grid = len(spec.grid)

    done: set[int] = set()
    if out_path is not None:
        if existing_spec is not None:
            diffs = spec.differences(existing_spec)
            if diffs:
                raise DesignError(
                    f"{meta_file}: cannot resume, the sweep was started with other settings: "
                    + "; ".join(diffs[:4]),
                    *STARTS_OVER,
                )
            existing, found = read_rows(out_path, n_grid)
            notes += found
            done = set(int(p) for p in existing["point"])
        elif run.resume and os.path.lexists(out_path):
            raise DesignError(
                f"{out_path}: cannot resume without its metadata file {meta_file.name}",
                *STARTS_OVER,
            )
        else:
            write_text_atomic(
                meta_file, json.dumps(_metadata(spec), indent=2) + "\n", overwrite=True
            )
    todo = [i for i in range(n_grid) if i not in done]

    rows: list[dict[str, Any]] = []
    bar = Progress(len(todo), enabled=run.progress)
    writer = RowWriter(out_path, columns, append=bool(done)) if out_path is not None else None
    previous = None
    if spec.continuation and todo and todo[0] > 0 and (todo[0] - 1) in done:
        # a resumed continuation carries on from the last completed point, as if never cut
        table, _ = read_rows(out_path, n_grid)
        last = table[table["point"] == todo[0] - 1].iloc[0]
        previous = space.changes_from_values(last)
    try:
        for row in _run(spec, todo, jobs, executor, previous):
            rows.append(row)
            if writer is not None:
                writer.write(row)
            bar.update(bool(row.get("success")))
        current = (
            read_rows(out_path, n_grid)[0]
            if out_path is not None
            else pd.DataFrame(rows, columns=columns)
        )
        for row in _neighbour_check(spec, space, current, jobs, executor):
            if writer is not None:
                writer.write(row)  # the last row of a point wins when the table is rewritten
            rows.append(row)
    finally:
        bar.close()
        if writer is not None:
            writer.close()

    if out_path is None:
        table = add_pareto(_last_per_point(pd.DataFrame(rows, columns=columns)), space)
        return SweepResult(table, spec, None, tuple(notes))
    table = add_pareto(_last_per_point(read_rows(out_path, n_grid)[0]), space)
    try:
        write_table(out_path, table, columns)
    except OSError as exc:  # the rows are in the file already: keep the result, say so
        notes.append(
            f"{out_path}: could not rewrite the finished table ({exc.strerror or exc}); its "
            "rows are there, unsorted and without the pareto column"
        )
        return SweepResult(table, spec, out_path, tuple(notes), write_failed=True)
    return SweepResult(read_rows(out_path, n_grid)[0], spec, out_path, tuple(notes))


def _last_per_point(df: pd.DataFrame) -> pd.DataFrame:
    """One row per point (a re-solved point's last row), sorted by point."""
    return df.drop_duplicates("point", keep="last").sort_values("point").reset_index(drop=True)


def _neighbour_check(
    spec: SweepSpec, space: Any, table: pd.DataFrame, jobs: int | None, executor: Any
) -> list[dict[str, Any]]:
    """Solve again, from the neighbour's design, every point whose neighbour's design is
    feasible for it and better; keep the new row where it is better. A few rounds."""
    if spec.continuation or table.empty:
        return []
    rows = {int(r["point"]): r for r in _last_per_point(table).to_dict(orient="records")}
    tried: set[tuple[int, int]] = set()
    out: list[dict[str, Any]] = []
    for _ in range(NEIGHBOUR_ROUNDS):
        starts: dict[int, list[float]] = {}
        sources: dict[int, int] = {}
        for i, row in rows.items():
            if not _truthy(row.get("success")):
                own = math.inf
            else:
                own = spec.value_at(row, i)
                own = math.inf if own is None else own
            best, best_j = own, None
            for j in (i - 1, i + 1):
                other = rows.get(j)
                if other is None or not _truthy(other.get("success")) or (i, j) in tried:
                    continue
                v = spec.value_at(other, i)
                if v is not None and v < best - NEIGHBOUR_RTOL * max(abs(best), 1e-12):
                    best, best_j = v, j
            if best_j is not None:
                tried.add((i, best_j))
                starts[i] = space.changes_from_values(rows[best_j]).tolist()
                sources[i] = best_j
        if not starts:
            break
        for new in _run(spec, sorted(starts), jobs, executor, starts=starts):
            i = int(new["point"])
            old = rows[i]
            v_new = spec.value_at(new, i) if _truthy(new.get("success")) else None
            v_old = spec.value_at(old, i) if _truthy(old.get("success")) else None
            if v_new is not None and (v_old is None or v_new < v_old):
                new["message"] = (
                    f"{new.get('message', '')} (solved again from point {sources[i]}'s design)"
                )
                rows[i] = new
                out.append(new)
    return out


def _truthy(v: Any) -> bool:
    return str(v).lower() == "true"


def _run(
    spec: SweepSpec,
    todo: list[int],
    jobs: int | None,
    executor: cf.Executor | None,
    previous: np.ndarray | None = None,
    starts: Mapping[int, list[float]] | None = None,
):
    """Yield rows as points finish (``previous``: continuation's start for the first point;
    ``starts``: a start design per point, first among the point's starts)."""
    if not todo:
        return
    starts = starts or {}
    if executor is None and (jobs == 1 or len(todo) == 1):
        for i in todo:
            first = (
                np.asarray(starts[i]) if i in starts else (previous if spec.continuation else None)
            )
            row, E = solve_point(spec, i, first)
            previous = E if E is not None else previous
            yield row
        return
    spec_json = spec.to_json()
    own = executor is None
    if own:
        from mountopt.optimize.parallel import cores, start_method
        from mountopt.optimize.parallel import executor as pool

        method = start_method()  # how the pool below starts its workers
        executor = pool(min(jobs or cores(), len(todo)))
    from mountopt.optimize.trust import trusted_modules

    trusted = trusted_modules()
    futures = {executor.submit(run_point, spec_json, i, starts.get(i), trusted): i for i in todo}
    try:
        for fut in cf.as_completed(futures):
            i = futures[fut]
            try:
                yield fut.result()
            except BrokenProcessPool:
                # a worker process was killed: that is an interruption, not a result
                from mountopt.errors import SolverError
                from mountopt.optimize.parallel import broken_pool_message

                why = broken_pool_message(method, "the points") if own else "a worker died"
                raise SolverError(
                    f"{why}; the completed points are kept (--resume retries the rest)"
                ) from None
            except Exception as exc:  # the point raised in the worker: still a row
                yield {
                    "point": i,
                    "kind": spec.kind,
                    spec.parameter: spec.grid[i],
                    "status": "failed",
                    "success": False,
                    "message": f"worker error: {type(exc).__name__}: {exc}"[:500],
                }
    finally:
        if own:
            for f in futures:
                f.cancel()
            executor.shutdown(wait=True, cancel_futures=True)
