"""The benchmark's quick run (`mountopt bench --quick`), in four groups of cases.

One test ran every case for 48-150 s, the suite's longest, and so its wall time at the end.
As groups of about equal time, xdist shares them between the cores. Every case key is in
exactly one group (checked), and each group's results are checked as the whole run's were.
"""

import pandas as pd
import pytest

#: Cases by group, about 30 s each on the 2-core machine (quick run, measured per case).
GROUPS = {
    "redesigns": ("1", "2", "4", "7"),  # 7: case 2's extra rows
    "processes-and-force": ("6", "8", "9", "10"),
    "studies": ("3", "5", "12", "13", "15", "16", "18"),
    "operating-catalogue-app": ("11", "14", "17", "19"),
}
#: The optimizer cases (a mountopt row and a scipy baseline each).
OPTIMIZER_CASES = {"1", "2", "3", "4", "9", "13", "19"}


def test_the_groups_cover_every_case_once():
    from mountopt.bench.runner import case_keys

    keys = [k for group in GROUPS.values() for k in group]
    assert sorted(keys, key=int) == list(case_keys())


def _check_optimizers(df, cases):
    opt = df[df["part"] == "optimizers"]
    ours = opt[opt["method"].str.startswith("mountopt")]
    base = opt[opt["method"].str.startswith("scipy")]
    expected = cases & OPTIMIZER_CASES
    assert {c.split(".")[0] for c in opt["case"]} == expected
    assert (ours["success_rate"] == 1.0).all()
    for case, grp in opt.groupby("case"):
        best_ours = grp[grp["method"].str.startswith("mountopt")]["best_objective"].min()
        best_base = grp[grp["method"].str.startswith("scipy")]["best_objective"].min()
        # same or better redesign than the baseline (1e-6: both stop at their tolerances)
        assert best_ours <= best_base * (1 + 1e-6) + 1e-9, case
    clearing = ~ours["case"].str.split(".").str[0].isin(["3", "9"])  # penalty, force optimum
    assert (ours["best_n_in_band"][clearing] == 0).all()  # keep frequencies out of the band
    assert len(base) == len(expected)


def _check_parts(df, cases):
    if "5" in cases:
        sweep = df[df["part"] == "sweep"]
        assert len(sweep) and (sweep["success_rate"] == 1.0).all()
    if "6" in cases:
        tp = df[df["part"] == "throughput"]
        assert len(tp) and tp["agrees"].astype(str).str.lower().eq("true").all()
    if "8" in cases:
        resp = df[df["part"] == "response"]
        assert len(resp) == 3 and resp["agrees"].astype(str).str.lower().eq("true").all()
    if "16" in cases:
        rel = df[df["part"] == "reliability"]  # the plain solve, the reliable one, ...
        assert len(rel) == 5 and rel["success"].iloc[:2].astype(str).str.lower().eq("true").all()
        assert rel["S"].iloc[1] > rel["S"].iloc[0] and rel["verified_pct"].iloc[4] > 98.5
        assert 0 < rel["median_s"].iloc[2] < rel["median_s"].iloc[1]  # the loop, no check
    if "10" in cases:
        # whole processes: every run finds the scipy script's best design
        proc = df[df["part"] == "process"]
        assert len(proc) == 4
        assert (abs(proc["best_objective"] - proc["best_objective"].iloc[0]) < 1e-6).all()
    if "18" in cases:
        assert len(df[df["part"] == "commands"]) == 6  # one row per command
    if "17" in cases:
        # catalogue selection (quick: the V-6 and one genset catalogue): the search is the
        # enumerated optimum, and it solves what relax-and-round is judged against
        cat = df[df["part"] == "catalogue"]
        search = cat[cat["method"].str.startswith("mountopt branch and bound (proven)")]
        assert len(search) == 1 and (search["optimal"] == 1.0).all()
        assert search["note"].str.contains("enumeration agrees").all()
        assert (search["price"] == search["optimum"]).all()
        assert (cat[cat["method"].str.contains("relax-and-round")]["feasible"] == 1.0).all()
    if "11" in cases:
        assert len(df[df["part"] == "build"])
    if "12" in cases:
        tail = df[df["part"] == "tail"]
        assert len(tail) == 2 and (tail["best_objective_change"] == 0).all()


@pytest.mark.slow
@pytest.mark.parametrize("group", list(GROUPS))
def test_quick_benchmark(group, tmp_path, capsys):
    from mountopt.cli import main

    cases = set(GROUPS[group])
    out = tmp_path / "bench.csv"
    assert main(["bench", "--quick", "--out", str(out), "--cases", *GROUPS[group]]) == 0
    text = capsys.readouterr().out
    assert "| case | method |" in text
    df = pd.read_csv(out)
    _check_optimizers(df, cases)
    _check_parts(df, cases)
    if group == "redesigns":
        # refuses to overwrite
        assert main(["bench", "--quick", "--out", str(out), "--cases", "6"]) == 2
