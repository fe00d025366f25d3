"""Performance features keep the answers: parallel starts, iteration caps, compiled NLPs,
the lifted stiffness of many-mount problems, a light start-up. (Speed itself is measured in
the benchmark, never here.)"""

import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest

import mountopt
from mountopt.optimize import Redesign

BAND = (9.0, 13.5)
TIMES = ["solve_time_s"]


def same_starts(a, b):
    cols = [c for c in a.starts.columns if c not in TIMES]
    pd.testing.assert_frame_equal(a.starts[cols], b.starts[cols])
    np.testing.assert_array_equal(a.E, b.E)


def test_parallel_starts_same_answer_and_table(v6):
    redesign = Redesign(v6, "clear-band", compile=False)
    serial = redesign.solve(BAND, starts=12, seed=3)
    two = redesign.solve(BAND, starts=12, seed=3, jobs=2)
    same_starts(serial, two)
    assert two.stats.n_starts == 12


def test_parallel_starts_with_criteria_and_spawned_workers(v6, monkeypatch):
    """Workers that cannot fork build the NLP again from the problem's text."""
    from mountopt.criteria import MinEnergyShare
    from mountopt.optimize import parallel

    redesign = Redesign(v6, "clear-band", constraints=[MinEnergyShare(70)], compile=False)
    serial = redesign.solve(BAND, starts=4, seed=1)
    monkeypatch.setattr(parallel, "start_method", lambda: "spawn")
    spawned = redesign.solve(BAND, starts=4, seed=1, jobs=2)
    same_starts(serial, spawned)


def test_cli_jobs(cli):
    args = [
        "optimize",
        "v6_diesel",
        "--band",
        "9",
        "13.5",
        "--variant",
        "clear-band",
        "--starts",
        "6",
        "--json",
    ]
    one = json.loads(cli(*args, "--jobs", "1").out)
    two = json.loads(cli(*args, "--jobs", "2").out)
    assert one["E"] == two["E"]
    strip = [{k: v for k, v in s.items() if k not in TIMES} for s in one["starts"]]
    assert strip == [{k: v for k, v in s.items() if k not in TIMES} for s in two["starts"]]


def test_capped_starts_are_reported_not_lost(v6):
    r = Redesign(v6, "clear-band", max_iter=5, compile=False).solve(
        BAND, starts=4, raise_on_failure=False
    )
    capped = r.starts["status"] == "iteration_limit"
    assert capped.any()
    assert not r.starts.loc[capped, "success"].any()
    assert "stopped at the cap (5 iterations" in r.message


def test_default_cap_keeps_every_converged_start(v6):
    """The cap (200) against IPOPT's own (3000): same statuses, same best answer."""
    capped = Redesign(v6, "penalty", compile=False).solve(BAND, starts=30, seed=11)
    free = Redesign(v6, "penalty", max_iter=3000, compile=False).solve(BAND, starts=30, seed=11)
    assert capped.starts["success"].tolist() == free.starts["success"].tolist()
    assert capped.penalties.objective == pytest.approx(free.penalties.objective, rel=1e-12)


@pytest.mark.slow
def test_compiled_nlp_same_answer_and_cache_shared_by_processes(v6, tmp_path, monkeypatch):
    from mountopt.optimize.compiled import compiler

    if compiler() is None:
        pytest.fail("no C compiler on this machine: .ci/run installs gcc")
    monkeypatch.setenv("MOUNTOPT_CACHE", str(tmp_path))
    vm = Redesign(v6, "clear-band", compile=False).solve(BAND, starts=3)

    def refuse(path):  # issue 29: a build in os.chdir lost another thread's relative writes
        raise AssertionError(f"os.chdir({path!r}) during a build")

    here = os.getcwd()
    with monkeypatch.context() as m:
        m.setattr(os, "chdir", refuse)
        compiled = Redesign(v6, "clear-band", compile=True)
    assert compiled.nlp.compiled and os.getcwd() == here
    assert len(list(tmp_path.glob("nlp-*.so"))) == 1
    r = compiled.solve(BAND, starts=3)
    np.testing.assert_allclose(r.E, vm.E, atol=1e-7)
    assert r.status == vm.status
    # another process finds the library in the cache without being asked to compile
    code = (
        "import mountopt; from mountopt.optimize import Redesign; "
        "r = Redesign(mountopt.load_problem('v6_diesel'), 'clear-band'); print(r.nlp.compiled)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"


def test_no_compiler_falls_back_with_a_warning(v6, tmp_path, monkeypatch):
    from mountopt.optimize import compiled

    monkeypatch.setenv("MOUNTOPT_CACHE", str(tmp_path))
    monkeypatch.setattr(compiled, "compiler", lambda: None)
    with pytest.warns(compiled.CompileWarning, match="no C compiler"):
        r = Redesign(v6, "clear-band", compile=True)
    assert not r.nlp.compiled
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert r.solve(BAND).success


def test_lifted_stiffness_for_many_mounts_same_optimum(monkeypatch):
    """Above LIFT_MOUNTS the stiffness is lifted into the NLP: the same optimum."""
    from mountopt.bench.runner import _ring
    from mountopt.optimize import nlp

    system = _ring(10)
    f = mountopt.natural_frequencies(system)
    band = (0.5 * (f[2] + f[3]) - 0.3, 0.5 * (f[2] + f[3]) + 0.3)
    lifted = Redesign(system, "clear-band", compile=False)
    assert lifted.nlp.n_variables == lifted.space.size + 42 + 21
    monkeypatch.setattr(nlp, "LIFT_MOUNTS", 100)
    direct = Redesign(system, "clear-band", compile=False)
    assert direct.nlp.n_variables == direct.space.size + 42
    a, b = lifted.solve(band, starts=3), direct.solve(band, starts=3)
    assert a.success and b.success
    assert a.penalties.objective == pytest.approx(b.penalties.objective, rel=1e-6)


def _modules_after(argv: list[str], which: str) -> str:
    """Run ``mountopt ARGV`` in a fresh interpreter (it must exit 0), then print there
    ``sorted(m for m in sys.modules if WHICH)``: what the command imported."""
    code = (
        "import contextlib, io, runpy, sys\n"
        f"sys.argv = ['mountopt', *{argv!r}]\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        runpy.run_module('mountopt', run_name='__main__')\n"
        "    except SystemExit as e:\n"
        "        assert not e.code, e.code\n"
        f"print(sorted(m for m in sys.modules if {which}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_analyze_does_not_import_the_optimiser():
    # analyze needs neither the solver nor a redesign problem (0.2 s of imports): neither
    # the trust list of --user-module nor a flag parser in mountopt.optimize brings them
    which = (
        "m.startswith('mountopt.optimize.') and m.rpartition('.')[2] in "
        "('problem', 'solver', 'nlp', 'result')"
    )
    assert _modules_after(["analyze", "v6_diesel", "--samples", "200"], which) == "[]"


def test_start_up_imports_only_what_the_command_needs():
    code = (
        "import sys, mountopt.cli as c; c.build_parser(); "
        "print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'casadi') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    version = subprocess.run(
        [sys.executable, "-m", "mountopt", "--version"], capture_output=True, text=True
    )
    assert version.returncode == 0 and version.stdout.startswith("mountopt ")


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["analyze", "v6_diesel", "--samples", "2000"], ["casadi", "numpy"]),
        (["analyze", "v6_diesel", "--samples", "2000", "--json"], ["casadi", "numpy"]),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--starts", "1"], ["casadi", "numpy"]),
        (
            ["optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "clear-band", "--json"],
            ["casadi", "numpy"],
        ),
        # the force redesign: the response's tables make DataFrames only when asked
        (
            [
                "optimize",
                "v6_diesel_idle",
                "--variant",
                "force",
                "--max-size",
                "3.976",
                "--starts",
                "1",
            ],
            ["casadi", "numpy"],
        ),
        # force-deflection curves: scipy for their PCHIP (only then), still no pandas
        (["analyze", "transverse_progressive", "--samples", "2000"], ["casadi", "numpy", "scipy"]),
        (["analyze", "transverse_progressive", "--json"], ["casadi", "numpy", "scipy"]),
        # the reliability paths: the probability in analyze, the reliability redesign (a
        # length or an angle with its unit is parsed without pint, which imports scipy)
        (
            [
                "analyze",
                "v6_diesel",
                "--tolerance",
                "stiffness=5",
                "position=1mm",
                "--band",
                "9",
                "13.5",
            ],
            ["casadi", "numpy"],
        ),
        (
            [
                "optimize",
                "v6_diesel",
                "--band",
                "9",
                "13.5",
                "--variant",
                "reliability",
                "--reliability",
                "90",
                "--tolerance",
                "stiffness=5",
                "orientation=1deg",
                "--json",
            ],
            ["casadi", "numpy"],
        ),
    ],
)
def test_commands_import_neither_pandas_nor_scipy(argv, expected):
    # analyze and optimize print from arrays and rows: pandas (0.3-0.5 s) and scipy.linalg
    # (0.3 s) are imported only where a table or a scipy routine is asked for
    assert _modules_after(argv, "m in ('numpy', 'pandas', 'scipy', 'casadi')") == str(expected)
