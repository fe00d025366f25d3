"""``python -m mountopt.bench``: mountopt against the 1985 method and scipy, in one run.

Every case runs mountopt and the baseline from the same seeded starts on the same machine,
in this process, and checks every answer with eigh. Times are per solve (the optimiser call
alone; mountopt's one-off NLP build is reported apart). Ratios compare medians measured here.

A case is one :class:`Case` in :data:`CASES` (its function, its quick and full arguments,
the part of the results it fills); a part is one :class:`Part` in :data:`PARTS` (its
markdown columns). A new case is a function and one ``CASES.register`` call.
"""

from __future__ import annotations

import io
import math
import os
import platform
import sys
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from mountopt.bench import (
    app_case,
    catalogue_case,
    operating_case,
    reliability_case,
    update_case,
)
from mountopt.optimize.registry import Registry

__all__ = ["CASES", "PARTS", "Case", "Part", "main", "run_benchmark"]

BAND = (9.0, 13.5)
ALL_GROUPS = ("position", "stiffness", "orientation")


@dataclass(frozen=True)
class Baseline:
    """What a variant is compared with: the scipy method, and how both are scored (eigh):
    by ``P = F + 0.01 S`` (``penalty``), else by ``sum E^2`` with the band clear."""

    label: str
    method: str  # of ScipyRedesign
    penalty: bool


BASELINES = {
    "penalty": Baseline("scipy BFGS, finite differences", "penalty", True),
    "clear-band": Baseline("scipy SLSQP, finite differences", "clear_band", False),
}


@dataclass
class Method:
    """One method's solves on one case."""

    case: str
    method: str
    variables: int
    eigenproblems: int
    solves: list[dict[str, Any]] = field(default_factory=list)
    build_time_s: float = 0.0
    note: str = ""

    def row(self) -> dict[str, Any]:
        df = pd.DataFrame(self.solves)
        ok = df[df["success"]] if not df.empty else df
        best = ok.loc[ok["objective"].idxmin()] if not ok.empty else None
        return {
            "case": self.case,
            "method": self.method,
            "variables": self.variables,
            "eigenproblems": self.eigenproblems,
            "solves": len(df),
            "success_rate": float(df["success"].mean()) if len(df) else math.nan,
            "median_time_s": float(df["time_s"].median()),
            "mean_time_s": float(df["time_s"].mean()),
            "p95_time_s": float(np.percentile(df["time_s"], 95)),
            "total_time_s": float(df["time_s"].sum()),
            "max_time_s": float(df["time_s"].max()),
            "build_time_s": self.build_time_s,
            "median_evaluations": float(df["evaluations"].median()),
            "median_iterations": float(df["iterations"].median()),
            "best_objective": float(best["objective"]) if best is not None else math.nan,
            "median_objective": float(ok["objective"].median()) if not ok.empty else math.nan,
            "max_change_position_mm": 1e3 * float(best["position"])
            if best is not None
            else math.nan,
            "max_change_stiffness_pct": 100 * float(best["stiffness"])
            if best is not None
            else math.nan,
            "max_change_orientation_deg": float(best["orientation"])
            if best is not None
            else math.nan,
            "best_n_in_band": int(best["n_in_band"]) if best is not None else -1,
            "note": self.note,
        }


def _largest(space: Any, E: np.ndarray) -> dict[str, float]:
    """Largest change per group, 0 for groups not varied (the table's three columns)."""
    largest = space.largest_changes(E)
    out = {g: largest.get(g, 0.0) for g in ("position", "stiffness", "orientation")}
    out["stiffness"] = max(out["stiffness"], largest.get("rates", 0.0))  # one column: rates
    return out


def _verify(
    space: Any, E: np.ndarray, baseline: Baseline, robust: float | None
) -> tuple[bool, float, int, float]:
    """eigh check shared by both methods: (clear?, F, n_in_band, objective)."""
    from mountopt.analysis.modal import natural_frequencies
    from mountopt.criteria.robust import corner_frequencies, interval_clear
    from mountopt.optimize.penalties import band_penalty, count_in_band, size_penalty

    system = space.system_at(E)
    f = natural_frequencies(system)
    F = float(band_penalty(f, *BAND))
    n_in = int(count_in_band(f, *BAND))
    if baseline.penalty:
        return True, F, n_in, F + 0.01 * float(size_penalty(E))
    clear = n_in == 0 and bool(np.all((f <= BAND[0]) | (f >= BAND[1])))
    if robust:
        corners = corner_frequencies(system, robust)
        clear = clear and not np.any((corners > BAND[0]) & (corners < BAND[1]))
        clear = clear and bool(interval_clear(f, robust, *BAND).all())
    return clear, F, n_in, float(E @ E)


def solve_row(
    space: Any,
    E: np.ndarray,
    *,
    success: bool,
    time_s: float,
    evaluations: int,
    iterations: int,
    objective: float,
    F: float = 0.0,
    n_in_band: int = 0,
) -> dict[str, Any]:
    """One solve of a :class:`Method`: its outcome and the largest change per group."""
    return {
        "success": bool(success),
        "time_s": float(time_s),
        "evaluations": int(evaluations),
        "iterations": int(iterations),
        "objective": float(objective),
        "F": float(F),
        "n_in_band": int(n_in_band),
        **_largest(space, E),
    }


def _run_mountopt(
    name: str,
    system: Any,
    variant: str,
    vary: Sequence[str],
    starts: np.ndarray,
    robust: float | None = None,
    method: str = "interval",
    hessian: str = "exact",
    label: str = "mountopt (IPOPT, exact derivatives)",
    compile: bool | None = False,
) -> Method:
    from mountopt.criteria import RobustClearance
    from mountopt.optimize.solver import Redesign

    constraints = [RobustClearance(robust, method)] if robust else []
    t0 = time.perf_counter()
    redesign = Redesign(
        system,
        variant,
        vary=vary,
        constraints=constraints,
        hessian=hessian,
        compile=compile,
    )
    if compile and not redesign.nlp.compiled:
        label += " (no compiler: uncompiled)"
    build = time.perf_counter() - t0
    blocks = len(redesign.nlp.context.blocks)
    m = Method(name, label, redesign.space.size, blocks, build_time_s=build)
    for E0 in starts:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = redesign.solve(BAND, start_designs=E0[None], raise_on_failure=False)
        clear, F, n_in, objective = _verify(redesign.space, r.E, BASELINES[variant], robust)
        row = r.starts.iloc[0]
        m.solves.append(
            solve_row(
                redesign.space,
                r.E,
                success=r.success and clear,
                time_s=row["solve_time_s"],
                evaluations=row["evaluations"],
                iterations=row["iterations"],
                objective=objective,
                F=F,
                n_in_band=n_in,
            )
        )
    return m


def _run_scipy(
    name: str,
    system: Any,
    variant: str,
    vary: Sequence[str],
    starts: np.ndarray,
    robust: float | None = None,
) -> Method:
    from mountopt.bench.baseline import ScipyRedesign
    from mountopt.model.design import DesignSpace

    space = DesignSpace(system, vary=tuple(vary))
    base = ScipyRedesign(space, BAND, robust=robust)
    baseline = BASELINES[variant]
    m = Method(name, baseline.label, space.size, len(base.corners))
    for E0 in starts:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = getattr(base, baseline.method)(E0)
        clear, F, n_in, objective = _verify(space, r.E, baseline, robust)
        m.solves.append(
            solve_row(
                space,
                r.E,
                success=r.success and clear,
                time_s=r.solve_time_s,
                evaluations=r.evaluations,
                iterations=r.iterations,
                objective=objective,
                F=F,
                n_in_band=n_in,
            )
        )
    return m


def _starts(system: Any, vary: Sequence[str], n: int, seed: int) -> np.ndarray:
    from mountopt.model.design import DesignSpace
    from mountopt.optimize.solver import start_points

    return start_points(DesignSpace(system, vary=tuple(vary)), n, seed)


def case_optimizer(
    name: str,
    variant: str,
    vary: Sequence[str],
    n_starts: int,
    seed: int,
    robust: float | None = None,
    extra: bool = False,
) -> list[Method]:
    from mountopt.io.problem_file import load_problem

    system = load_problem("v6_diesel")
    starts = _starts(system, vary, n_starts, seed)
    if robust:
        forms = (("corners", "16 corner eigenproblems"), ("interval", "exact interval form"))
        out = [
            _run_mountopt(
                name,
                system,
                variant,
                vary,
                starts,
                robust,
                method,
                label=f"mountopt (IPOPT, {what})",
            )
            for method, what in forms
        ]
    else:
        out = [_run_mountopt(name, system, variant, vary, starts)]
    if extra:
        out.append(
            _run_mountopt(
                name,
                system,
                variant,
                vary,
                starts,
                hessian="limited-memory",
                label="mountopt (IPOPT, L-BFGS Hessian)",
            )
        )
        # compiled: the first build compiles (its time is the build column); the solves
        # are timed on the cached library
        _run_mountopt(name, system, variant, vary, starts[:1], compile=True)
        out.append(
            _run_mountopt(
                name,
                system,
                variant,
                vary,
                starts,
                compile=True,
                label="mountopt (IPOPT, compiled NLP, cached)",
            )
        )
    out.append(_run_scipy(name, system, variant, vary, starts, robust))
    return out


def case_sweep(points: int) -> list[dict[str, Any]]:
    """Wall time serial and on all cores; and independent cold starts against continuation."""
    from mountopt.io.problem_file import load_problem
    from mountopt.studies.sweep import sweep

    system = load_problem("v6_diesel")
    rows = []
    cores = os.cpu_count() or 1
    runs = [(f"jobs={j}", {"jobs": j}) for j in sorted({1, cores})]
    runs.append(("jobs=1, continuation", {"jobs": 1, "continuation": True}))
    tables = {}
    for label, kw in runs:
        t0 = time.perf_counter()
        r = sweep(system, BAND, "weights", points=points, starts=1, progress=False, **kw)
        wall = time.perf_counter() - t0
        tables[label] = r.table
        ok = r.table["success"].astype(str).str.lower().eq("true")
        rows.append(
            {
                "case": f"5. {points}-point weighted-sum sweep",
                "method": label,
                "wall_time_s": wall,
                "success_rate": float(ok.mean()),
                "mean_P": float(r.table["P"].mean()),
                "median_iterations": float(r.table["iterations"].median()),
            }
        )
    cold, warm = tables["jobs=1"], tables["jobs=1, continuation"]
    worse = int((warm["P"].to_numpy() > cold["P"].to_numpy() * (1 + 1e-6) + 1e-12).sum())
    rows[-1]["points_worse_than_cold"] = worse
    return rows


def case_throughput(batch: int) -> list[dict[str, Any]]:
    from mountopt.analysis.batch import frequencies_batch
    from mountopt.analysis.modal import natural_frequencies
    from mountopt.io.problem_file import load_problem

    system = load_problem("v6_diesel")
    n_one = 2000
    t0 = time.perf_counter()
    for _ in range(n_one):
        natural_frequencies(system)
    one = n_one / (time.perf_counter() - t0)
    rng = np.random.default_rng(0)
    rates = system.rates[None] * rng.uniform(0.8, 1.2, size=(batch, 4, 3))
    positions = system.positions[None] + rng.uniform(-0.01, 0.01, size=(batch, 4, 3))
    angles = system.orientations[None] + rng.uniform(-10, 10, size=(batch, 4, 3))
    t0 = time.perf_counter()
    f = frequencies_batch(system, positions, rates, angles)
    batched = batch / (time.perf_counter() - t0)
    check = natural_frequencies(
        system.with_design(positions=positions[-1], rates=rates[-1], orientations=angles[-1])
    )
    agree = bool(np.allclose(f[-1], check, rtol=1e-10))
    return [
        {
            "case": "6. analysis throughput",
            "method": "one design (assembly + eigh)",
            "designs_per_s": one,
            "agrees": True,
        },
        {
            "case": "6. analysis throughput",
            "method": f"batch of {batch} (vectorised assembly + eigvalsh)",
            "designs_per_s": batched,
            "agrees": agree,
        },
    ]


def case_response(points: int) -> list[dict[str, Any]]:
    """Forced response throughput: frequency points per second with every mount's force."""
    from mountopt.analysis.response import frequency_response
    from mountopt.io.problem_file import load_problem
    from mountopt.model.dynamic_stiffness import deflection_maps, effective_rates

    system = load_problem("v6_diesel_idle")
    lo, hi = 5.0, 25.0
    mass = system.mass_matrix()
    maps = np.array(deflection_maps(system.positions, system.orientations, system.body.cg))
    q = system.excitations[0].load_vector(system.body.cg)
    n_loop = 2000
    f_loop = np.linspace(lo, hi, n_loop)
    t0 = time.perf_counter()
    loop_rss = np.empty(n_loop)
    for i, f in enumerate(f_loop):  # what one writes without batching: one solve per point
        keff = effective_rates(system, [f])[0]
        k = np.einsum("na,naj,nak->jk", keff, maps, maps)
        x = np.linalg.solve(k - (2 * np.pi * f) ** 2 * mass, q)
        loop_rss[i] = np.sqrt(np.sum(np.abs(keff * np.einsum("naj,j->na", maps, x)) ** 2))
    loop = n_loop / (time.perf_counter() - t0)
    rows = [
        {
            "case": "8. forced response throughput",
            "method": "per-point numpy loop (assembly, solve, mount forces)",
            "points": n_loop,
            "points_per_s": loop,
            "agrees": True,
        }
    ]
    for method, n in (("direct", points // 5), ("modal", points)):
        t0 = time.perf_counter()
        r = frequency_response(system, frequency_hz=(lo, hi), points=n, method=method)
        rss = r.rss_mount_force_n
        rate = n / (time.perf_counter() - t0)
        check = np.interp(f_loop, r.values, rss)  # on the loop's grid (the batch is finer)
        exact = frequency_response(
            system, frequency_hz=(lo, hi), values=f_loop, method=method
        ).rss_mount_force_n
        agree = bool(np.allclose(exact, loop_rss, rtol=1e-9)) and bool(
            np.allclose(check, loop_rss, rtol=1e-3)
        )
        label = {"direct": "batched complex solve", "modal": "batched state-space expansion"}
        rows.append(
            {
                "case": "8. forced response throughput",
                "method": f"{label[method]}, {n} points, mount forces",
                "points": n,
                "points_per_s": rate,
                "agrees": agree,
            }
        )
    return rows


def case_force(
    n_starts: int, seed: int, forms: Sequence[str] = ("modal", "lifted", "symbolic")
) -> list[Method]:
    """9: the force redesign (peak RSS mount force over idle, S limited to the clear-band
    redesign's), mountopt's response forms against SLSQP with finite differences, from the
    same starts; every answer checked on the fine grid."""
    from mountopt.bench.baseline import ScipyForceRedesign
    from mountopt.io.problem_file import load_problem
    from mountopt.optimize.problem import RedesignProblem
    from mountopt.optimize.response_block import measure_values, statistic_of
    from mountopt.optimize.solver import Redesign, SolverOptions, start_points

    idle = load_problem("v6_diesel_idle")
    clear = Redesign(RedesignProblem(idle, BAND, variant="clear-band")).solve(starts=5)
    limit = float(np.sum(clear.E**2))
    problem = RedesignProblem(idle, variant="force", max_size=limit)
    starts = start_points(problem.space, n_starts, seed)
    settings = problem.response_settings()
    name = f"9. force redesign, peak RSS over idle, S <= {limit:.3f}"

    def fine_peak(E: np.ndarray) -> float:
        from mountopt.optimize.check import CheckedDesign

        d = CheckedDesign(problem.space, E, settings)
        r = d.response(settings)
        return statistic_of(measure_values(r, settings), r.values, "peak")

    def in_band(E: np.ndarray) -> int:
        from mountopt.analysis.modal import natural_frequencies
        from mountopt.optimize.penalties import count_in_band

        return int(count_in_band(natural_frequencies(problem.space.system_at(E)), *BAND))

    out = []
    for form in forms:
        t0 = time.perf_counter()
        redesign = Redesign(problem, options=SolverOptions(response_form=form))
        build = time.perf_counter() - t0
        m = Method(
            name, f"mountopt (IPOPT, {form} response)", problem.space.size, 1, build_time_s=build
        )
        for E0 in starts:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = redesign.solve(start_designs=E0[None], raise_on_failure=False)
            row = r.starts.iloc[0]
            ok = bool(r.success and float(np.sum(r.E**2)) <= limit * (1 + 1e-6))
            m.solves.append(
                {
                    "success": ok,
                    # everything the user waits for: IPOPT, the fine-grid checks, refinements
                    "time_s": r.stats.total_time_s,
                    "evaluations": int(row["evaluations"]),
                    "iterations": int(r.starts["iterations"].sum()),
                    "objective": fine_peak(r.E),
                    "F": 0.0,
                    "n_in_band": in_band(r.E),
                    **_largest(problem.space, r.E),
                }
            )
        out.append(m)
    base = ScipyForceRedesign(problem)
    m = Method(name, "scipy SLSQP, finite differences", problem.space.size + 1, 1)
    for E0 in starts:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = base.solve(E0)
        ok = bool(r.success and float(r.E @ r.E) <= limit * (1 + 1e-6))
        m.solves.append(
            {
                "success": ok,
                "time_s": r.solve_time_s,
                "evaluations": r.evaluations,
                "iterations": r.iterations,
                "objective": fine_peak(r.E),
                "F": 0.0,
                "n_in_band": in_band(r.E),
                **_largest(problem.space, r.E),
            }
        )
    out.append(m)
    return out


#: The scipy script runs on one BLAS thread: threads only slow its 6x6 eigh (and make it
#: noisier), so one thread is the fair baseline.
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _user_env() -> dict[str, str]:
    """The environment of a timed process as a user's shell has it: warnings off, and
    Python's bytecode cache on (an installed package has its .pyc files; a shell or CI that
    sets PYTHONDONTWRITEBYTECODE would time the compiling of every module at each start)."""
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _timed(cmd: Sequence[str], env: Mapping[str, str], cwd: Any = None) -> tuple[float, str]:
    """Wall time (launch to exit) and standard output of one process."""
    import subprocess

    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=dict(env), check=False, cwd=cwd)
    return time.perf_counter() - t0, proc.stdout


def _spread(values: Sequence[float]) -> str:
    return f"{min(values):.2f}-{max(values):.2f}"


def case_process(n_starts: int, seed: int, rounds: int = 3) -> list[dict[str, Any]]:
    """10: what the user waits for: whole processes, mountopt's CLI against a plain scipy
    script (numpy + scipy, SLSQP with finite differences, one BLAS thread), same starts,
    each timed from launch to exit; ``rounds`` paired rounds (each runs every command once,
    back to back), the median and the spread of each, and the median of the rounds' ratios."""
    import json
    import tempfile
    from pathlib import Path

    from mountopt.bench.baseline import SCIPY_SCRIPT
    from mountopt.io.problem_file import load_problem
    from mountopt.optimize.parallel import cores

    system = load_problem("v6_diesel")
    starts = _starts(system, ("position", "stiffness", "orientation"), n_starts, seed)
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "v6.json"
        data.write_text(
            json.dumps(
                {
                    "mass": system.mass_matrix().tolist(),
                    "cg": list(system.body.cg),
                    "positions": system.positions.tolist(),
                    "rates": system.rates.tolist(),
                    "angles": system.orientations.tolist(),
                    "band": list(BAND),
                    "starts": starts.tolist(),
                }
            )
        )
        script = Path(tmp) / "scipy_redesign.py"
        script.write_text(SCIPY_SCRIPT)
        base = [sys.executable, "-m", "mountopt", "optimize", "v6_diesel", "--band", "9", "13.5"]
        base += [
            "--variant",
            "clear-band",
            "--starts",
            str(n_starts),
            "--seed",
            str(seed),
            "--json",
        ]
        env = _user_env()
        runs = [
            (
                "scipy script (SLSQP, finite differences, one BLAS thread)",
                [sys.executable, str(script), str(data)],
                {**env, **ONE_THREAD},
            ),
            ("mountopt optimize --jobs 1", [*base, "--jobs", "1"], env),
            (f"mountopt optimize (--jobs {cores()}, the default)", base, env),
            (f"mountopt optimize --compile (cached, --jobs {cores()})", [*base, "--compile"], env),
        ]
        _timed(runs[-1][1], env, tmp)  # warm the cache
        walls: dict[str, list[float]] = {label: [] for label, _, _ in runs}
        best: dict[str, float] = {}
        for _ in range(rounds):
            for label, cmd, run_env in runs:
                wall, stdout = _timed(cmd, run_env, tmp)
                walls[label].append(wall)
                try:
                    out = json.loads(stdout)
                    best[label] = (
                        out["best"] if "best" in out else float(np.sum(np.square(out["E"])))
                    )
                except (ValueError, KeyError):
                    best[label] = math.nan
    scipy_walls = walls[runs[0][0]]
    rows = []
    for label, _, _ in runs:
        ratios = [b / a for a, b in zip(walls[label], scipy_walls, strict=True)]
        rows.append(
            {
                "case": f"10. whole process, {n_starts} starts",
                "method": label,
                "rounds": rounds,
                "wall_time_s": float(np.median(walls[label])),
                "wall_spread_s": _spread(walls[label]),
                "speedup_vs_scipy": float(np.median(ratios)),
                "speedup_spread": f"{min(ratios):.1f}-{max(ratios):.1f}x",
                "best_objective": best.get(label, math.nan),
            }
        )
    return rows


def case_commands(repeats: int, force_starts: int, jobs_starts: int) -> list[dict[str, Any]]:
    """15: single commands as a user starts them, each its own process, ``repeats`` times
    back to back (median and spread): the interpreter with numpy and CasADi (the floor), the
    modal analysis, a one-start redesign, the force redesign, and a multistart with one and
    with two workers (paired, each round both)."""
    env = _user_env()
    mo = [sys.executable, "-m", "mountopt"]
    clear = ["optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "clear-band"]
    force = ["optimize", "v6_diesel_idle", "--variant", "force", "--max-size", "3.976"]
    many = [*mo, *clear, "--starts", str(jobs_starts), "--json"]
    runs = [
        (
            'python -c "import numpy, casadi" (the floor)',
            [sys.executable, "-c", "import numpy, casadi"],
        ),
        ("mountopt analyze v6_diesel", [*mo, "analyze", "v6_diesel"]),
        ("mountopt optimize v6_diesel ... --starts 1", [*mo, *clear, "--starts", "1"]),
        (
            f"mountopt optimize v6_diesel_idle --variant force ... --starts {force_starts}",
            [*mo, *force, "--starts", str(force_starts)],
        ),
        (f"mountopt optimize ... --starts {jobs_starts} --jobs 1", [*many, "--jobs", "1"]),
        (f"mountopt optimize ... --starts {jobs_starts} --jobs 2", [*many, "--jobs", "2"]),
    ]
    _timed(runs[2][1], env)  # imports and caches warm, as for a user's second command
    walls: dict[str, list[float]] = {label: [] for label, _ in runs}
    for _ in range(repeats):
        for label, cmd in runs:
            walls[label].append(_timed(cmd, env)[0])
    rows = []
    one, two = runs[-2][0], runs[-1][0]
    for label, _ in runs:
        ratio = ""
        if label == two:
            r = [a / b for a, b in zip(walls[one], walls[two], strict=True)]
            ratio = f"{np.median(r):.2f}x ({min(r):.2f}-{max(r):.2f}) vs --jobs 1"
        rows.append(
            {
                "case": "18. whole process, one command",
                "method": label,
                "runs": repeats,
                "wall_time_s": float(np.median(walls[label])),
                "wall_spread_s": _spread(walls[label]),
                "ratio": ratio,
            }
        )
    return rows


def _ring(n: int) -> Any:
    """A synthetic machine on ``n`` mounts around it (rates scaled so the modes stay put)."""
    from mountopt.model.system import Body, Mount, MountSystem

    mounts = []
    for i in range(n):
        a = 2 * math.pi * i / n
        r = 0.4 + 0.05 * (i % 3)
        rates = tuple(np.array([2e5, 8e4, 6e4]) * 4 / n)
        where = (r * math.cos(a), 0.7 * r * math.sin(a), -0.2 - 0.03 * (i % 2))
        mounts.append(Mount(str(i + 1), where, rates, (0.0, -60.0 + 10 * (i % 4), math.degrees(a))))
    body = Body(300.0, [[20, 0.5, 0], [0.5, 25, 1], [0, 1, 30]])
    return MountSystem(body, tuple(mounts), name=f"ring{n}")


def case_build(quick: bool) -> list[dict[str, Any]]:
    """11: NLP build time against the size of the problem (all groups, clear-band), and the
    force NLP against its operating grid."""
    from mountopt.io.problem_file import load_problem
    from mountopt.optimize.solver import Redesign

    rows = []
    for n in (4, 32) if quick else (4, 16, 32, 100, 300):
        system = _ring(n)
        t0 = time.perf_counter()
        r = Redesign(system, "clear-band", compile=False)
        rows.append(
            {
                "case": "11. NLP build",
                "what": f"{n} mounts, all groups",
                "variables": r.nlp.n_variables,
                "build_time_s": time.perf_counter() - t0,
            }
        )
    idle = load_problem("v6_diesel_idle")
    for points in (11, 21) if quick else (11, 21, 41, 81):
        t0 = time.perf_counter()
        r = Redesign(idle, "force", max_size=4.0, grid_points=points, compile=False)
        rows.append(
            {
                "case": "11. NLP build",
                "what": f"force NLP, {points} grid points",
                "variables": r.nlp.n_variables,
                "build_time_s": time.perf_counter() - t0,
            }
        )
    return rows


def case_tail(seeds: int, n_starts: int) -> list[dict[str, Any]]:
    """12: the iteration cap: converged starts' iterations, and the best objective of each
    seed's multistart with the cap (200) and without it (IPOPT at 3000)."""
    from mountopt.io.problem_file import load_problem
    from mountopt.optimize.solver import DEFAULT_MAX_ITER, Redesign

    system = load_problem("v6_diesel")
    rows = []
    for variant in ("clear-band", "penalty"):
        capped = Redesign(system, variant, compile=False)
        free = Redesign(system, variant, max_iter=3000, compile=False)
        worst, lost, n_capped, iters, share = 0.0, 0, 0, [], []
        for seed in range(seeds):
            a = capped.solve(BAND, starts=n_starts, seed=seed, raise_on_failure=False)
            b = free.solve(BAND, starts=n_starts, seed=seed, raise_on_failure=False)
            worst = max(
                worst,
                abs(a.penalties.objective - b.penalties.objective)
                / max(abs(b.penalties.objective), 1e-12),
            )
            ok_b = b.starts["success"]
            lost += int((ok_b & ~a.starts["success"]).sum())
            n_capped += int((a.starts["iterations"] >= DEFAULT_MAX_ITER).sum())
            iters += b.starts.loc[ok_b, "iterations"].tolist()
            t = b.starts["solve_time_s"]
            share.append(float(t[b.starts["iterations"] > DEFAULT_MAX_ITER].sum() / t.sum()))
        rows.append(
            {
                "case": f"12. iteration cap, {seeds} seeds x {n_starts} starts",
                "method": variant,
                "max_iterations_converged": int(max(iters)) if iters else 0,
                "p99_iterations_converged": float(np.percentile(iters, 99)) if iters else 0.0,
                "starts_capped": n_capped,
                "converged_starts_lost": lost,
                "time_share_beyond_cap": float(np.mean(share)),
                "best_objective_change": worst,
            }
        )
    return rows


def three_mount_problem() -> Any:
    """13's problem: the three-mount engine, rates +-50 % and positions in their boxes,
    shares >= 85 %, modes 2 Hz apart, all below 30 Hz, the idle band clear."""
    from mountopt.criteria import FrequencyRange, MinEnergyShare, MinSeparation
    from mountopt.io.problem_file import load_problem
    from mountopt.optimize.problem import RedesignProblem

    return RedesignProblem(
        load_problem("three_mount_engine"),
        (18.75, 22.5),
        variant="clear-band",
        vary=("position", "rates"),
        bounds={"rates": 0.5},
        constraints=(MinEnergyShare(85), MinSeparation(2.0), FrequencyRange(0.0, 30.0)),
    )


def case_de(n_starts: int, n_de: int, seed: int, de_iterations: int = 300) -> list[Method]:
    """13: the three-mount engine against differential evolution (the peer tools' method)."""
    from mountopt.bench.baseline import ScipyDERedesign
    from mountopt.optimize.check import CheckedDesign
    from mountopt.optimize.parameters import ParameterValues
    from mountopt.optimize.solver import Redesign

    problem = three_mount_problem()
    name = "13. three-mount engine, rates, boxes, shares >= 85 %, 2 Hz, < 30 Hz"
    values = problem.parameter_values()

    def verified(E: np.ndarray) -> tuple[bool, int]:
        d = CheckedDesign(problem.space, E)
        bad = [c for c in problem.criteria if c.check(d, ParameterValues(values))]
        inside = (problem.space.lower - 1e-9 <= E).all() and (problem.space.upper + 1e-9 >= E).all()
        f = d.frequencies_hz
        return (not bad and bool(inside)), int(((f > 18.75) & (f < 22.5)).sum())

    t0 = time.perf_counter()
    redesign = Redesign(problem, compile=False)
    m = Method(
        name,
        "mountopt (IPOPT, exact derivatives), one multistart",
        problem.space.size,
        1,
        build_time_s=time.perf_counter() - t0,
    )
    for k in range(n_de):  # one multistart of n_starts per DE run, seeds alike
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = redesign.solve(starts=n_starts, seed=seed + k, raise_on_failure=False)
        ok, n_in = verified(r.E)
        m.solves.append(
            {
                "success": bool(r.success and ok),
                "time_s": r.stats.total_time_s,
                "evaluations": int(r.starts["evaluations"].sum()),
                "iterations": int(r.starts["iterations"].sum()),
                "objective": float(r.E @ r.E),
                "F": 0.0,
                "n_in_band": n_in,
                **_largest(problem.space, r.E),
            }
        )
    out = [m]
    de = ScipyDERedesign(problem)
    m = Method(name, "scipy differential evolution (with polish)", problem.space.size, 1)
    for k in range(n_de):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = de.solve(seed + k, maxiter=de_iterations)
        ok, n_in = verified(r.E)
        m.solves.append(
            {
                "success": bool(ok),
                "time_s": r.solve_time_s,
                "evaluations": r.evaluations,
                "iterations": r.iterations,
                "objective": float(r.E @ r.E),
                "F": 0.0,
                "n_in_band": n_in,
                **_largest(problem.space, r.E),
            }
        )
    out.append(m)
    return out


@dataclass(frozen=True)
class Case:
    """One benchmark case: its function, its arguments in a quick and a full run, and the
    part of the results its rows go to (``optimizers``: :class:`Method` rows)."""

    key: str
    title: str  # what the log says while it runs
    part: str
    run: Callable[..., list[Any]]
    quick: Mapping[str, Any]
    full: Mapping[str, Any]
    seeded: bool = True  # takes the run's seed
    #: other case keys that select this case, each switching on an argument (case 7: the
    #: Hessian and compiled forms of case 2)
    also: Mapping[str, str] = field(default_factory=dict)

    def selected(self, cases: Sequence[str]) -> bool:
        return self.key in cases or any(k in cases for k in self.also)

    def arguments(self, quick: bool, seed: int, cases: Sequence[str]) -> dict[str, Any]:
        kw = dict(self.quick if quick else self.full)
        kw.update({arg: key in cases for key, arg in self.also.items()})
        return {**kw, "seed": seed} if self.seeded else kw


def _optimizer_case(
    key: str,
    title: str,
    name: str,
    variant: str,
    vary: Sequence[str],
    *,
    quick_starts: int = 3,
    also: Mapping[str, str] | None = None,
    **kw: Any,
) -> Case:
    """A case of :func:`case_optimizer`: 20 starts, ``quick_starts`` in a quick run."""
    common = {"name": name, "variant": variant, "vary": list(vary), **kw}
    quick, full = {**common, "n_starts": quick_starts}, {**common, "n_starts": 20}
    return Case(key, title, "optimizers", case_optimizer, quick, full, also=dict(also or {}))


#: Every case, in the order a run takes them.
CASES: Registry[Case] = Registry("benchmark case")
for _case in (
    _optimizer_case(
        "1",
        "clear-band, orientation only",
        "1. clear-band, orientation only",
        "clear-band",
        ["orientation"],
    ),
    _optimizer_case(
        "2",
        "clear-band, all groups",
        "2. clear-band, all groups",
        "clear-band",
        ALL_GROUPS,
        also={"7": "extra"},
    ),
    _optimizer_case(
        "3",
        "the paper's penalty, all groups",
        "3. penalty (paper), all groups",
        "penalty",
        ALL_GROUPS,
    ),
    _optimizer_case(
        "4",
        "robust clear-band, +-10 % stiffness",
        "4. robust clear-band +-10 % stiffness, all groups",
        "clear-band",
        ALL_GROUPS,
        robust=0.10,
        quick_starts=2,
    ),
    # the symbolic form's build takes ~25 s: the full run measures it, --quick does not
    Case(
        "9",
        "force redesign",
        "optimizers",
        case_force,
        {"n_starts": 2, "forms": ("modal", "lifted")},
        {"n_starts": 10, "forms": ("modal", "lifted", "symbolic")},
    ),
    # --quick cuts DE to 20 generations (~10 s): the full run gives it 300
    Case(
        "13",
        "three-mount engine against differential evolution",
        "optimizers",
        case_de,
        {"n_starts": 10, "n_de": 1, "de_iterations": 20},
        {"n_starts": 10, "n_de": 5, "de_iterations": 300},
    ),
    Case("5", "sweep", "sweep", case_sweep, {"points": 10}, {"points": 50}, seeded=False),
    Case(
        "6",
        "analysis throughput",
        "throughput",
        case_throughput,
        {"batch": 20_000},
        {"batch": 100_000},
        seeded=False,
    ),
    Case(
        "8",
        "forced response throughput",
        "response",
        case_response,
        {"points": 100_000},
        {"points": 1_000_000},
        seeded=False,
    ),
    Case(
        "10",
        "whole process",
        "process",
        case_process,
        {"n_starts": 10, "rounds": 1},
        {"n_starts": 100, "rounds": 3},
    ),
    Case("11", "NLP build", "build", case_build, {"quick": True}, {"quick": False}, seeded=False),
    Case(
        "12",
        "iteration cap",
        "tail",
        case_tail,
        {"seeds": 2, "n_starts": 20},
        {"seeds": 20, "n_starts": 100},
        seeded=False,
    ),
    # the web app in a browser, as its user waits for it (mountopt.bench.app_case)
    Case("14", "web app", "app", app_case.case_app, {"repeats": 1}, {"repeats": 3}, seeded=False),
    # model updating against scipy's least_squares (mountopt.bench.update_case)
    Case(
        "15",
        "model updating",
        "update",
        update_case.case_update,
        {"n_starts": 3},
        {"n_starts": 20},
    ),
    # the reliability redesign against the plain clear-band solve (mountopt.bench.reliability_case)
    Case(
        "16",
        "reliability-based redesign",
        "reliability",
        reliability_case.case_reliability,
        {"n_starts": 1, "repeats": 1},
        {"n_starts": 10, "repeats": 3},
    ),
    # catalogue parts: DE with integrality, relax-and-round (mountopt.bench.catalogue_case);
    # the free-angle runs take minutes: the full run only
    Case(
        "17",
        "catalogue selection against differential evolution and relax-and-round",
        "catalogue",
        catalogue_case.case_catalogue,
        {"n_de": 1, "de_iterations": 30, "catalogues": 1, "free": False, "genset": False},
        {"n_de": 5, "de_iterations": 300, "catalogues": 5, "free": True},
    ),
    Case(
        "18",
        "whole process, one command",
        "commands",
        case_commands,
        {"repeats": 1, "force_starts": 2, "jobs_starts": 40},
        {"repeats": 5, "force_starts": 10, "jobs_starts": 1000},
        seeded=False,
    ),
    # nonlinear mounts: lifted equilibria against a nested Newton (mountopt.bench.operating_case)
    Case(
        "19",
        "operating point",
        "optimizers",
        operating_case.case_operating,
        {"n_starts": 2},
        {"n_starts": 20},
    ),
):
    CASES.register(_case.key, _case)


def case_keys() -> tuple[str, ...]:
    """Every key ``--cases`` takes (the cases' and the keys that select one), in number order."""
    keys = {k for c in CASES.values() for k in (c.key, *c.also)}
    return tuple(sorted(keys, key=int))


def run_benchmark(
    quick: bool = False,
    cases: Sequence[str] | None = None,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
) -> dict[str, pd.DataFrame]:
    """Run the cases (default all); returns ``{"optimizers": ..., "sweep": ..., ...}``."""
    log = log or (lambda s: None)
    cases = case_keys() if cases is None else tuple(cases)
    methods: list[Method] = []
    out: dict[str, pd.DataFrame] = {"optimizers": pd.DataFrame()}
    for case in CASES.values():
        if not case.selected(cases):
            continue
        log(f"case {case.key}: {case.title}")
        rows = case.run(**case.arguments(quick, seed, cases))
        if case.part == "optimizers":
            methods += rows
        else:
            out[case.part] = pd.DataFrame(rows)
    opt = pd.DataFrame([m.row() for m in methods])
    if not opt.empty:
        opt["speedup_vs_baseline"] = np.nan
        for _, grp in opt.groupby("case"):
            base = grp[grp["method"].str.startswith("scipy")]["median_time_s"]
            if len(base):
                opt.loc[grp.index, "speedup_vs_baseline"] = (
                    float(base.iloc[0]) / grp["median_time_s"]
                )
    out["optimizers"] = opt
    return out


@dataclass(frozen=True)
class Part:
    """One part of the results and its markdown table: ``columns`` are ``(heading, key,
    format)``; ``prepare`` turns the part's records into the table's rows (derived keys),
    ``notes`` gives lines after the table."""

    name: str
    columns: tuple[tuple[str, str, str], ...]
    prepare: Callable[[list[dict[str, Any]]], list[dict[str, Any]]] = lambda rows: rows
    notes: Callable[[list[dict[str, Any]]], list[str]] = lambda rows: []


def _optimizer_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for r in records:
        r["success_pct"] = 100 * r["success_rate"]
        r["median_ms"], r["max_ms"] = 1e3 * r["median_time_s"], 1e3 * r["max_time_s"]
        r["mean_ms"], r["p95_ms"] = 1e3 * r["mean_time_s"], 1e3 * r["p95_time_s"]
        r["changes"] = (
            f"{r['max_change_position_mm']:.1f}, {r['max_change_stiffness_pct']:.1f}, "
            f"{r['max_change_orientation_deg']:.1f}"
        )
        rows.append(r)
    return rows


def _build_notes(rows: list[dict[str, Any]]) -> list[str]:
    builds = [
        f"case {r['case'].split('.')[0]} {r['method']}: {1e3 * r['build_time_s']:.0f} ms"
        for r in rows
        if r["build_time_s"] > 0
    ]
    if not builds:
        return []
    return ["", "mountopt builds each NLP once (not in the times above): " + "; ".join(builds)]


def _sweep_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for r in records:
        worse = r.get("points_worse_than_cold")
        worse = "-" if worse is None or pd.isna(worse) else int(worse)
        rows.append({**r, "success_pct": 100 * r["success_rate"], "worse": worse})
    return rows


def _response_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    base = float(records[0]["points_per_s"])
    return [{**r, "ratio": r["points_per_s"] / base} for r in records]


#: The parts of the results, in the order the markdown shows them.
PARTS: Registry[Part] = Registry("benchmark part")
for _part in (
    Part(
        "optimizers",
        (
            ("case", "case", "{}"),
            ("method", "method", "{}"),
            ("vars", "variables", "{}"),
            ("eig. problems", "eigenproblems", "{}"),
            ("success", "success_pct", "{:.0f} %"),
            ("median ms/solve", "median_ms", "{:.1f}"),
            ("mean ms", "mean_ms", "{:.1f}"),
            ("p95 ms", "p95_ms", "{:.1f}"),
            ("all starts (s)", "total_time_s", "{:.2f}"),
            ("speed-up", "speedup_vs_baseline", "{:.1f}x"),
            ("median evals", "median_evaluations", "{:.0f}"),
            ("median iters", "median_iterations", "{:.0f}"),
            ("best objective", "best_objective", "{:.4g}"),
            ("median objective", "median_objective", "{:.4g}"),
            ("largest change (mm, %, deg)", "changes", "{}"),
            ("in band (best)", "best_n_in_band", "{}"),
        ),
        _optimizer_rows,
        _build_notes,
    ),
    Part(
        "sweep",
        (
            ("case", "case", "{}"),
            ("run", "method", "{}"),
            ("wall time (s)", "wall_time_s", "{:.2f}"),
            ("success", "success_pct", "{:.0f} %"),
            ("median iterations", "median_iterations", "{:.0f}"),
            ("mean P", "mean_P", "{:.5g}"),
            ("points worse than cold starts", "worse", "{}"),
        ),
        _sweep_rows,
    ),
    Part(
        "throughput",
        (
            ("case", "case", "{}"),
            ("what", "method", "{}"),
            ("designs per second", "designs_per_s", "{:,.0f}"),
        ),
    ),
    Part(
        "process",
        (
            ("case", "case", "{}"),
            ("run", "method", "{}"),
            ("rounds", "rounds", "{}"),
            ("median wall time (s)", "wall_time_s", "{:.2f}"),
            ("spread (s)", "wall_spread_s", "{}"),
            ("vs scipy script (median of rounds)", "speedup_vs_scipy", "{:.1f}x"),
            ("spread of the ratio", "speedup_spread", "{}"),
            ("best sum E^2", "best_objective", "{:.4g}"),
        ),
    ),
    Part(
        "commands",
        (
            ("case", "case", "{}"),
            ("command", "method", "{}"),
            ("runs", "runs", "{}"),
            ("median wall time (s)", "wall_time_s", "{:.2f}"),
            ("spread (s)", "wall_spread_s", "{}"),
            ("ratio", "ratio", "{}"),
        ),
    ),
    Part(
        "build",
        (
            ("case", "case", "{}"),
            ("problem", "what", "{}"),
            ("NLP variables", "variables", "{}"),
            ("build (s)", "build_time_s", "{:.2f}"),
        ),
    ),
    Part(
        "tail",
        (
            ("case", "case", "{}"),
            ("variant", "method", "{}"),
            ("most iterations of a converged start", "max_iterations_converged", "{}"),
            ("starts stopped at the cap", "starts_capped", "{}"),
            ("converged starts lost to the cap", "converged_starts_lost", "{}"),
            ("time beyond the cap, uncapped", "time_share_beyond_cap", "{:.1%}"),
            ("largest change of the best objective", "best_objective_change", "{:.1e}"),
        ),
    ),
    Part(
        "response",
        (
            ("case", "case", "{}"),
            ("what", "method", "{}"),
            ("frequency points per second", "points_per_s", "{:,.0f}"),
            ("vs loop", "ratio", "{:.0f}x"),
            ("agrees with the loop", "agrees", "{}"),
        ),
        _response_rows,
    ),
    Part(
        "app",
        (
            ("case", "case", "{}"),
            ("what", "what", "{}"),
            ("runs", "runs", "{}"),
            ("median (s)", "median", "{}"),
            ("mean (s)", "mean", "{}"),
            ("max (s)", "max", "{}"),
        ),
        app_case.table_rows,
        app_case.notes,
    ),
    Part(
        "update",
        (
            ("case", "case", "{}"),
            ("method", "method", "{}"),
            ("params", "parameters", "{}"),
            ("success", "success_pct", "{:.0f} %"),
            ("median ms/fit", "median_ms", "{:.1f}"),
            ("mean ms", "mean_ms", "{:.1f}"),
            ("all starts (s)", "total_time_s", "{:.2f}"),
            ("speed-up", "speedup", "{:.1f}x"),
            ("median evals", "median_evaluations", "{:.0f}"),
            ("best cost", "best_cost", "{:.6g}"),
            ("median cost", "median_cost", "{:.6g}"),
            ("residual (Hz RMS, eigh)", "residual_rms_hz", "{:.5f}"),
        ),
    ),
    Part(
        "reliability",
        (
            ("case", "case", "{}"),
            ("what", "what", "{}"),
            ("runs", "runs", "{}"),
            ("median (s)", "median_s", "{:.3f}"),
            ("mean (s)", "mean_s", "{:.3f}"),
            ("total (s)", "total_s", "{:.3f}"),
            ("CPU, median (s)", "cpu_s", "{:.3f}"),
            ("vs clear-band", "ratio_text", "{}"),
            ("result", "result", "{}"),
        ),
        reliability_case.table_rows,
        reliability_case.notes,
    ),
    Part(
        "catalogue",
        (
            ("case", "case", "{}"),
            ("method", "method", "{}"),
            ("runs", "runs", "{}"),
            ("feasible", "feasible", "{}"),
            ("optimal", "optimal", "{}"),
            ("best price", "price", "{}"),
            ("optimum (enumerated)", "optimum", "{}"),
            ("gap", "gap", "{}"),
            ("median time (s)", "time_s", "{:.2f}"),
            ("median nodes / evaluations", "evaluations", "{:,.0f}"),
            ("note", "note", "{}"),
        ),
        catalogue_case.table_rows,
        catalogue_case.notes,
    ),
):
    PARTS.register(_part.name, _part)


def _md_table(rows: list[dict[str, Any]], columns: Sequence[tuple[str, str, str]]) -> list[str]:
    head = "| " + " | ".join(c[0] for c in columns) + " |"
    rule = "|" + "---|" * len(columns)
    body = ["| " + " | ".join(fmt.format(r[key]) for _, key, fmt in columns) + " |" for r in rows]
    return [head, rule, *body]


def markdown(results: dict[str, pd.DataFrame]) -> str:
    """The results as markdown tables, one per part."""
    lines = [
        f"mountopt benchmark on {platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}",
        "",
    ]
    first = True
    for part in PARTS.values():
        df = results.get(part.name)
        if df is None or df.empty:
            continue
        rows = part.prepare(df.to_dict(orient="records"))
        lines += ([] if first else [""]) + _md_table(rows, part.columns) + part.notes(rows)
        first = False
    return "\n".join(lines)


def to_csv(results: dict[str, pd.DataFrame]) -> str:
    frames = []
    for part, df in results.items():
        if df is not None and not df.empty:
            frames.append(df.assign(part=part))
    buf = io.StringIO()
    pd.concat(frames, ignore_index=True).to_csv(buf, index=False)
    return buf.getvalue()


def main(argv: Sequence[str] | None = None, prog: str = "python -m mountopt.bench") -> int:
    from mountopt.errors import OneLineArgumentParser
    from mountopt.io.atomic import write_text_atomic

    p = OneLineArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    p.add_argument(
        "--quick", action="store_true", help="a reduced run (3 starts, small sweep and batch)"
    )
    p.add_argument(
        "--cases", nargs="+", default=None, choices=case_keys(), help="cases to run (default all)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the starts (default 0)")
    p.add_argument("--out", default=None, help="also write the results as CSV here")
    p.add_argument("--force", action="store_true", help="overwrite --out")
    args = p.parse_args(argv)
    from pathlib import Path

    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not args.force:
        print(f"{prog}: error: {out}: exists; pass --force to overwrite it", file=sys.stderr)
        return 2
    results = run_benchmark(
        args.quick, args.cases, args.seed, log=lambda s: print(s, file=sys.stderr)
    )
    print(markdown(results))
    if out is not None:
        write_text_atomic(out, to_csv(results), overwrite=True)
        print(f"\nwrote {out}", file=sys.stderr)
    return 0
