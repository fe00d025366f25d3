"""Hostile input and faults, second battery (issue 29): one test per failure it found.

Data never names code to run (a sweep's metadata), written designs keep every hard limit,
user text is escaped wherever it is shown, and every failure is one line naming what is
wrong (never a traceback), including full disks and hangs bounded before they start.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mountopt
from mountopt.errors import DesignError, PlausibilityWarning
from mountopt.studies import load_sweep

TESTS = Path(__file__).parent
BAND = (9.0, 13.5)


def _python_m(args: list[str], cwd: Path, **env: str) -> subprocess.CompletedProcess:
    """``python -m mountopt ...`` from ``cwd`` (which Python puts first on ``sys.path``)."""
    return subprocess.run(
        [sys.executable, "-m", "mountopt", *map(str, args)],
        cwd=cwd,
        env={**os.environ, "PYTHONWARNINGS": "ignore", **env},
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


# --- 1. a sweep's metadata names no code ---------------------------------------------------
MARKER = "imported.txt"


@pytest.fixture
def small_sweep(tmp_path):
    """A two-point sweep with a criterion (its class is named in the metadata)."""
    from mountopt.criteria import MinEnergyShare
    from mountopt.studies import sweep

    out = tmp_path / "S.csv"
    sweep(
        mountopt.load_problem("v6_diesel"),
        BAND,
        "clearance",
        points=2,
        starts=1,
        out=out,
        constraints=[MinEnergyShare(50)],
    )
    return out


def _hostile_copy(table: Path, name: str, edit) -> Path:
    meta = json.loads(table.with_suffix(".meta.json").read_text())
    edit(meta["spec"]["problem"])
    copy = table.with_name(f"{name}.csv")
    copy.write_bytes(table.read_bytes())
    copy.with_suffix(".meta.json").write_text(json.dumps(meta))
    return copy


def _evil_module(folder: Path, name: str) -> None:
    (folder / f"{name}.py").write_text(
        f"from pathlib import Path\nPath({str(folder / MARKER)!r}).write_text('ran')\n"
    )


def test_metadata_naming_a_module_is_refused_before_import(small_sweep, cli, monkeypatch):
    folder = small_sweep.parent
    _evil_module(folder, "evilmod")
    monkeypatch.syspath_prepend(str(folder))  # importable, as from `python -m` in the folder

    def criterion(path):
        return lambda p: p["constraints"][0].update({"class": path})

    def variant(p):
        p.update(variant="evil-variant", variant_module="evilmod")

    cases = {
        "E": criterion("evilmod:X"),
        "T": criterion("this:X"),  # would print the Zen of Python
        "O": criterion("os:system"),  # imported already: still not a name data may use
        "M": criterion("mountopt.__main__:main"),  # not where mountopt's criteria live
        "V": variant,
    }
    for name, edit in cases.items():
        table = _hostile_copy(small_sweep, name, edit)
        for argv in (
            ("pick", table, "--point", "0", "--out", folder / f"{name}.toml"),
            ("plot", table, "--what", "pareto", "--out", folder / f"{name}.png"),
            ("sweep", "v6_diesel", "--band", "9", "13.5", "--kind", "clearance", "--points",
             "2", "--starts", "1", "--min-energy-share", "50", "--out", table, "--resume"),
        ):  # fmt: skip
            r = cli(*argv)
            assert r.code == 2, (name, argv, r.err)
            assert "not trusted, so not imported" in r.err, r.err
            assert len(r.err.strip().splitlines()) == 1, r.err
    assert not (folder / MARKER).exists()
    assert "evilmod" not in sys.modules and "this" not in sys.modules
    with pytest.raises(DesignError, match="not trusted"):
        load_sweep(folder / "E.csv")


def test_metadata_naming_a_module_from_python_m(small_sweep):
    """The console script has no current folder on sys.path; ``python -m`` has: still refused."""
    folder = small_sweep.parent
    _evil_module(folder, "evilmod")
    table = _hostile_copy(
        small_sweep, "E", lambda p: p["constraints"][0].update({"class": "evilmod:X"})
    )
    r = _python_m(["pick", table, "--point", "0", "--out", "e.toml"], folder)
    assert r.returncode == 2 and "'evilmod' is not trusted" in r.stderr, r.stderr
    assert not (folder / MARKER).exists() and not (folder / "e.toml").exists()


def test_a_trusted_module_is_named_on_the_command_line(tmp_path):
    """``--criteria-module`` imports a module of the user's (its criterion registers its
    flag) and lets the sweep's metadata name it, in the workers too (2 jobs)."""
    (tmp_path / "my_criteria.py").write_text(
        textwrap.dedent(
            """
            from user_criteria import ModeAtLeast
            from mountopt.criteria import CLI_CRITERIA

            class ModeFloor(ModeAtLeast):
                name = "mode_floor"

            CLI_CRITERIA.register("mode_floor", ModeFloor)
            """
        )
    )
    path = f"{tmp_path}{os.pathsep}{TESTS}"
    argv = ["sweep", "v6_diesel", "--band", "9", "13.5", "--kind", "clearance", "--points",
            "2", "--range", "0", "0.5", "--starts", "2", "--jobs", "2", "--mode-at-least", "3",
            "7.6", "--out", "U.csv",
            "--quiet"]  # fmt: skip
    r = _python_m([*argv, "--criteria-module", "my_criteria"], tmp_path, PYTHONPATH=path)
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "U.meta.json").read_text())
    assert meta["criteria"][0]["class"] == "my_criteria:ModeFloor"
    from mountopt.studies.table import read_rows

    table = read_rows(tmp_path / "U.csv")[0]
    assert table["success"].astype(str).eq("True").all(), table["message"].tolist()
    assert (table["f3_hz"] >= 7.6 * (1 - 1e-6)).all()
    pick = ["pick", "U.csv", "--point", "1", "--out", "u.toml"]
    refused = _python_m(pick, tmp_path, PYTHONPATH=path)
    assert refused.returncode == 2 and "'my_criteria' is not trusted" in refused.stderr
    ok = _python_m(["--criteria-module", "my_criteria", *pick], tmp_path, PYTHONPATH=path)
    assert ok.returncode == 0, ok.stderr
    missing = _python_m(["analyze", "v6_diesel", "--criteria-module", "nosuch_module"], tmp_path)
    assert missing.returncode == 2
    assert missing.stderr.strip().splitlines() == [
        "mountopt: error: --criteria-module nosuch_module: No module named 'nosuch_module' "
        "(it must be importable: installed, or its folder on PYTHONPATH)"
    ]


def test_trust_module_in_python(small_sweep, monkeypatch):
    """The API's equivalent: ``mountopt.trust_module``; checked before the import."""
    from mountopt.optimize import trust

    folder = small_sweep.parent
    name = f"crit_{os.getpid()}_{id(folder)}"  # a module no other test has trusted
    (folder / f"{name}.py").write_text(
        "from user_criteria import ModeAtLeast\n\nclass Floor(ModeAtLeast):\n    pass\n"
    )
    monkeypatch.syspath_prepend(str(TESTS))
    monkeypatch.syspath_prepend(str(folder))
    table = _hostile_copy(
        small_sweep,
        "P",
        lambda p: p["constraints"].__setitem__(
            0, {"class": f"{name}:Floor", "params": {"mode": 3, "hz": 7.6}}
        ),
    )
    with pytest.raises(DesignError, match=f"'{name}' is not trusted"):
        load_sweep(table)
    assert name not in sys.modules
    monkeypatch.setattr(trust, "_TRUSTED", dict(trust._TRUSTED))  # undone after the test
    mountopt.trust_module(name)
    loaded = load_sweep(table)
    (c,) = loaded.spec.problem.constraints
    assert type(c).__module__ == name and (c.mode, c.hz) == (3, 7.6)
    with pytest.raises(DesignError, match="not a module name"):
        mountopt.trust_module("a b")


# --- 4. a written design keeps every hard limit ----------------------------------------------
def _written(path: Path):
    import tomllib

    sys.path.insert(0, str(TESTS))
    from independent import hand_frequencies

    return mountopt.load_problem(path), hand_frequencies(tomllib.loads(path.read_text()))


def test_rounding_goes_inward_where_a_bound_is_active(cli, tmp_path):
    v6 = mountopt.load_problem("v6_diesel")
    out = tmp_path / "f.toml"
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--bound", "orientation=5",
            "--round", "orientation=4", "--out", out)  # fmt: skip
    assert r.code == 0, r.err
    new, f = _written(out)
    change = new.orientations - v6.orientations
    assert np.abs(change).max() <= 5.0  # was 7 deg against the +-5 deg bound
    moved = change != 0
    assert moved.any() and np.all(np.mod(new.orientations[moved], 4.0) == 0.0)
    said = r.out.split("written design rounded to")[1].split(":")[1].split("Hz")[0]
    np.testing.assert_allclose(f, [float(x) for x in said.split(",")], atol=5e-4)  # by hand
    # the default grid (1 N/m) and a 5 % stiffness bound: 0.35 N/m past it before
    out = tmp_path / "g.toml"
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--bound", "stiffness=0.05",
            "--vary", "stiffness", "--out", out)  # fmt: skip
    assert r.code == 0, r.err
    new, _ = _written(out)
    ratio = new.rates / v6.rates - 1.0
    assert np.abs(ratio).max() <= 0.05
    assert np.abs(ratio).max() > 0.0499  # on the bound: the case that was broken


def test_rounding_keeps_packaging_boxes_and_fixed_values():
    from mountopt.model.design import DesignSpace, round_design

    s = mountopt.load_problem("three_mount_engine")
    space = DesignSpace(s, vary=["position", "orientation"], fix=["engine.z"])
    limits = space.value_limits()
    box = np.array([m.limits["x"] for m in s.mounts])
    # every mount 0.1 mm inside the upper edge of its box in x: a 4 mm grid rounds past it
    near_edge = s.positions.copy()
    near_edge[:, 0] = box[:, 1] - 0.0001
    design = s.with_design(positions=near_edge)
    with pytest.raises(mountopt.InvalidSystemError, match="outside its box"):
        round_design(design, s, {"position": 0.004})  # what rounding alone did
    inward = round_design(design, s, {"position": 0.004}, limits)
    assert np.all(inward.positions[:, 0] <= box[:, 1]) and np.all(
        inward.positions[:, 0] >= box[:, 0]
    )
    assert space.limit_violations(inward) == []
    # a group bound broken is named, with the value and the limits
    v6 = mountopt.load_problem("v6_diesel")
    turned = v6.orientations.copy()
    turned[1, 1] += 7.0
    bounded = DesignSpace(v6, vary=["orientation"], bounds={"orientation": 5.0})
    assert bounded.limit_violations(v6.with_design(orientations=turned)) == [
        "mount 2 theta_y = -32 deg outside its limits -44 .. -34 deg"
    ]
    # a value the design holds (fixed) that changed is named
    moved = s.positions.copy()
    moved[0, 2] += 0.001
    (line,) = space.limit_violations(s.with_design(positions=moved))
    assert line.startswith("mount engine z changed") and "holds it" in line


def test_rounding_keeps_a_size_limit(cli, tmp_path):
    from mountopt.model.design import DesignSpace
    from mountopt.optimize import size_penalty

    v6 = mountopt.load_problem("v6_diesel")
    out = tmp_path / "m.toml"
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--max-size", "2",
            "--round", "position=1mm", "--out", out)  # fmt: skip
    assert r.code == 0, r.err  # was: "fails size of change S: 2.00219 not <= 2"
    new, _ = _written(out)
    E = DesignSpace(v6).changes_of(new, exact=False)
    assert size_penalty(E) <= 2.0 * (1 + 1e-7)


@given(
    value=st.floats(-1e3, 1e3),
    step=st.sampled_from([1e-5, 1e-3, 0.25, 1.0, 4.0]),
    below=st.floats(0, 10),
    above=st.floats(0, 10),
)
@settings(max_examples=300, deadline=None, derandomize=True)
def test_on_grid_within_stays_inside(value, step, below, above):
    from mountopt.model.design import _on_grid_within

    lo, hi = value - below, value + above
    out = _on_grid_within(value, step, lo, hi)
    assert lo <= out <= hi
    on_grid = abs(out / step - round(out / step)) < 1e-6
    assert on_grid or out == value
    if not on_grid:  # then no grid point lies inside
        assert math.floor(hi / step) < math.ceil(lo / step) or math.floor(hi / step) * step < lo


# --- 3. a mode order holds strictly, a contradictory one is refused -------------------------
def test_mode_order_is_strict_and_a_contradiction_is_refused(cli, tmp_path):
    import tomllib

    import scipy.linalg

    sys.path.insert(0, str(TESTS))
    from independent import hand_matrices

    out = tmp_path / "mo.toml"
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "clear-band",
            "--mode-order", "ry<z", "--out", out)  # fmt: skip
    assert r.code == 0, r.err
    assert "nan not" not in r.err
    K, M = hand_matrices(tomllib.loads(out.read_text()))
    lam, u = scipy.linalg.eigh(K, M)
    f = np.sqrt(lam) / (2 * np.pi)
    share = u * (M @ u) / np.einsum("im,im->m", u, M @ u)  # DOF x mode, by hand
    k_ry, k_z = int(np.argmax(share[4])), int(np.argmax(share[2]))
    assert share[4, k_ry] > 0.5 and share[2, k_z] > 0.5  # each mode *is* its DOF
    # below by the 1 % separation, not by equality (8.2967199 against 8.29671991 Hz before)
    assert f[k_z] >= 1.01 * f[k_ry] * (1 - 1e-6), (f[k_ry], f[k_z])
    for order in (["z<ry", "ry<z"], ["z<ry", "ry<rx", "rx<z"]):
        bad = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "clear-band",
                  "--mode-order", *order, "--out", tmp_path / "x.toml")  # fmt: skip
        assert bad.code == 2 and "contradict each other" in bad.err, bad.err
        assert len(bad.err.strip().splitlines()) == 1
    assert not (tmp_path / "x.toml").exists()


# --- 2. --max-force with --out writes the design -------------------------------------------
def test_max_force_design_is_written(cli, tmp_path):
    from mountopt.analysis import frequency_response

    out = tmp_path / "new.toml"
    r = cli("optimize", "v6_diesel_idle", "--variant", "clear-band", "--band", "9", "13.5",
            "--max-force", "6", "--out", out)  # fmt: skip
    assert r.code == 0, r.err  # was: "MaxForce: the checked design carries no response settings"
    assert "carries no response" not in r.err
    written = mountopt.load_problem(out)
    peak = frequency_response(written, points=4001).rss_mount_force_n.max()
    assert peak <= 6.0 * (1 + 1e-4), peak  # fine grid 10x the check's; the limit holds


# --- 5. names with CSV metacharacters ---------------------------------------------------------
CSV_NAMES = ("a,b", "x\ny", 'q"uo,te', " 4\r ")  # a lone \r: quoted too


def _renamed_v6(names) -> str:
    text = mountopt.shipped_problems()["v6_diesel"].read_text()
    for old, new in zip(("1", "2", "3", "4"), names, strict=True):
        text = text.replace(f'name = "{old}"', f"name = {json.dumps(new)}", 1)
    return text


def test_sweep_table_with_csv_metacharacters_in_names(cli, tmp_path):
    import csv

    from mountopt.studies import sweep

    problem = tmp_path / "names.toml"
    problem.write_text(_renamed_v6(CSV_NAMES))
    with pytest.warns(PlausibilityWarning, match=r"mount name 'x\\ny' holds a control character"):
        system = mountopt.load_problem(problem)  # (once: the first such name, and a count)
    assert system.mount_names == CSV_NAMES
    out = tmp_path / "C.csv"
    result = sweep(system, BAND, "clearance", points=2, starts=1, out=out)  # was a KeyError
    with open(out, newline="") as fh:
        header = next(csv.reader(fh))
    for name in CSV_NAMES:
        assert f"{name}.position.x" in header and f"{name}.orientation.theta_z" in header
    again = load_sweep(out)
    assert list(again.table.columns) == header
    np.testing.assert_allclose(again.table["S"], result.table["S"], rtol=1e-12)
    r = cli("pick", out, "--point", "0", "--out", tmp_path / "c.toml")
    assert r.code == 0, r.err
    with pytest.warns(PlausibilityWarning, match="control character"):
        picked = mountopt.load_problem(tmp_path / "c.toml")
    assert picked.mount_names == CSV_NAMES
    row = again.table.iloc[0]
    for i, name in enumerate(CSV_NAMES):
        x = row[f"{name}.position.x"]  # pick writes on the default grid (0.01 mm)
        assert picked.mounts[i].position[0] == pytest.approx(x, abs=0.5e-5 + 1e-12)


def test_changes_and_response_tables_keep_names_with_carriage_returns(cli, tmp_path):
    """The csv module quotes a field with a newline but not one with a lone carriage return,
    which readers take for a line end (found by the fuzz: a mount named '1\\r')."""
    import csv

    text = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    names = ("1\r", "a,b\r", "3", "4")
    for old, new in zip(("1", "2", "3", "4"), names, strict=True):
        text = text.replace(f'name = "{old}"', f"name = {json.dumps(new)}", 1)
    problem = tmp_path / "cr.toml"
    problem.write_text(text)
    changes, response = tmp_path / "changes.csv", tmp_path / "response.csv"
    r = cli("optimize", problem, "--band", "9", "13.5", "--variant", "clear-band",
            "--changes-csv", changes)  # fmt: skip
    assert r.code == 0, r.err
    with open(changes, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {row["mount"] for row in rows} == set(names)
    assert all(row["group"] in ("position", "stiffness", "orientation") for row in rows)
    assert cli("response", problem, "--points", "11", "--csv", response).code == 0
    with open(response, newline="") as fh:
        table = list(csv.reader(fh))
    assert len(table) == 12 and len({len(row) for row in table}) == 1
    assert any(names[1] in cell for cell in table[0]), table[0]
    from mountopt.io.csv_text import csv_record

    assert csv_record(["a", "b,c", 1.5]) == 'a,"b,c",1.5\n'  # without \r: minimal quoting


# --- 6, 7. unit strings pint cannot take, bounded before pint --------------------------------
BAD_UNITS = [
    ("length", "m)"),
    ("length", "()"),
    ("length", "m/0"),
    ("angle", "deg**0"),
    ("length", "m\\u0000"),
    ("length", "m**2**3**4**5"),  # hung: pint evaluates 2**(3**(4**5))
    ("length", "m^2^3"),
    ("length", "(((m)))"),
    ("stiffness", "N/mm**99"),
    ("length", "m" * 200),
]


@pytest.mark.parametrize(("kind", "unit"), BAD_UNITS)
def test_bad_unit_in_a_problem_file_is_one_line(cli, tmp_path, kind, unit):
    text = mountopt.shipped_problems()["v6_diesel"].read_text()
    path = tmp_path / "u.toml"
    path.write_text(f'[units]\n{kind} = "{unit}"\n\n' + text[text.index("[body]") :])
    r = cli("analyze", path)
    assert r.code == 2, r.err
    assert r.err.startswith(f"mountopt: error: {path}:2: units.{kind}: "), r.err
    assert "is not a unit" in r.err and len(r.err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "argv",
    [
        ["optimize", "v6_diesel", "--band", "9", "13.5", "--bound", "position=m/0"],
        ["optimize", "v6_diesel", "--band", "9", "13.5", "--bound", "position=m**2**3**4**5"],
        ["optimize", "v6_diesel", "--band", "9", "13.5", "--max-deflection", "z=5mm)"],
        ["optimize", "v6_diesel", "--band", "9", "13.5", "--round", "position=*"],
        ["analyze", "v6_diesel", "--tolerance", "position=/"],
        ["optimize", "v6_diesel", "--band", "9", "13.5", "--bound", "position=1e308km"],
        ["new", "--mass", "276.7 (kg", "--inertia", "1", "1", "1", "--mounts", "m.csv",
         "--out", "n.toml"],
    ],
)  # fmt: skip
def test_bad_unit_in_an_option_is_one_line(cli, tmp_path, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "m.csv").write_text("x,y,z,kc,kl,kf\n0,0,0,1,1,1\n")
    r = cli(*argv)
    assert r.code == 2, r.err
    assert len(r.err.strip().splitlines()) == 1 and "Traceback" not in r.err, r.err
    assert "is not a number with a unit" in r.err or "beyond floating point" in r.err, r.err


def test_unit_text_check():
    from mountopt.io.units import check_unit_text, unit_factor

    for good in ("mm", "N/mm", "kg*mm^2", "N*s/mm", "lbf/in", "rad", "m**-2", "kg*(m/s)^2"):
        assert check_unit_text(good) is None, good
    assert unit_factor("kg*mm^2", "inertia") == pytest.approx(1e-6)
    assert unit_factor("lbf/in", "stiffness") == pytest.approx(175.126835, rel=1e-8)
    assert check_unit_text("m**2**3**4**5") == "a power of a power"
    assert check_unit_text("m**(2)") == "a power that is not a plain number"
    assert check_unit_text("m\x00") == "a character no unit has"


# --- 9. names with TeX metacharacters in plots ------------------------------------------------
TEX_NAMES = ("$x^$", r"$\frac{$", "50$ & $", "4")


def test_plots_and_report_show_tex_metacharacters_literally(cli, tmp_path):
    pytest.importorskip("matplotlib")
    text = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    text = text.replace('name = "v6_diesel_idle"', 'name = "$x^$"', 1)
    for old, new in zip(("1", "2", "3", "4"), TEX_NAMES, strict=True):
        text = text.replace(f'name = "{old}"', f"name = {json.dumps(new)}", 1)
    problem = tmp_path / "tex.toml"
    problem.write_text(text)
    for what in ("spectrum", "mode", "response", "energy"):
        out = tmp_path / f"{what}.png"
        band = ["--band", "9", "13.5"] if what != "energy" else []
        r = cli("plot", problem, "--what", what, *band, "--out", out)
        assert r.code == 0 and out.stat().st_size > 1000, (what, r.err)  # drawn, not crashed
    r = cli("report", problem, "--band", "9", "13.5", "--samples", "100",
            "--out", tmp_path / "r.html")  # fmt: skip
    assert r.code == 0, r.err
    assert "$x^$" in (tmp_path / "r.html").read_text()  # the name shown as written
    from mountopt.plotting import plot_mode

    ax = plot_mode(mountopt.load_problem(problem), 1)
    assert ax.get_title().startswith(r"\$x^\$: mode 1")  # escaped: drawn literally
    labels = [t.get_text() for t in ax.texts]
    assert r"mount \$\frac{\$" in labels
    ax.figure.savefig(tmp_path / "m.png")  # draws every text


# --- 10, 14. counts capped before they take the machine ----------------------------------------
@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["response", "v6_diesel_idle", "--points", "100000000"], "above the limit of 1,000,000"),
        (["sweep", "v6_diesel", "--band", "9", "13.5", "--points", "1000000000", "--out",
          "big.csv"], "above the limit of 100,000"),
        (["optimize", "v6_diesel_idle", "--variant", "force", "--grid-points", "100000000"],
         "above the limit of 2,000"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--max-iter", "3000000000"],
         "max_iter = 3000000000 is above the limit of 1,000,000"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--max-iter",
          "99999999999999999999"], "above the limit of 1,000,000"),
    ],
)  # fmt: skip
def test_counts_are_capped(cli, tmp_path, monkeypatch, argv, said):
    monkeypatch.chdir(tmp_path)
    r = cli(*argv)
    assert r.code == 2 and said in r.err, r.err
    assert len(r.err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())  # refused before any file (or lock) was made


def test_response_cap_leaves_the_benchmark_size():
    """The benchmark's throughput case runs a million points: the cap is that."""
    from mountopt.analysis import response

    assert response.MAX_POINTS >= 1_000_000
    with pytest.raises(DesignError, match="above the limit"):
        response.frequency_response(
            mountopt.load_problem("v6_diesel_idle"), values=np.zeros(response.MAX_POINTS + 1)
        )


# --- 11. an undamped system through a resonance has no peak to give --------------------------
def _undamped_idle(tmp_path: Path) -> Path:
    text = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    text = "\n".join(line for line in text.splitlines() if not line.startswith("loss_factor"))
    text = text.replace("rpm = [600.0, 750.0]", "rpm = [400.0, 1100.0]")
    path = tmp_path / "undamped.toml"
    path.write_text(text)
    return path


def test_undamped_response_through_a_resonance_refuses_the_peak(cli, tmp_path):
    from mountopt.analysis.response import UnboundedResponseWarning, frequency_response

    path = _undamped_idle(tmp_path)
    system = mountopt.load_problem(path)
    # the peak depends on the grid (742 N at 201 points, 153,300 N at 20,001 before)
    with pytest.warns(UnboundedResponseWarning, match="mode 4 .* at 592.3 rpm"):
        coarse = frequency_response(system, points=201)
    f = mountopt.natural_frequencies(system)
    excited = {u.mode for u in coarse.unbounded}
    in_range = {k + 1 for k in range(6) if 400 <= 60 * f[k] <= 1100}
    assert in_range == {3, 4, 5, 6} and 4 in excited and excited <= in_range
    for u in coarse.unbounded:
        assert u.at == pytest.approx(60 * f[u.mode - 1], rel=1e-9)
        assert 400 <= u.at <= 1100
    r = cli("response", path, "--points", "201")
    assert r.code == 0, r.err
    assert "peak: unbounded (undamped: " in r.out and "peak RSS mount force" not in r.out
    assert not r.err  # said once, in the output
    d = json.loads(cli("response", path, "--json").out)
    assert d["peak_rss_mount_force_n"] is None and d["unbounded"]
    # damped, or undamped with no resonance in the range: a peak as before, no warning
    bounded = frequency_response(system, rpm=(100, 150))
    assert not bounded.unbounded and np.isfinite(bounded.peak()[0])
    damped = frequency_response(mountopt.load_problem("v6_diesel_idle"), rpm=(400, 1100))
    assert not damped.unbounded


# --- 12, 13. huge magnitudes in loads ---------------------------------------------------------
def _idle_with(excitation: str) -> str:
    text = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    head = text[: text.index("[[excitations]]")]
    return head + "[[excitations]]\n" + excitation + "\n[operating]\nrpm = [600.0, 750.0]\n"


@pytest.mark.parametrize(
    ("excitation", "said"),
    [
        ('name = "f"\nforce = [1e300, 0, 0]\norder = 1.0\n', "excitations[0].force (excitation f): its force"),
        ('name = "f"\nmoment = [0, 1e300, 0]\norder = 1.0\n', "excitations[0].moment"),
        ('name = "f"\nforce = [1, 0, 0]\npoint = [0, 1e300, 0]\norder = 1.0\n',
         "excitations[0].point (excitation f): its moment about the C.G."),
        ('name = "f"\nforce = [1, 0, 0]\norder = 1.0\namplitude = "speed_squared"\n'
         "reference_rpm = 1e-300\n", "speed_squared from reference_rpm = 1e-300"),
    ],
)  # fmt: skip
def test_huge_excitations_are_refused_naming_the_key(cli, tmp_path, excitation, said):
    path = tmp_path / "e.toml"
    path.write_text(_idle_with(excitation))
    for argv in (
        ["response", path],
        ["response", path, "--json"],
        ["optimize", path, "--variant", "force", "--starts", "1"],
        ["transient", path, "--rpm", "600", "700", "--duration", "0.5"],
    ):
        r = cli(*argv)
        assert r.code == 2, (argv, r.err)  # was "All-NaN slice encountered", a traceback
        assert said in r.err and len(r.err.strip().splitlines()) == 1, r.err


@pytest.mark.parametrize(
    "shock", [["--base-pulse", "0", "0", "1e308"], ["--shock-force", "0", "0", "1e308"],
              ["--shock-moment", "1e200", "0", "0"]]
)  # fmt: skip
def test_huge_shocks_are_refused(cli, shock):
    for extra in ([], ["--json"]):
        r = cli("transient", "v6_diesel_idle", *shock, *extra)
        assert r.code == 2 and "beyond any machine" in r.err, r.err  # was "nan N", exit 0
        assert len(r.err.strip().splitlines()) == 1


# --- 15. a design cell that is not a number ---------------------------------------------------
def test_pick_refuses_a_corrupt_design_cell(small_sweep, cli):
    import csv

    with open(small_sweep, newline="") as fh:
        rows = list(csv.reader(fh))
    column = rows[0].index("1.position.x")
    rows[1][column] = "abc"
    with open(small_sweep, "w", newline="") as fh:
        csv.writer(fh, lineterminator="\n").writerows(rows)
    r = cli("pick", small_sweep, "--point", "0", "--out", small_sweep.with_name("p.toml"))
    assert r.code == 2, r.err  # was a ValueError traceback
    assert r.err.strip() == (  # pick's own --force replaces NEW.toml: the hint names sweep's
        f"mountopt: error: {small_sweep}:2: 1.position.x: expected a number, got 'abc': a "
        "corrupt row (mountopt sweep --force starts over)"
    )
    r = cli("sweep", "v6_diesel", "--band", "9", "13.5", "--kind", "clearance", "--points", "2",
            "--starts", "1", "--min-energy-share", "50", "--out", small_sweep, "--resume")  # fmt: skip
    assert r.code == 2 and r.err.strip().endswith("a corrupt row (--force starts over)"), r.err


def test_pick_of_a_point_not_in_the_table_names_the_table(small_sweep, cli):
    r = cli("pick", small_sweep, "--point", "7", "--out", small_sweep.with_name("p.toml"))
    assert r.err.strip() == f"mountopt: error: {small_sweep}: no point 7 (points 0..1)", r.err


# --- 16. a --fix that names two things ---------------------------------------------------------
def test_ambiguous_fix_is_refused(cli, tmp_path):
    from mountopt.model.design import DesignSpace

    text = (
        mountopt.shipped_problems()["v6_diesel"].read_text().replace('name = "2"', 'name = "1.x"')
    )
    path = tmp_path / "amb.toml"
    path.write_text(text)
    r = cli("optimize", path, "--band", "9", "13.5", "--fix", "1.x")
    assert r.code == 2 and "fix '1.x' is ambiguous" in r.err, r.err  # was: fixed mount 1's x
    system = mountopt.load_problem(path)
    whole = DesignSpace(system, fix=["1.x.position", "1.x.stiffness", "1.x.orientation"])
    assert not [p for p in whole.parameters if p.mount == "1.x"]
    assert any(p.label == "1.position.x" for p in whole.parameters)
    one = DesignSpace(system, fix=["1.position"])  # not ambiguous: mount 1's positions
    assert not [p for p in one.parameters if p.mount == "1" and p.group == "position"]


# --- 17. a full disk names the file -------------------------------------------------------------
def _no_space(*args, **kwargs):
    import errno

    raise OSError(errno.ENOSPC, "No space left on device")  # as write() and fsync() raise it


@pytest.mark.parametrize(
    ("argv", "out"),
    [
        (["sweep", "v6_diesel", "--band", "9", "13.5", "--kind", "clearance", "--points", "2",
          "--starts", "1", "--out", "s.csv"], "s.meta.json"),
        (["report", "v6_diesel", "--band", "9", "13.5", "--samples", "100", "--out", "r.html"],
         "r.html"),
        (["response", "v6_diesel_idle", "--csv", "r.csv"], "r.csv"),
        (["transient", "v6_diesel_idle", "--rpm", "600", "700", "--duration", "0.5", "--csv",
          "t.csv"], "t.csv"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--out", "o.toml"], "o.toml"),
    ],
)  # fmt: skip
def test_a_full_disk_names_the_file(cli, tmp_path, monkeypatch, argv, out):
    from mountopt.io import atomic

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(atomic.os, "fsync", _no_space)  # the disk fills as the file is written
    r = cli(*argv)
    assert r.code == 2, r.err
    errors = [line for line in r.err.splitlines() if "error" in line]
    assert len(errors) == 1 and f"{out}: No space left on device" in errors[0], r.err
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left


def test_a_full_disk_names_the_plot_and_the_sweep_table(cli, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    from mountopt.io import atomic

    monkeypatch.chdir(tmp_path)
    with monkeypatch.context() as m:
        m.setattr(Figure, "savefig", _no_space)
        r = cli("plot", "v6_diesel", "--what", "spectrum", "--band", "9", "13.5", "--out", "p.png")
    assert r.code == 2 and r.err.strip() == "mountopt: error: p.png: No space left on device"

    class FullFile:  # rows appended to the table: the disk fills after the header
        def __init__(self, *args):
            pass

        write = flush = close = _no_space

    with monkeypatch.context() as m:
        m.setattr(atomic, "open_append", FullFile)
        r = cli("sweep", "v6_diesel", "--band", "9", "13.5", "--kind", "clearance", "--points",
                "2", "--starts", "1", "--out", "s.csv")  # fmt: skip
    assert r.code == 2 and r.err.strip().endswith("s.csv: No space left on device"), r.err


# --- 18. a sweep's --out that is a folder -------------------------------------------------------
@pytest.mark.parametrize("extra", [[], ["--force"], ["--resume"]])
def test_sweep_into_a_folder_is_refused_before_any_file(cli, tmp_path, extra):
    folder = tmp_path / "FOLDER"
    folder.mkdir()
    r = cli("sweep", "v6_diesel", "--band", "9", "13.5", "--kind", "clearance", "--points", "2",
            "--out", folder, *extra)  # fmt: skip
    assert (
        r.code == 2
        and r.err.strip() == f"mountopt: error: {folder}: is a folder, not a sweep table"
    )
    assert "--force" not in r.err  # it suggested --force, which wrote FOLDER.meta.json
    assert sorted(p.name for p in tmp_path.iterdir()) == ["FOLDER"]  # no .meta.json, no .lock


# --- 19. a script without a main guard, threads alive, jobs=2 -----------------------------------
def test_script_without_main_guard_is_told_what_to_do(tmp_path):
    script = tmp_path / "noguard.py"
    script.write_text(
        textwrap.dedent(
            """
            import threading, time
            import mountopt
            from mountopt.optimize import optimize

            threading.Thread(target=time.sleep, args=(60,), daemon=True).start()
            optimize(mountopt.load_problem("v6_diesel"), (9, 13.5), starts=4, jobs=2)
            """
        )
    )
    r = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert r.returncode != 0
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("mountopt.errors.SolverError: the worker processes for the starts"), last
    assert 'put its code under `if __name__ == "__main__":`, or use jobs=1' in last
    assert "BrokenProcessPool" not in r.stderr.splitlines()[-1]


# --- 20. the benchmark's usage errors are one line ---------------------------------------------
def test_bench_usage_error_is_one_line(cli):
    from mountopt.bench.runner import case_keys

    r = cli("bench", "--cases", "999")
    assert r.code == 2
    assert r.err.strip().splitlines() == [
        "mountopt bench: error: argument --cases: invalid choice: '999' (choose from "
        + ", ".join(f"'{k}'" for k in case_keys())  # the keys themselves: test_extension_points
        + ") (see mountopt bench --help)"
    ]


# --- 21. options that change nothing say so; tiny rates; a long Monte Carlo says how far ----
IGNORED = [
    (("optimize", "v6_diesel", "--band", "9", "13.5", "--rpm", "600", "900"),
     "--rpm is ignored: v6_diesel has no [[excitations]]"),
    (("optimize", "v6_diesel_idle", "--band", "9", "13.5", "--variant", "force", "--max-size",
      "1", "--point", "0", "0", "0"),
     "--point is ignored: it is the point of the acceleration measure; the measure is rss"),
    (("optimize", "v6_diesel", "--band", "9", "13.5", "--link-rates", "lateral=fore_aft"),
     "--link-rates is ignored: it ties axes of the rates group, which is not varied"),
    (("optimize", "v6_diesel", "--band", "9", "13.5", "--objective", "size_penalty"),
     "--objective is ignored: the penalty variant minimises its own objective (the paper's a F"),
    (("sweep", "v6_diesel", "--band", "9", "13.5", "--points", "2", "--starts", "1", "--jobs",
      "1", "--epsilon-on", "orientation", "--quiet", "--out", "s.csv"),
     "--epsilon-on is ignored: a weights sweep has no limit (--kind epsilon has)"),
]  # fmt: skip


@pytest.mark.parametrize(("argv", "said"), IGNORED)
def test_an_ignored_option_is_one_warning(cli, tmp_path, monkeypatch, argv, said):
    monkeypatch.chdir(tmp_path)
    solve = ("--max-iter", "30") if argv[0] == "optimize" else ()
    r = cli(*argv, *solve)
    assert r.code in (0, 1), r.err
    warnings = [line for line in r.err.splitlines() if "is ignored" in line]
    assert warnings == [f"mountopt: warning: {warnings[0].split(': ', 2)[2]}"], r.err
    assert said in warnings[0], r.err


def test_rpm_without_an_operating_section_is_used(cli, tmp_path):
    """Excitations but no [operating]: --rpm is the report's range (it was ignored, unsaid)."""
    text = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    path = tmp_path / "no_range.toml"
    path.write_text(text[: text.index("[operating]")] + text[text.index("[reference]") :])
    r = cli("optimize", path, "--band", "9", "13.5", "--rpm", "600", "750", "--json")
    assert r.code == 0 and "is ignored" not in r.err, r.err
    response = json.loads(r.out)["response"]
    with_range = cli("optimize", "v6_diesel_idle", "--band", "9", "13.5", "--json")
    assert response == json.loads(with_range.out)["response"]  # the file's range is 600-750


def test_used_options_do_not_warn():
    """The same options where the problem reads them: no line (no false alarms)."""
    from mountopt.optimize.problem import RedesignProblem

    v6, idle = mountopt.load_problem("v6_diesel"), mountopt.load_problem("v6_diesel_idle")
    used = [
        (RedesignProblem(v6, BAND, variant="clear-band", objective="size_penalty"), "objective"),
        (RedesignProblem(v6, BAND, vary=("rates",), link_rates=("lateral=fore_aft",)),
         "link_rates"),
        (RedesignProblem(idle, BAND, variant="force", max_size=1.0, measure="acceleration",
                         measure_point=(0.0, 0.0, 0.1)), "measure_point"),
        (RedesignProblem(idle, BAND, rpm=(600.0, 900.0)), "rpm"),  # the report's response
    ]  # fmt: skip
    for problem, name in used:
        assert problem.ignored_options([name]) == [], name
    unused = RedesignProblem(v6, BAND, objective="size_penalty", rpm=(600.0, 900.0))
    assert [line.split(" is ")[0] for line in unused.ignored_options(["rpm", "objective"])] == [
        "objective",
        "rpm",
    ]


def test_ignored_options_warn_in_the_api():
    from mountopt.errors import IgnoredOptionWarning
    from mountopt.optimize import optimize
    from mountopt.studies import sweep

    v6 = mountopt.load_problem("v6_diesel")
    with pytest.warns(IgnoredOptionWarning, match="^objective is ignored"):
        optimize(v6, BAND, objective="size_penalty", max_iter=30)
    with pytest.warns(IgnoredOptionWarning) as seen:
        sweep(v6, BAND, "weights", points=1, starts=1, epsilon_on="orientation",
              variant="clear-band")  # fmt: skip
    assert sorted(str(w.message).split(" is ")[0] for w in seen) == ["epsilon_on", "variant"]


@pytest.mark.parametrize("rate", ["1e-300", "5e-7"])
def test_tiny_rates_are_refused(cli, tmp_path, rate):
    text = mountopt.shipped_problems()["v6_diesel"].read_text()
    path = tmp_path / "tiny.toml"
    path.write_text(text.replace("[223667.0, 44733.0, 44733.0]", f"[{rate}, 44733.0, 0.0]"))
    r = cli("analyze", path)
    assert r.code == 2
    assert r.err.strip().splitlines() == [
        f"mountopt: error: {path}:21: mounts[0].stiffness (mount 1): compression rate {float(rate):g} N/m "
        "is below 1e-06 N/m: no mount is that soft (write 0 for no rate along an axis)"
    ]
    # a zero rate on one axis stays a valid mount (fore_aft above is 0)
    ok = tmp_path / "zero.toml"
    ok.write_text(text.replace("[223667.0, 44733.0, 44733.0]", "[223667.0, 44733.0, 0.0]"))
    assert cli("analyze", ok, "--samples", "0").code == 0


@pytest.mark.parametrize(
    ("line", "said"),
    [
        (
            "loss_factor = [1e300, 0.0, 0.0]",
            "loss_factor (mount 1): 1e+300 is above 10, beyond any mount",
        ),
        ("damping = [1e300, 0.0, 0.0]", "damping (mount 1): 1e+300 N s/m is above 1e+09 N s/m"),
    ],
)
def test_damping_beyond_any_mount_is_refused(cli, tmp_path, line, said):
    """Found by the fuzz: a loss factor of 1e300 gave an All-NaN traceback after the solve,
    damping of 1e300 forces of 1e31 N from a 1 N m torque."""
    text = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    path = tmp_path / "d.toml"
    path.write_text(text.replace("loss_factor = 0.1", line, 1))
    for argv in (("response", path), ("optimize", path, "--band", "9", "13.5")):
        r = cli(*argv)
        assert r.code == 2 and said in r.err and len(r.err.strip().splitlines()) == 1, r.err


@pytest.mark.parametrize(
    ("old", "new", "said"),
    [
        ("mass = 276.70", "mass = 1e-320", "body.mass: 9.99989e-321 kg is below 1e-09 kg"),
        ("inertia = [[15.80", "inertia = [[1e-22, 0, 0], [0, 1e-22, 0], [0, 0, 1e-22]]\n#",
         "body.inertia: smallest principal moment 1e-22 kg m^2 is below 1e-21"),
    ],
)  # fmt: skip
def test_a_body_below_a_microgram_is_refused(cli, tmp_path, old, new, said):
    """Found by the fuzz: a mass of 1e-320 kg made every eigen solve a LinAlgError traceback."""
    text = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    path = tmp_path / "m.toml"
    text = text.replace(old, new, 1)
    if "inertia" in said:  # the old matrix's next two rows become comments
        text = text.replace("           [0.80, 11.64", "#", 1).replace("           [-0.90", "#", 1)
    path.write_text(text)
    plot = ("plot", path, "--what", "mode", "--out", tmp_path / "m.png")
    for argv in (("analyze", path), ("response", path), plot):
        r = cli(*argv)
        assert r.code == 2 and said in r.err and len(r.err.strip().splitlines()) == 1, r.err


def test_a_response_beyond_floating_point_is_refused(monkeypatch):
    """The response's own guard, behind the load's limits (here lifted)."""
    import dataclasses

    from mountopt.analysis import frequency_response
    from mountopt.model import system as system_module

    monkeypatch.setattr(system_module, "MAX_LOSS_FACTOR", math.inf)
    idle = mountopt.load_problem("v6_diesel_idle")
    mounts = tuple(
        dataclasses.replace(m, loss_factor=(1e300, 0.0, 0.0)) if i == 2 else m
        for i, m in enumerate(idle.mounts)
    )  # the fuzz's case: one axis of one mount
    huge = dataclasses.replace(idle, mounts=mounts)
    with pytest.raises(DesignError, match="the forced response is beyond floating point"):
        frequency_response(huge, points=21)


def test_sag_beyond_floating_point_is_a_note_not_a_numpy_warning():
    import warnings

    from mountopt.model.plausibility import plausibility_notes
    from mountopt.model.system import Body, Mount, MountSystem

    body = Body(mass=1e300, inertia=np.eye(3).tolist(), gravity=(0.0, 0.0, -9.81))
    mounts = [
        Mount(name=str(i), position=p, stiffness=(1e3, 1e3, 1e3), orientation=(0.0, 0.0, 0.0))
        for i, p in enumerate([(1, 1, -1), (-1, 1, -1), (1, -1, -1), (-1, -1, -1)])
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a raw numpy RuntimeWarning fails the test
        notes = plausibility_notes(MountSystem(name="huge", body=body, mounts=mounts))
    assert any("static sag under the weight is beyond floating point" in n for n in notes)


def test_a_long_monte_carlo_says_how_far_it_is(cli, monkeypatch):
    from mountopt.analysis import montecarlo

    monkeypatch.setattr(montecarlo, "PROGRESS_EVERY_S", 0.0)  # every chunk counts as long
    monkeypatch.setattr(montecarlo, "CHUNK_VALUES", 12 * 1000)  # 1,000 samples a chunk
    r = cli("analyze", "v6_diesel", "--samples", "3000")
    assert r.code == 0, r.err
    progress = [line for line in r.err.splitlines() if "Monte Carlo:" in line]
    assert [p.split(" samples")[0] for p in progress] == [
        "mountopt: Monte Carlo: 1,000 of 3,000",
        "mountopt: Monte Carlo: 2,000 of 3,000",
    ], r.err


def test_the_rate_basis_is_reused_with_the_same_answers():
    """Rates-only chunks share one basis per system (2,000 mounts: 300 chunks spent 120 s
    rebuilding it); the answers equal a basis built afresh for every chunk."""
    from mountopt.analysis import batch
    from mountopt.analysis.montecarlo import monte_carlo

    v6 = mountopt.load_problem("v6_diesel")
    reused = monte_carlo(v6, samples=4000, seed=3).frequencies_hz
    built = batch._rate_basis(v6, np.linalg.inv(np.linalg.cholesky(v6.mass_matrix())))
    assert batch._rate_basis(v6, None) is built  # the system alone keys it
    fresh = []
    original = batch._rate_basis

    def afresh(system, linv):
        batch._last_basis = None
        fresh.append(1)
        return original(system, linv)

    try:
        batch._rate_basis = afresh
        again = monte_carlo(v6, samples=4000, seed=3).frequencies_hz
    finally:
        batch._rate_basis = original
    assert fresh and np.array_equal(reused, again)


# --- fuzz: metadata that names modules (item 1's class) ---------------------------------------
CLASS_PATHS = [
    "evilmod:X",
    "this:X",
    "os:system",
    "builtins:eval",
    "subprocess:Popen",
    "mountopt.__main__:main",
    "mountopt.criteria:NoSuchCriterion",
    "mountopt.criteria.frequencies:ModeOrder",
    "mountopt.criteria:MinEnergyShare",
    "mountopt.criteria.frequencies:MinEnergyShare",
    ".evilmod:X",
    "evilmod",
    ":X",
    "mountopt..criteria:X",
    "mountopt/criteria:X",
    "mountopt.criteria:__class__",
    "mountopt.criteria:CLI_CRITERIA",
]
MODULE_TEXT = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_.:/-0123456789 $,\n\\", max_size=24)


@pytest.mark.slow
@settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    path=st.one_of(st.sampled_from(CLASS_PATHS), MODULE_TEXT),
    where=st.sampled_from(["criterion", "variant_module", "variant"]),
)
def test_fuzz_metadata_naming_code(small_sweep, path, where):
    """Whatever a sweep's metadata names, ``pick`` reads it as data: a one-line error or a
    design, no module outside mountopt imported, the planted module never run."""
    import contextlib
    import io

    from mountopt.cli import main

    folder = small_sweep.parent
    _evil_module(folder, "evilmod")
    before = set(sys.modules)

    def edit(p):
        if where == "criterion":
            p["constraints"][0]["class"] = path
        elif where == "variant_module":
            p.update(variant="evil-variant", variant_module=path)
        else:
            p["variant"] = path

    table = _hostile_copy(small_sweep, "F", edit)
    out = folder / "f.toml"
    out.unlink(missing_ok=True)
    err = io.StringIO()
    old_path = list(sys.path)
    sys.path.insert(0, str(folder))  # importable, as from `python -m` in the folder
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = main(["pick", str(table), "--point", "0", "--out", str(out)])
    finally:
        sys.path[:] = old_path
    assert code in (0, 2), err.getvalue()
    lines = err.getvalue().strip().splitlines()
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith("mountopt: error: "), lines
    else:
        assert out.exists()
    assert not (folder / MARKER).exists()
    new = {m.split(".")[0] for m in set(sys.modules) - before}
    assert new <= {"mountopt"}, new
