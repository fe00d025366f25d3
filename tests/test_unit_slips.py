"""Values typed in the wrong unit warn (a new user's tryout), and the texts around them say
what they mean: the reliability target, update's priors and noise, case-prefixed deflection
limits, an ignored --round, the reliability multistart's counts."""

from __future__ import annotations

import itertools
import json
import re
import warnings
from pathlib import Path

import pytest

import mountopt
from mountopt.errors import DesignError, PlausibilityWarning

ROOT = Path(__file__).resolve().parent.parent
RELIABILITY = ["optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "reliability"]


def _warnings(err: str) -> list[str]:
    return [line for line in err.splitlines() if "warning" in line]


def _variant_options(*argv: str) -> dict:
    from mountopt.cli import build_parser
    from mountopt.cli.options import variant_options

    args = build_parser().parse_args([*RELIABILITY, *argv])
    return variant_options(args, "reliability")


# --- 1. --reliability: a percentage, 99 or 99% ----------------------------------------------
def test_a_reliability_typed_as_a_fraction_warns():
    with pytest.warns(PlausibilityWarning, match=r"--reliability 0.99: that is 0.99 %.*write 99"):
        options = _variant_options("--tolerance", "stiffness=5", "--reliability", "0.99")
    assert options["reliability"] == 0.99  # a warning, never a changed value
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)
        assert _variant_options("--tolerance", "stiffness=5", "--reliability", "99%") == {
            "reliability": 99.0,
            "tolerance": {"stiffness": 0.05},
        }
        assert _variant_options("--reliability", "99.5")["reliability"] == 99.5


def test_a_reliability_that_is_not_a_percentage_is_a_one_line_error(cli):
    r = cli(*RELIABILITY, "--tolerance", "stiffness=5", "--reliability", "99%%")
    assert r.code == 2 and "invalid percentage value: '99%%'" in r.err
    assert "Traceback" not in r.err


# --- 5. and 6.: the reliability multistart's counts agree; its texts -------------------------
def test_the_reliability_multistart_counts_agree_everywhere(cli):
    r = cli(*RELIABILITY, "--tolerance", "stiffness=5", "--reliability", "99%", "--starts", "3")
    assert r.code == 0, r.err
    assert "3 of 3 starts converged" in r.out
    assert "\n3 starts, 3 succeeded; best start" in r.out
    assert _warnings(r.err) == []
    data = json.loads(
        cli(*RELIABILITY, "--tolerance", "stiffness=5", "--starts", "3", "--json").out
    )
    assert len(data["starts"]) == 3
    assert data["solver"]["n_starts"] == 3 and data["solver"]["n_success"] == 3
    assert data["reliability_target_pct"] == 99.0  # as given, not 100 * (99 / 100)


def test_the_reliability_review_reads_as_a_sentence(cli):
    r = cli(*RELIABILITY, "--tolerance", "stiffness=5", "--min-energy-share", "50")
    line = next(t for t in r.out.splitlines() if t.startswith("reliability (verified by"))
    assert re.search(
        r"\d % have every frequency outside the band and meet every criterion with a "
        r"per-draw form, 95 % interval",
        line,
    ), line


def test_a_reliability_sweeps_targets_are_written_as_one_would_type_them():
    from mountopt.studies.kinds.reliability import Reliability

    values = list(Reliability().values(90.0, 99.9, 5))
    assert values[0] == 90.0 and values[2] == 99.0 and values[-1] == 99.9  # 99.00000000000003
    assert all(float(f"{v:.12g}") == v for v in values)
    assert all(a < b for a, b in itertools.pairwise(values))


def test_a_negative_tolerance_is_named_in_the_unit_it_was_typed_in(cli):
    r = cli(*RELIABILITY, "--tolerance", "stiffness=-5")
    assert r.code == 2
    assert r.err.strip() == "mountopt: error: tolerance stiffness must not be negative, got -5 %"
    with pytest.raises(DesignError, match=r"position must not be negative, got -0.001 m"):
        mountopt.analysis.montecarlo.Tolerances(position=-0.001)


def test_a_covariance_of_another_model_warns_once(cli, cli_subprocess, tmp_path):
    out = tmp_path / "updated.toml"
    r = cli("update", "v6_diesel", "--measured", "v6_diesel_table3", "--out", out)
    assert r.code == 0, r.err
    cov = tmp_path / "updated.covariance.toml"
    # the nominal model, not the file's (a process of its own: warnings' registries as a
    # user's, where pytest's filters had hidden the repeat)
    r = cli_subprocess(*RELIABILITY, "--covariance", cov)
    lines = [t for t in _warnings(r.err) if "belongs to another model" in t]
    assert len(lines) == 1, r.err


def test_a_covariance_name_that_is_no_parameter_has_no_stray_space():
    from mountopt.analysis.reliability import ModelCovariance

    cov = ModelCovariance.from_dict(
        {"names": ["1.compresion"], "values": [1e5], "matrix": [[1e8]], "source": "c.toml"}
    )
    with pytest.raises(DesignError) as exc:
        cov.mapping(mountopt.load_problem("v6_diesel"))
    assert "is not a parameter of the design; did you mean '1.compression'?" in str(exc.value)


# --- 2. update: priors and noise in the unit the help says ------------------------------------
def test_update_help_says_the_unit_of_its_priors_bounds_and_noise():
    from mountopt.cli.update import PRIOR_KINDS
    from mountopt.optimize.flags import parse_pairs
    from mountopt.updating.space import DEFAULT_PRIORS

    text = " ".join(_help("update").split())
    prior = text.partition("--prior GROUP=STD [GROUP=STD ...] ")[2].partition(" --bound")[0]
    assert "rates, stiffness, added, mass and inertia as fractions (0.3, or 30%)" in prior
    default = prior.partition("default ")[2].replace(" (deg)", "").split()
    # the help's default, typed back, is the default: a bare number means what it says
    assert parse_pairs(default, "--prior", PRIOR_KINDS) == pytest.approx(dict(DEFAULT_PRIORS))
    assert "rates=0.3" in default
    bound = text.partition("--bound GROUP=VALUE [GROUP=VALUE ...] ")[2]
    assert "a rate never drops below 5% of nominal (rates=4: from -95% to +400%)" in bound
    assert "a fraction (0.01) or a percentage (1%); default 0.01 (1%)" in text


def _help(command: str) -> str:
    import contextlib
    import io

    from mountopt.cli import build_parser

    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
        build_parser().parse_args([command, "--help"])
    return out.getvalue()


def test_a_prior_typed_as_a_percentage_warns_and_30_percent_is_the_default(cli):
    r = cli("update", "v6_diesel", "--measured", "v6_diesel_table3", "--prior", "rates=30")
    assert r.code == 0
    assert _warnings(r.err) == [
        "mountopt: warning: --prior rates=30: that is +-3000 %; write rates=30% for 30 %"
    ]
    fits = [
        cli("update", "v6_diesel", "--measured", "v6_diesel_table3", "--json", *prior)
        for prior in (["--prior", "rates=30%"], ["--prior", "rates=0.3"], [])
    ]
    assert [_warnings(r.err) for r in fits] == [[], [], []]
    a, b, c = (json.loads(r.out) for r in fits)
    assert a["parameters"] == b["parameters"] == c["parameters"]  # the default: 30 %
    assert a["message"] == c["message"] and "residual 0.0193 Hz RMS" in c["message"]


def test_a_frequency_scatter_typed_as_a_percentage_warns_with_its_unit(cli):
    r = cli("update", "v6_diesel", "--measured", "v6_diesel_table3", "--frequency-std", "1")
    assert _warnings(r.err) == [
        "mountopt: warning: --frequency-std 1: that is a scatter of 100 % (the value is a "
        "fraction); write --frequency-std 1% for 1 %"
    ]
    r = cli("update", "v6_diesel", "--measured", "v6_diesel_table3", "--shape-std", "5")
    assert len(_warnings(r.err)) == 1 and "scatter of 500 %" in r.err
    r = cli("update", "v6_diesel", "--measured", "v6_diesel_table3", "--frequency-std", "1%")
    assert _warnings(r.err) == []


# --- 3. a case-prefixed deflection limit in m warns as one without ---------------------------
def test_a_case_prefixed_deflection_limit_in_metres_warns_as_one_without():
    from mountopt.criteria.static import StaticDeflectionLimits

    with pytest.warns(PlausibilityWarning) as plain:
        StaticDeflectionLimits.from_cli({"max_deflection": ["z=5"]})
    with pytest.warns(PlausibilityWarning) as cased:
        (limits,) = StaticDeflectionLimits.from_cli(
            {"max_deflection": ["drive_away:engine.fore_aft=9"]}
        )
    assert [str(w.message) for w in plain] == ["--max-deflection z=5: that is 5 m; mm? write z=5mm"]
    assert [str(w.message) for w in cased] == [
        "--max-deflection drive_away:engine.fore_aft=9: that is 9 m; mm? "
        "write drive_away:engine.fore_aft=9mm"
    ]
    assert limits.limits == {"drive_away": {"engine.fore_aft": 9.0}}  # warned, not changed
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)
        StaticDeflectionLimits.from_cli(
            {"max_deflection": ["drive_away:engine.fore_aft=9mm", "reverse:table"]}
        )


# --- 4. --round without --out ------------------------------------------------------------------
def test_round_without_out_warns_that_it_is_ignored(cli, tmp_path):
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--round", "position=1mm")
    assert r.code == 0
    assert _warnings(r.err) == [
        "mountopt: warning: --round is ignored: it is the grid of the written design "
        "(--out NEW.toml writes one)"
    ]
    out = tmp_path / "new.toml"
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--round", "position=1mm", "--out", out)
    assert r.code == 0 and _warnings(r.err) == [] and out.exists()


# --- 6. the README lists every shipped problem --------------------------------------------------
def test_the_readmes_table_of_shipped_problems_lists_every_one():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    table = readme.partition("Shipped problems carry their source")[2].partition("\n\n")[2]
    table = table.partition("\n\n")[0]
    listed = set(re.findall(r"^\| `(\w+)` \|", table, flags=re.M))
    assert listed == set(mountopt.shipped_problems())


# --- a measured CSV with units in its header, as mount tables and catalogues take them ------
@pytest.mark.parametrize(
    "header", ["frequency_hz", "frequency_hz [Hz]", "frequency [Hz]", "Frequency (kHz)"]
)
def test_a_measured_csv_takes_a_frequency_unit_in_its_header(tmp_path, header):
    from mountopt.io.measured import load_measured

    table3 = mountopt.load_measured("v6_diesel_table3").frequencies_hz
    scale = 1e-3 if "kHz" in header else 1.0
    p = tmp_path / "test.csv"
    p.write_text("\n".join([header, *(repr(scale * float(f)) for f in table3)]) + "\n")
    assert load_measured(p).frequencies_hz == pytest.approx(table3, rel=1e-12)


@pytest.mark.parametrize(
    ("header", "message"),
    [
        ("frequency [mm]", "frequency [mm]: 'mm' is not a frequency, e.g. 'Hz' or 'kHz'"),
        ("frequency [rpm]", "frequency [rpm]: 'rpm' is not a frequency, e.g. 'Hz' or 'kHz'"),
        ("frequency [Hz],weight [%]", "weight [%]: weight takes no unit, got '%'"),
        ("frequency [Hz],frequency_hz", "frequency_hz: a second column for frequency_hz"),
    ],
)
def test_a_wrong_unit_in_a_measured_csv_is_one_line_naming_file_and_column(
    cli, tmp_path, header, message
):
    p = tmp_path / "test.csv"
    cells = ",".join(["4.2"] * len(header.split(",")))
    p.write_text(f"{header}\n{cells}\n{cells}\n")
    r = cli("update", "v6_diesel", "--measured", p)
    assert r.code == 2 and r.err.strip() == f"mountopt: error: {p}:1: {message}", r.err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["analyze", "v6_diesel", "--band", "9", "13.5", "--tolerance", "stifness=10%"],
         "--tolerance: unknown name 'stifness'; did you mean 'stiffness'?"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--max-deflection", "zz=4mm"],
         "--max-deflection: unknown name 'zz'; did you mean 'z'?"),
    ],
)  # fmt: skip
def test_a_misspelt_name_with_a_unit_is_named_not_its_value(cli, argv, message):
    r = cli(*argv)  # was: "expected a number, got '10%'", as if the unit were wrong
    assert r.code == 2 and r.err.strip() == f"mountopt: error: {message}", r.err
