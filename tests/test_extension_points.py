"""The extension points of issue 20: a variant, a criterion's flag, a sweep kind and a
benchmark case are each an entry in a registry; the result's facts are computed once and
every front end (``--json``, the text, the HTML report) says the same thing.

The variant and the criterion here are written outside the package (tests/user_*.py) and
plug in without touching it."""

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import mountopt
from mountopt.errors import DesignError
from mountopt.optimize import Redesign, RedesignProblem, optimize
from mountopt.optimize.variants import VARIANTS

TESTS = Path(__file__).resolve().parent
BAND = (9.0, 13.5)


@pytest.fixture
def user_variant(monkeypatch):
    """tests/user_variants.py, imported (which registers target-mode) and forgotten after."""
    monkeypatch.syspath_prepend(str(TESTS))
    import user_variants

    yield user_variants
    VARIANTS.unregister("target-mode")
    sys.modules.pop("user_variants", None)


def _mode(system, k):
    return mountopt.natural_frequencies(system)[k - 1]


# --- a variant of one's own ----------------------------------------------------------------
def test_a_user_variant_is_one_module(v6, user_variant):
    r = optimize(v6, variant="target-mode", variant_options={"mode": 3, "target_hz": 7.0}, starts=3)
    assert r.success, r.message
    f3 = _mode(r.final, 3)
    assert abs(f3 - 7.0) < 0.01  # the size weight 1e-4 leaves it a little short
    assert f3 < 7.48  # the start is 7.48 Hz: it moved down, towards the target
    assert r.message.startswith(f"mode 3 at {f3:.4g} Hz (target 7 Hz)")
    # its checked objective is the variant's own, with numpy
    assert r.fun == pytest.approx((f3 - 7.0) ** 2 + 1e-4 * r.S, rel=1e-9)
    # the target is data: one build serves another target
    redesign = Redesign(r.problem, starts=3)
    nlp = redesign.nlp
    other = redesign.solve(variant_options={"mode": 3, "target_hz": 7.2})
    assert redesign.nlp is nlp and abs(_mode(other.final, 3) - 7.2) < 0.01
    # the mode is structure: another mode needs another build, and says so
    with pytest.raises(DesignError, match="need a new Redesign: variant_options"):
        redesign.solve(variant_options={"mode": 2, "target_hz": 6.0})
    with pytest.raises(DesignError, match="unknown option 'targt_hz' of the target-mode variant"):
        RedesignProblem(v6, variant="target-mode", variant_options={"targt_hz": 7.0})


def test_a_user_variant_travels_as_text(v6, user_variant):
    """A worker (another process) gets the problem as JSON: the variant's module is named
    there and imported, never unpickled."""
    p = RedesignProblem(v6, variant="target-mode", variant_options={"mode": 2, "target_hz": 6})
    text = p.to_json()
    assert json.loads(text)["variant_module"] == "user_variants"
    VARIANTS.unregister("target-mode")
    sys.modules.pop("user_variants")
    again = RedesignProblem.from_json(text)  # imports user_variants: registered again
    assert "target-mode" in VARIANTS and again.structure_key() == p.structure_key()


def test_a_user_variant_on_the_command_line(cli, user_variant):
    help_text = " ".join(cli("optimize", "--help").out.split())
    assert "target-mode (one mode's frequency on a target with the least change)" in help_text
    assert "--target-hz HZ" in help_text and "(default 5)" in help_text
    r = cli("optimize", "v6_diesel", "--variant", "target-mode", "--target-mode", "3",
            "--target-hz", "7", "--starts", "2", "--json")  # fmt: skip
    assert r.code == 0, r.err
    d = json.loads(r.out)
    assert d["problem"]["variant_options"] == {"mode": 3, "target_hz": 7.0}
    assert abs(d["frequencies_hz"][2] - 7.0) < 0.01
    wrong = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--target-hz", "7")
    assert wrong.code == 2 and "--target-hz is an option of --variant target-mode" in wrong.err


def test_variants_come_from_the_registry(cli):
    help_text = " ".join(cli("optimize", "--help").out.split())
    for name, v in VARIANTS.items():
        assert f"{name} ({v.help})" in help_text
    assert "default penalty" in help_text  # RedesignProblem.variant's default
    bad = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "clear_band")
    assert bad.code == 2 and "unknown variant 'clear_band'; did you mean 'clear-band'?" in bad.err


# --- a criterion's flag --------------------------------------------------------------------
def test_a_user_criterion_brings_its_flag(cli, monkeypatch):
    from mountopt.criteria import CLI_CRITERIA

    monkeypatch.syspath_prepend(str(TESTS))
    import user_criteria

    argv = ["optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "clear-band",
            "--starts", "3", "--json"]  # fmt: skip
    assert cli(*argv, "--mode-at-least", "3", "7.6").code == 2  # not offered yet
    with CLI_CRITERIA.registered("mode_at_least", user_criteria.ModeAtLeast):
        r = cli(*argv, "--mode-at-least", "3", "7.6")
    assert r.code == 0, r.err
    d = json.loads(r.out)
    assert d["frequencies_hz"][2] >= 7.6 * (1 - 1e-6)
    rows = [c for c in d["constraints"] if c["criterion"] == "mode frequency (Hz)"]
    assert len(rows) == 1 and rows[0]["ok"]
    assert d["problem"]["constraints"][0]["class"] == "user_criteria:ModeAtLeast"


def test_flag_defaults_are_the_fields(cli):
    """The help's "default X" is read from the field that owns the default."""
    from mountopt.criteria import RobustClearance, RobustDecoupling
    from mountopt.optimize.options import DEFAULT_MAX_ITER, MEASURED_CONVERGED_ITERATIONS

    text = " ".join(cli("optimize", "--help").out.split())
    p = RedesignProblem.default
    assert f"(default {p('grid_points')}; checked on a 10x finer grid)" in text
    assert f"default {p('weights')[0]:g} {p('weights')[1]:g}" in text
    assert f"default {RobustClearance.__init__.__defaults__[0]}" in text
    tol = RobustDecoupling.__init__.__defaults__[0]
    assert f"+-PCT % on every mount (default {100 * tol:g})" in text
    assert f"default {DEFAULT_MAX_ITER}:" in text and f"({MEASURED_CONVERGED_ITERATIONS})" in text


# --- the facts, said once ------------------------------------------------------------------
def test_json_carries_the_facts_the_text_shows(cli):
    argv = ["optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "clear-band",
            "--starts", "3"]  # fmt: skip
    text = cli(*argv).out
    d = json.loads(cli(*argv, "--json").out)
    s = d["summary"]
    near = s["nearest"]
    assert f"nearest {near['frequency_hz']:.4g} Hz ({near['gap_hz']:.3g} Hz {near['side']})" in text
    assert near["fragile"] and "--robust-stiffness 10 keeps it clear" in d["message"]
    assert d["message"] in text  # the same words, the flags spelled the same
    mc = s["fragility"]
    assert mc["samples"] == 2000 and mc["tolerance"] == 0.1 and mc["seed"] == 0
    line = f"({mc['samples']:,} samples, {mc['distribution']}) puts a frequency back into"
    assert f"{line} 9-13.5 Hz in {100 * mc['probability']:.0f} % of the samples" in text
    sag = s["sag"]
    assert (
        f"C.G. {1e3 * sag['initial_cg_m']:.2f} -> {1e3 * sag['final_cg_m']:.2f} mm, largest "
        f"mount deflection {1e3 * sag['initial_max_mount_m']:.2f} -> "
        f"{1e3 * sag['final_max_mount_m']:.2f} mm"
    ) in text
    # and the facts are the design's: an independent static analysis and eigh
    final = mountopt.analyze(mountopt.load_problem("v6_diesel")).static.cg_displacement
    assert sag["initial_cg_m"] == pytest.approx(
        float(np.linalg.norm([final["x"], final["y"], final["z"]])), rel=1e-12
    )
    f = np.array(d["frequencies_hz"])
    gap = min(np.abs(f - 9.0).min(), np.abs(f - 13.5).min())
    assert near["gap_hz"] == pytest.approx(gap, rel=1e-9)
    assert s["starts"] == {"total": 3, "converged": 3, "capped": 0, "max_iter": 200,
                           "max_wall_time_s": 30.0}  # fmt: skip


def test_the_report_shows_the_same_facts(v6):
    from mountopt.plotting.report import build_report

    r = optimize(v6, BAND, variant="clear-band", starts=3)
    page = build_report(r.initial, result=r, samples=0)
    mc = r.summary.fragility
    assert f"{100 * mc.probability:.1f} %" in page
    assert f"{r.summary.facts.nearest.frequency_hz:.4g}" in page
    assert "static sag under the weight: C.G." in page and "redesign" in page
    assert r.summary is r.summary  # computed once


def test_a_fallback_result_is_one_design(v6):
    """An infeasible clear-band reports the fallback design: its own NLP frequencies, check
    error and objective, not those of the infeasible start."""
    r = optimize(v6, BAND, variant="clear-band", vary=["orientation"], bounds={"orientation": 2.0})
    assert r.status == "infeasible" and r.facts.fallback is not None
    np.testing.assert_allclose(r.design.nlp_frequencies_hz, r.design.frequencies_hz, atol=1e-4)
    assert r.fun == pytest.approx(float(r.E @ r.E), rel=1e-12)
    assert r.P == r.F and r.facts.fallback.F == r.F
    assert f"F = {r.F:.4g} with {r.n_in_band} frequencies in the band" in r.message


def test_build_options_are_not_changed_by_a_solve(v6):
    redesign = Redesign(v6, "clear-band", vary=["orientation"])
    with pytest.raises(DesignError, match="max_iter: fixed when the NLP is built"):
        redesign.solve(BAND, max_iter=5)
    assert redesign.solve(BAND, max_iter=redesign.options.max_iter).success  # the same: fine
    assert redesign.nlp.options is redesign.options  # the NLP reads the options whole


# --- sweep kinds and benchmark cases -------------------------------------------------------
def test_sweep_kinds_come_from_the_registry(cli):
    from mountopt.studies.kinds import SWEEP_KINDS
    from mountopt.studies.table import base_columns

    text = " ".join(cli("sweep", "--help").out.split())
    for name, k in SWEEP_KINDS.items():
        assert f"{name} ({k.help})" in text and f"{name}: {k.range_help}" in text
    swept = ("b_over_a", "epsilon", "margin_hz", "max_size", "reliability_target_pct")
    assert [c for c in base_columns() if c in swept] == [k.parameter for k in SWEEP_KINDS.values()]


def test_every_sweep_kind_defines_its_point_and_neighbour_hooks():
    # SweepKind.point and value_at raise NotImplementedError: the base class stands in only
    # for a table of mixed kinds (its F and S), which never sweeps; every registered kind
    # overrides both
    from mountopt.studies.kinds import SWEEP_KINDS
    from mountopt.studies.kinds.base import SweepKind

    for name, kind in SWEEP_KINDS.items():
        for hook in ("point", "value_at"):
            assert getattr(type(kind), hook) is not getattr(SweepKind, hook), (name, hook)


def test_benchmark_cases_are_entries():
    from mountopt.bench.runner import CASES, PARTS, case_keys

    assert case_keys() == tuple(str(k) for k in range(1, 20))
    parts = {c.part for c in CASES.values()}
    assert parts <= set(PARTS.names())
    two = CASES["2"]
    assert two.arguments(True, 0, ["7"])["extra"] and not two.arguments(True, 0, ["2"])["extra"]
    assert CASES["1"].arguments(False, 5, ["1"])["n_starts"] == 20


def test_the_web_app_case_is_an_entry_with_its_part():
    """Case 14 (main's web app case) through the registries: its rows, its table, its note."""
    import pandas as pd

    from mountopt.bench import app_case
    from mountopt.bench.runner import CASES, markdown

    assert CASES["14"].run is app_case.case_app and CASES["14"].part == "app"
    assert CASES["14"].arguments(True, 3, ["14"]) == {"repeats": 1}  # not seeded
    ran = [
        {"case": "14. web app", "what": "page", "runs": 2, "median_s": 1.0, "mean_s": 1.25,
         "max_s": 1.5, "vs_cli_s": 0.25},
        {"case": "14. web app", "what": "cli", "runs": 2, "median_s": 0.75, "mean_s": 0.75,
         "max_s": 0.75},
    ]  # fmt: skip
    text = markdown({"app": pd.DataFrame(ran)})
    assert (
        "| case | what | runs | median (s) | mean (s) | max (s) |\n|---|---|---|---|---|---|"
        in text
    )
    assert "| 14. web app | page | 2 | 1.00 | 1.25 | 1.50 |" in text
    assert text.endswith(
        "a redesign from the page takes +0.25 s against the same CLI process (medians)"
    )
    idle = markdown({"app": pd.DataFrame([{"case": "14. web app", "what": "not run", "runs": 0}])})
    assert idle.endswith("| 14. web app | not run | 0 | - | - | - |")


def test_adding_a_variant_touches_no_package_file():
    """What issue 20 asks: the variant and the criterion above live outside the package, and
    no module of the package compares a variant's or a kind's name (they dispatch once)."""
    package = Path(mountopt.__file__).resolve().parent
    pattern = re.compile(r"(?<!for )(variant|kind)\s*(==|!=|in)\s*\(?\"(penalty|clear-band|force|weights|"
                         r"epsilon|clearance)\"")  # fmt: skip
    found = [
        f"{f.relative_to(package)}:{i}"
        for f in sorted(package.rglob("*.py"))
        for i, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1)
        if pattern.search(line)
    ]
    assert found == []


def test_run_starts_takes_a_node_s_bounds(v6):
    """What a branch and bound (a catalogue variant) calls per node: the same build, other
    bounds as data, here or in workers, each start checked."""
    redesign = Redesign(v6, "clear-band", vary=["orientation"])
    problem = redesign.problem.replace(band=BAND)
    lower = np.full(problem.space.size, -0.5)
    upper = np.full(problem.space.size, 0.5)
    seeds = np.zeros((2, problem.space.size))
    serial = redesign.run_starts(problem, redesign.options, seeds, lower, upper)
    two = redesign.run_starts(problem, redesign.options.replace(jobs=2), seeds, lower, upper)
    for a, b in zip(serial, two, strict=True):
        assert np.all(np.abs(a.raw.E) <= 0.5 + 1e-12)
        np.testing.assert_allclose(a.raw.E, b.raw.E, rtol=0, atol=1e-12)
        assert a.status == b.status and a.objective == pytest.approx(b.objective, rel=1e-12)
