"""What a new user trips over (issue 28): silent traps now warn and name the fix, and values
that could not be typed now can."""

import numpy as np
import pandas as pd
import pytest

import mountopt
from mountopt.cli import build_parser


def _csv(tmp_path, orientation=True, name="mounts.csv"):
    """The V-6's mount table (Table 1) in mm and N/mm, with or without its angles."""
    header = "name,x [mm],y [mm],z [mm],compression [N/mm],lateral [N/mm],fore_aft [N/mm]"
    header += ",theta_x,theta_y,theta_z" if orientation else ""
    rows = []
    for m in mountopt.load_problem("v6_diesel").mounts:
        cells = [*(1e3 * np.asarray(m.position)), *(np.asarray(m.stiffness) / 1e3)]
        cells += list(m.orientation) if orientation else []
        rows.append(",".join([m.name, *(f"{c:.12g}" for c in cells)]))
    path = tmp_path / name
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


# the V-6's inertia (Table 1) as CAD exports it, in kg mm^2
V6_INERTIA_KG_MM2 = ["15.8e6kg*mm^2", "11.64e6kg*mm^2", "15.69e6kg*mm^2"]
V6_PRODUCTS_KG_MM2 = ["0.8e6kg*mm^2", "-900000kg*mm^2", "3.2e6kg*mm^2"]


# --- item 5: negative values with units or exponents ---------------------------------------
def test_negative_values_with_units_are_values_not_options(tmp_path, cli):
    out = tmp_path / "engine.toml"
    r = cli("new", "--mounts", _csv(tmp_path), "--mass", "276.7",
            "--inertia", *V6_INERTIA_KG_MM2, *V6_PRODUCTS_KG_MM2, "--out", out)  # fmt: skip
    assert r.code == 0, r.err
    f0 = mountopt.natural_frequencies(mountopt.load_problem("v6_diesel"))
    np.testing.assert_allclose(mountopt.natural_frequencies(mountopt.load_problem(out)), f0)
    r = cli("new", "--mounts", _csv(tmp_path), "--mass", "276.7", "--inertia", "15.8", "11.64",
            "15.69", "--cg", "-12mm", "0", "-1.5e-3", "--out", out, "--force")  # fmt: skip
    assert r.code == 0, r.err
    assert mountopt.load_problem(out).body.cg == pytest.approx((-0.012, 0.0, -0.0015))


def test_every_command_parses_negative_exponents():
    args = build_parser().parse_args(
        ["optimize", "v6_diesel", "--band", "9", "13.5", "--point", "-1e-3", "-.5", "-2E-2"]
    )
    assert args.point == [-1e-3, -0.5, -2e-2]
    args = build_parser().parse_args(["transient", "v6_diesel", "--shock-force", "-1e3", "0", "0"])
    assert args.shock_force == [-1000.0, 0.0, 0.0]
    with pytest.raises(SystemExit):  # an unknown option is still one
        build_parser().parse_args(["analyze", "v6_diesel", "--bandd", "9", "13.5"])


# --- item 1: the weight across the compression axes ---------------------------------------
def test_a_table_without_angles_warns_and_names_the_fix(tmp_path, cli):
    out = tmp_path / "engine.toml"
    r = cli("new", "--mounts", _csv(tmp_path, orientation=False), "--body", "v6_diesel",
            "--out", out)  # fmt: skip
    assert r.code == 0, r.err
    warning = [line for line in r.err.splitlines() if "warning" in line]
    assert len(warning) == 1 and "mostly in shear" in warning[0]
    assert "compression axis is body X" in warning[0] and "theta_y = -90" in warning[0]
    assert "fore/aft rates" in warning[0]
    with pytest.warns(mountopt.errors.PlausibilityWarning, match="mostly in shear"):
        mountopt.load_problem(out)  # and so does every command that reads the file
    r = cli("new", "--mounts", _csv(tmp_path), "--body", "v6_diesel", "--out", out, "--force")
    assert r.code == 0 and "warning" not in r.err  # Table 1's angles: no note
    assert "compression axis is body X" in cli("new", "--help").out.replace("\n", " ")


def test_the_app_shows_the_same_note_for_an_uploaded_table(tmp_path):
    from mountopt.app.workbench import Workbench

    data = _csv(tmp_path, orientation=False).read_bytes()
    wb = Workbench.from_upload(data, "mounts.csv", current=mountopt.load_problem("v6_diesel"))
    assert any("mostly in shear" in n and "theta_y = -90" in n for n in wb.notes)


@pytest.mark.parametrize("name", sorted(mountopt.shipped_problems()))
def test_no_shipped_problem_is_loaded_in_shear(name):
    from mountopt.model.plausibility import plausibility_notes

    assert not [n for n in plausibility_notes(mountopt.load_problem(name)) if "shear" in n]


def test_mounts_with_equal_rates_have_no_axis_to_get_wrong():
    from mountopt.model.plausibility import plausibility_notes

    v6 = mountopt.load_problem("v6_diesel")
    flat = [m.replace(orientation=(0.0, 0.0, 0.0)) for m in v6.mounts]
    assert any("shear" in n for n in plausibility_notes(v6.replace(mounts=tuple(flat))))
    round_ = [m.replace(stiffness=(m.stiffness[0],) * 3) for m in flat]
    assert not any("shear" in n for n in plausibility_notes(v6.replace(mounts=tuple(round_))))


# --- item 2: a band in rpm typed as Hz; a band in rpm ------------------------------------
def test_a_band_far_above_every_mode_warns_rpm(cli):
    import json

    r = cli("optimize", "v6_diesel", "--band", "600", "750", "--json")  # the input
    assert r.code == 0  # a warning, never fatal: the answer is what was asked
    warning = [line for line in r.err.splitlines() if "warning" in line]
    assert len(warning) == 1 and "far above every natural frequency" in warning[0]
    assert "rpm?" in warning[0] and "divide by 60 per order" in warning[0]
    assert "10-12.5 Hz at order 1" in warning[0] and "--band 600rpm 750rpm --order N" in warning[0]
    assert json.loads(r.out)["problem"]["band"] == [600.0, 750.0]
    r = cli("analyze", "v6_diesel", "--band", "9", "13.5", "--samples", "0")
    assert r.code == 0 and "warning" not in r.err


def test_a_band_in_rpm_at_an_order_is_the_band_in_hz(cli):
    import json

    def band(*argv):
        r = cli("optimize", "v6_diesel", *argv, "--vary", "orientation", "--json")
        assert r.code == 0, r.err
        return json.loads(r.out)["problem"]["band"], r.err

    assert band("--band", "600rpm", "750rpm", "--order", "1") == ([10.0, 12.5], "")
    assert band("--band", "300rpm", "375 rpm", "--order", "2")[0] == [10.0, 12.5]
    assert band("--band", "10Hz", "0.0125kHz")[0] == [10.0, 12.5]
    r = cli("analyze", "v6_diesel_idle", "--band", "600rpm", "750rpm", "--samples", "1000")
    assert r.code == 0 and "at engine order 1 (of crank_torque" in r.err  # the file's order
    assert "probability that some frequency lies in 10-12.5 Hz" in r.out


@pytest.mark.parametrize(
    ("problem", "argv", "message"),
    [
        ("v6_diesel", ["--band", "600rpm", "750rpm"], "add --order N (f = N rpm / 60)"),
        ("compressor_four_mounts", ["--band", "600rpm", "750rpm"], "orders 1, 2: choose one"),
        ("v6_diesel", ["--band", "9", "750rpm"], "both ends in Hz or both in rpm"),
        ("v6_diesel", ["--band", "9", "13.5", "--order", "2"], "--band 9 13.5 is Hz"),
        ("v6_diesel", ["--band", "9mm", "13.5"], "'9mm' is not a frequency or an engine speed"),
        ("v6_diesel", ["--band", "600rpm", "750rpm", "--order", "0"], "--order must be positive"),
    ],
)
def test_bad_bands_are_one_line_errors(cli, tmp_path, problem, argv, message):
    for command in (["analyze", problem], ["plot", problem, "--out", tmp_path / "x.png"]):
        r = cli(*command, *argv)
        assert r.code == 2 and message in r.err and len(r.err.strip().splitlines()) == 1, r.err


# --- item 3: the sign of products of inertia --------------------------------------------
def test_products_of_inertia_cad_or_tensor(tmp_path, cli):
    v6 = mountopt.load_problem("v6_diesel")
    tensor = ["15.8", "11.64", "15.69", "0.8", "-0.9", "3.2"]
    out = tmp_path / "engine.toml"

    def new(*argv):
        r = cli("new", "--mounts", _csv(tmp_path), "--mass", "276.7", "--inertia", *argv,
                "--out", out, "--force")  # fmt: skip
        assert r.code == 0, r.err
        return mountopt.load_problem(out), r.err

    system, err = new(*tensor)  # the default: the tensor, said once
    assert np.array_equal(system.body.inertia, v6.body.inertia)
    assert "products of inertia read as the tensor's entries" in err and "--products cad" in err
    system, err = new(*tensor, "--products", "tensor")
    assert np.array_equal(system.body.inertia, v6.body.inertia) and "note" not in err
    cad = tensor[:3] + [str(-float(v)) for v in tensor[3:]]  # the V-6 as +integral x y dm
    system, err = new(*cad, "--products", "cad")
    assert np.array_equal(system.body.inertia, v6.body.inertia) and "note" not in err
    system, _ = new(*tensor, "--products", "cad")  # the wrong convention: a valid tensor
    f, f0 = mountopt.natural_frequencies(system), mountopt.natural_frequencies(v6)
    assert np.abs(f - f0).max() == pytest.approx(0.59, abs=0.005)  # the README's figure
    assert np.argmax(np.abs(f - f0)) == 5 and f[5] == pytest.approx(15.86, abs=0.005)
    assert "J_xy = -integral of x y dm" in cli("new", "--help").out.replace("\n", " ")


def test_the_schema_and_files_state_the_convention(tmp_path):
    from mountopt.io.schema import PROBLEM

    assert "J_xy = -integral of x y dm" in PROBLEM.comments()["body.inertia"]
    mountopt.save_problem(mountopt.load_problem("v6_diesel"), tmp_path / "v6.toml")
    assert "J_xy = -integral of x y dm" in (tmp_path / "v6.toml").read_text()


# --- item 9: pick writes on optimize --out's grid, checked again --------------------------
def test_pick_writes_on_the_grid_and_checks_it(tmp_path, cli):
    import tomllib

    table = tmp_path / "e5.csv"
    r = cli("sweep", "v6_diesel", "--band", "9", "13.5", "--kind", "epsilon", "--points", "5",
            "--starts", "1", "--out", table, "--quiet")  # fmt: skip
    assert r.code == 0, r.err
    assert not (tmp_path / "e5.csv.lock").exists()  # item 11: the lock went with its writer
    out = tmp_path / "p4.toml"
    r = cli("pick", table, "--point", "4", "--out", out)  # clears the band by 0.001 Hz
    assert r.code == 0 and "rounded to 0.01 mm, 1 N/m, 0.001 deg" in r.out, r.err
    data = tomllib.loads(out.read_text())
    for m in data["mounts"]:  # on the grid: no 17 digits, no -5.7e-16 deg
        assert all(round(v, 5) == v for v in m["position"])
        assert all(round(v, 3) == v for v in m["orientation"])
        assert all(float(v).is_integer() for v in m["stiffness"])
    f = mountopt.natural_frequencies(mountopt.load_problem(out))
    assert not np.any((f > 9) & (f < 13.5))
    r = cli("pick", table, "--point", "4", "--out", tmp_path / "coarse.toml",
            "--round", "position=1mm")  # fmt: skip
    assert r.code == 1 and not (tmp_path / "coarse.toml").exists()
    assert "did not write" in r.err and "band clearance" in r.err and "9 .. 13.5" in r.err
    # a point on its S limit: rounded inwards (issue 29 item 4), so written rounded, within it
    r = cli("pick", table, "--point", "1", "--out", tmp_path / "p1.toml")
    assert r.code == 0 and "every criterion the point met still met" in r.out, r.err
    from mountopt.model.design import DesignSpace
    from mountopt.optimize import size_penalty

    epsilon = float(pd.read_csv(table).set_index("point").loc[1, "epsilon"])
    written = mountopt.load_problem(tmp_path / "p1.toml")
    E = DesignSpace(mountopt.load_problem("v6_diesel")).changes_of(written, exact=False)
    assert size_penalty(E) <= epsilon * (1 + 1e-7)


# --- item 11: the lock file goes with its writer, safely ------------------------------------
def test_a_finished_writer_removes_its_lock_file(tmp_path):
    from mountopt.io.atomic import OutputLockedError, exclusive_lock

    out, lock = tmp_path / "t.csv", tmp_path / "t.csv.lock"
    with exclusive_lock(out):
        assert lock.exists()
        second = pytest.raises(OutputLockedError, match=r"or choose another out=\.\.\.$")
        with second, exclusive_lock(out):
            pass  # a second writer: refused, and it leaves the first one's file alone
        assert lock.exists()
    assert not lock.exists()
    lock.write_text("12345")  # a killed run's file, no lock held: taken, then removed
    with exclusive_lock(out):
        assert lock.read_text() == str(__import__("os").getpid())
    assert not lock.exists()


def test_a_lock_of_a_removed_lock_file_does_not_count(tmp_path, monkeypatch):
    """The race of removing a locked file: B opens the lock file, A finishes (removes it and
    lets go), C creates a new one and locks it, B gets the lock of A's removed file. B must
    see that the path is no longer its file, open it again and find C there."""
    import fcntl
    import os

    from mountopt.io.atomic import OutputLockedError, exclusive_lock

    out, lock = tmp_path / "t.csv", tmp_path / "t.csv.lock"
    a = exclusive_lock(out)
    a.__enter__()
    real = fcntl.flock
    held = []

    def flock(fd, operation):
        if not held:  # B has opened A's file and is about to lock it
            a.__exit__(None, None, None)
            c = os.open(lock, os.O_RDWR | os.O_CREAT)
            real(c, fcntl.LOCK_EX | fcntl.LOCK_NB)
            held.append(c)
        return real(fd, operation)

    monkeypatch.setattr(fcntl, "flock", flock)
    with pytest.raises(OutputLockedError, match="another mountopt process"), exclusive_lock(out):
        pass
    os.close(held[0])


# --- item 11: messages ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["optimize", "v6_diesel", "--variant", "clear-band"], "the clear-band variant needs a band"),
        (["optimize", "v6_diesel_idle", "--variant", "force", "--robust-stiffness", "10"],
         "--robust-stiffness needs a band"),
        (["sweep", "v6_diesel", "--kind", "epsilon", "--out", "e.csv"], "the epsilon sweep needs a band"),
    ],
)  # fmt: skip
def test_a_missing_band_names_what_needs_it_and_the_flag(cli, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    r = cli(*argv)
    assert r.code == 2 and message in r.err and "--band LO HI" in r.err, r.err
    assert "band=" not in r.err and "robust_clearance" not in r.err  # the API's words
    assert "penalty variant" not in r.err and len(r.err.strip().splitlines()) == 1


def test_an_unknown_option_gets_its_command_and_a_suggestion(cli):
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--varient", "clear-band")
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1
    assert r.err.startswith("mountopt optimize: error: unrecognized arguments: --varient")
    assert "did you mean '--variant'?" in r.err and "(see mountopt optimize --help)" in r.err


def test_analyze_of_a_symmetric_design_says_no_sensitivity_warning(cli, tmp_path):
    square = mountopt.MountSystem(
        mountopt.Body(80.0, np.diag([3.0, 3.0, 4.0])),
        tuple(
            mountopt.Mount(str(i), (x, y, 0.0), (1e5, 3e4, 3e4), (0.0, -90.0, 0.0))
            for i, (x, y) in enumerate([(0.2, 0.2), (0.2, -0.2), (-0.2, 0.2), (-0.2, -0.2)])
        ),
    )
    mountopt.save_problem(square, tmp_path / "square.toml")
    r = cli("analyze", tmp_path / "square.toml", "--samples", "2000")
    assert r.code == 0 and "warning" not in r.err, r.err  # nobody asked for sensitivities
    assert "modes 1, 2, 5, 6: repeated frequencies have no first-order effect" in r.out
    from mountopt.analysis.sensitivity import frequency_sensitivities

    with pytest.warns(mountopt.errors.MountoptWarning, match=r"modes 1 and 2, 5 and 6"):
        sens = frequency_sensitivities(square)  # asked for: said, and NaN
    assert sens[[1, 2, 5, 6]].isna().all().all() and sens[[3, 4]].notna().all().all()


def test_the_monte_carlo_header_says_what_is_drawn(cli):
    r = cli("analyze", "v6_diesel", "--samples", "1000")
    assert "Monte Carlo: 1000 samples, every rate +-15 % (uniform)" in r.out
    r = cli("analyze", "v6_diesel", "--samples", "1000", "--tolerance", "stiffness=10",
            "position=2mm", "orientation=1", "--distribution", "normal")  # fmt: skip
    assert (
        "every rate 10 %, every position coordinate 2 mm, every angle 1 deg "
        "(normal: standard deviations)" in r.out
    )


def test_a_bad_mount_is_named_as_the_tables_name_it(tmp_path, cli, v6_text):
    bad = tmp_path / "bad.toml"
    bad.write_text(v6_text.replace("stiffness = [217167.0", "stiffness = [-217167.0"))
    r = cli("analyze", bad)
    assert r.code == 2 and ": mounts[2].stiffness (mount 3): compression rate" in r.err


def test_the_papers_redesigns_name_ry_as_v6_diesel_does():
    names = {
        name: set(mountopt.analyze(mountopt.load_problem(name)).dominant_dof["name"])
        for name in ("v6_diesel", "v6_diesel_paper_allfree", "v6_diesel_paper_orientation")
    }
    for found in names.values():
        assert "pitch (ry)" not in found
    assert (
        "crank roll (ry)" in names["v6_diesel"]
        and "crank roll (ry)" in names["v6_diesel_paper_allfree"]
    )


# --- item 12: new --dimensions --crank-axis -------------------------------------------------
def test_new_takes_the_box_and_the_crank_axis(tmp_path, cli):
    out = tmp_path / "engine.toml"
    r = cli("new", "--mounts", _csv(tmp_path), "--mass", "276.7", "--inertia", "15.8", "11.64",
            "15.69", "0.8", "-0.9", "3.2", "--products", "tensor", "--dimensions", "600mm",
            "700mm", "600mm", "--crank-axis", "y", "--out", out)  # fmt: skip
    assert r.code == 0 and "warning" not in r.err, r.err
    system = mountopt.load_problem(out)
    v6 = mountopt.load_problem("v6_diesel")
    assert system.body.dimensions == pytest.approx((0.6, 0.7, 0.6))
    assert system.body.crank_axis == v6.body.crank_axis == (0.0, 1.0, 0.0)
    assert list(mountopt.analyze(system).dominant_dof["name"]) == list(
        mountopt.analyze(v6).dominant_dof["name"]
    )  # "crank roll (ry)", as the shipped V-6
    r = cli("new", "--mounts", _csv(tmp_path), "--body", "v6_diesel", "--dimensions", "60mm",
            "70mm", "60mm", "--crank-axis", "0", "0.5", "0", "--out", out, "--force")  # fmt: skip
    assert r.code == 0 and "radius of gyration" in r.err  # a box too small for the inertia
    with pytest.warns(mountopt.errors.PlausibilityWarning, match="radius of gyration"):
        assert mountopt.load_problem(out).body.crank_axis == (0.0, 1.0, 0.0)
    for bad, message in ((["q"], "takes x, y or z or three numbers"),
                         (["0", "0", "0"], "must not be the zero vector")):  # fmt: skip
        r = cli("new", "--mounts", _csv(tmp_path), "--body", "v6_diesel", "--crank-axis", *bad,
                "--out", tmp_path / "x.toml")  # fmt: skip
        assert r.code == 2 and message in r.err and len(r.err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--starts", "0"],
         "--starts must be a positive integer, got 0"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--seed", "-1"],
         "--seed must be a non-negative integer, got -1"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--margin-rpm", "-1"],
         "--margin-rpm must be a non-negative finite number, got -1.0"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--max-size", "-1"],
         "--max-size must be a non-negative finite number, got -1.0"),
        (["sweep", "v6_diesel", "--band", "9", "13.5", "--jobs", "0", "--out", "s.csv"],
         "--jobs must be a positive integer, got 0"),
        (["sweep", "v6_diesel", "--band", "9", "13.5", "--continuation", "--jobs", "2", "--out",
          "s.csv"], "--continuation runs the points in order: use --jobs 1"),
        (["sweep", "v6_diesel", "--band", "9", "13.5", "--kind", "epsilon", "--epsilon-on",
          "positon", "--out", "s.csv"], "unknown --epsilon-on 'positon'; did you mean 'position'?"),
        (["update", "v6_diesel", "--measured", "v6_diesel_table3", "--starts", "0"],
         "--starts must be a positive integer, got 0"),
        (["update", "v6_diesel", "--measured", "v6_diesel_table3", "--fit", "rate"],
         "--fit: unknown group 'rate'; did you mean 'rates'?"),
        (["update", "v6_diesel", "--measured", "v6_diesel_table3", "--prior", "rate=0.3"],
         "--prior: unknown group 'rate'; did you mean 'rates'?"),
        (["update", "v6_diesel", "--measured", "v6_diesel_table3", "--fix", "mass"],
         "--fix 'mass': unknown mount 'mass'; did you mean 'body.mass'?"),
        (["analyze", "v6_diesel", "--band", "9", "13.5", "--tolerance", "stiffness=10%",
          "--distribution", "gauss"], "--distribution must be 'uniform' or 'normal', got 'gauss'"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "reliability"],
         "no uncertainty: give --tolerance NAME=VALUE (stiffness=PCT position=LEN "
         "orientation=DEG) or --covariance FILE"),
        (["plot", "v6_diesel", "--what", "mode", "--mode", "7", "--out", "m.png"],
         "--mode must be 1..6, got 7"),
        (["optimize", "v6_diesel_idle", "--variant", "force", "--max-size", "1", "--measure", "rms"],
         "unknown --measure 'rms'; did you mean 'rss'?"),
        (["optimize", "v6_diesel_idle", "--variant", "force", "--max-size", "1", "--measure",
          "mount:9"], "--measure mount:9: unknown mount '9'; valid choices: '1', '2', '3', '4'"),
        (["report", "v6_diesel", "--out", "r.html", "--samples", "-1"],
         "--samples must be an integer >= 0, got -1"),  # 0 is none: was "positive", as a tuple
    ],
)  # fmt: skip
def test_a_bad_count_or_choice_names_its_flag(cli, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    r = cli(*argv)
    assert r.code == 2 and r.err.strip() == f"mountopt: error: {message}", r.err
    assert not list(tmp_path.iterdir())  # refused before any file


def test_a_control_character_in_a_name_is_named_once(cli, tmp_path):
    text = mountopt.shipped_problems()["v6_diesel"].read_text()
    path = tmp_path / "cr.toml"
    path.write_text(
        text.replace('name = "2"', 'name = "left\\rfront"').replace('name = "3"', 'name = "a\\tb"')
    )
    r = cli("analyze", path)
    warned = [line for line in r.err.splitlines() if "warning" in line]
    assert r.code == 0 and warned == [
        f"mountopt: warning: {path}: mount name 'left\\rfront' holds a control character (and 1 "
        "more name): a terminal's table garbles it, plots show it escaped"
    ], r.err


def test_a_table_another_sweep_writes_names_the_flag(cli, tmp_path):
    from mountopt.io.atomic import exclusive_lock

    out = tmp_path / "t.csv"
    with exclusive_lock(out):
        r = cli("sweep", "v6_diesel", "--band", "9", "13.5", "--points", "2", "--out", out)
    assert r.code == 2 and r.err.strip().endswith("or choose another --out FILE.csv"), r.err


@pytest.mark.parametrize(
    "argv",
    [
        ["optimize", "v6_diesel", "--band", "9", "13.5", "--changes-csv", "out/"],
        ["optimize", "v6_diesel", "--band", "9", "13.5", "--out", "out/"],
        ["sweep", "v6_diesel", "--band", "9", "13.5", "--points", "2", "--out", "out/"],
        ["update", "v6_diesel", "--measured", "v6_diesel_table3", "--out", "out/"],
    ],
)
def test_an_output_named_as_a_folder_is_refused_not_written_as_a_file(
    cli, tmp_path, monkeypatch, argv
):
    monkeypatch.chdir(tmp_path)  # Path("out/") is Path("out"): a file 'out' was written
    r = cli(*argv)
    assert r.code == 2 and r.err.strip() == (
        "mountopt: error: out/: names a folder (a trailing /), not a file"
    ), r.err
    assert not list(tmp_path.iterdir())
