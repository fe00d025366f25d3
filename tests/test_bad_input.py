"""Bad problem files: one line naming the file and key, a mountopt error, CLI exit status 2."""

import re

import pytest

import mountopt
from mountopt.errors import ProblemFileError

MOUNT1 = "position = [-0.225, -0.309, -0.199]"


def replace(old, new, count=1):
    def edit(text):
        assert old in text, old
        return text.replace(old, new, count)

    return edit


def singular_only_vertical(text):
    # every mount only has a vertical rate: x, y and yaw are free
    head = text.split("[[mounts]]")[0]
    mounts = "".join(
        f'\n[[mounts]]\nname = "{i}"\nposition = [{x}, {y}, -0.2]\n'
        "stiffness = [2e5, 0.0, 0.0]\norientation = [0.0, -90.0, 0.0]\n"
        for i, (x, y) in enumerate([(0.3, 0.3), (0.3, -0.3), (-0.3, 0.3), (-0.3, -0.3)])
    )
    return head.split("[reference]")[0] + mounts


def single_mount_at_cg(text):
    head = text.split("[[mounts]]")[0]
    return head + "\n[[mounts]]\nposition = [0.0, 0.0, 0.0]\nstiffness = [1e5, 1e5, 1e5]\n"


XY_YAW = "(translation along x|translation along y|rotation about z)"
ROT = "rotation about [xyz]"

CASES = {
    "not_toml": (replace("mass = 276.70", "mass = = 276.70"), "", r"not valid TOML"),
    "missing_key": (replace("mass = 276.70", "# no mass"), "body.mass", r"missing key"),
    "missing_body": (
        lambda t: t.replace("[body]", "[bodyx]"),
        "bodyx",
        r"unknown key; did you mean 'body'\?",
    ),
    "unknown_key": (
        replace(MOUNT1, MOUNT1.replace("position", "positon") + "\n" + MOUNT1),
        "mounts[0].positon",
        r"did you mean 'position'\?",
    ),
    "unknown_top": (lambda t: "titel = 'x'\n" + t, "titel", r"did you mean 'title'\?"),
    "wrong_type": (replace("mass = 276.70", 'mass = "heavy"'), "body.mass", r"expected a number"),
    "wrong_type_vector": (
        replace(MOUNT1, 'position = "here"'),
        "mounts[0].position",
        r"expected a list of 3 numbers",
    ),
    "wrong_length": (
        replace(MOUNT1, "position = [-0.225, -0.309]"),
        "mounts[0].position",
        r"expected 3 numbers, got 2",
    ),
    "wrong_length_inertia": (
        replace("[-0.90, 3.20, 15.69]]", "[-0.90, 3.20]]"),
        "body.inertia[2]",
        r"expected 3 numbers, got 2",
    ),
    "nan": (replace("mass = 276.70", "mass = nan"), "body.mass", r"must be finite"),
    "inf": (
        replace(MOUNT1, "position = [-0.225, inf, -0.199]"),
        "mounts[0].position[1]",
        r"must be finite",
    ),
    "zero_mass": (replace("mass = 276.70", "mass = 0.0"), "body.mass", r"must be positive"),
    "negative_mass": (replace("mass = 276.70", "mass = -5.0"), "body.mass", r"must be positive"),
    "inertia_asymmetric": (
        replace("[0.80, 11.64, 3.20]", "[0.85, 11.64, 3.20]"),
        "body.inertia",
        r"must be symmetric",
    ),
    "inertia_not_pd": (
        replace("[[15.80, 0.80, -0.90]", "[[-15.80, 0.80, -0.90]"),
        "body.inertia",
        r"positive definite",
    ),
    "negative_stiffness": (
        replace("[223667.0, 44733.0, 44733.0]", "[223667.0, -44733.0, 44733.0]"),
        "mounts[0].stiffness",
        r"lateral rate must not be negative",
    ),
    "all_rates_zero": (
        replace("[170167.0, 126050.0, 48619.0]", "[0.0, 0.0, 0.0]"),
        "mounts[1].stiffness",
        r"all three rates are zero",
    ),
    "duplicate_names": (
        replace('name = "2"', 'name = "1"'),
        "mounts[1].name",
        r"duplicate mount name '1'",
    ),
    "no_mounts": (lambda t: t.split("[[mounts]]")[0], "mounts", r"no \[\[mounts\]\]"),
    "empty_mounts": (
        lambda t: t.split("[[mounts]]")[0].replace("[body]", "mounts = []\n[body]"),
        "mounts",
        r"no mounts",
    ),
    "singular_vertical_only": (
        singular_only_vertical,
        "mounts",
        rf"3 motions are free, spanned by {XY_YAW}, {XY_YAW}, {XY_YAW}$",
    ),
    "singular_single_mount": (
        single_mount_at_cg,
        "mounts",
        rf"3 motions are free, spanned by {ROT}, {ROT}, {ROT}$",
    ),
    "reference_wrong_length": (
        replace("frequency_tolerance_hz = 0.01", "frequency_tolerance_hz = -1.0"),
        "reference.frequency_tolerance_hz",
        r"must be positive",
    ),
}


@pytest.fixture(params=sorted(CASES))
def bad_file(request, tmp_path, v6_text):
    edit, key, pattern = CASES[request.param]
    path = tmp_path / f"{request.param}.toml"
    path.write_text(edit(v6_text), encoding="utf-8")
    return path, key, pattern


def test_api_raises_problem_file_error(bad_file):
    path, key, pattern = bad_file
    with pytest.raises(ProblemFileError) as info:
        mountopt.load_problem(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(str(path))
    if key:
        assert info.value.key == key
        m = re.match(r"mounts\[(\d+)\](.*)", key)
        if m and m.group(2) != ".name":  # the tables' mount number beside the key's index
            assert f": {key} (mount {int(m.group(1)) + 1}): " in msg
        else:
            assert f": {key}: " in msg
    assert re.search(pattern, msg), msg
    assert isinstance(info.value, ValueError)


def test_cli_exit_2_one_line(bad_file, cli):
    path, _key, pattern = bad_file
    r = cli("analyze", path)
    assert r.code == 2
    assert r.out == ""
    lines = r.err.strip().splitlines()
    assert len(lines) == 1, r.err
    assert "Traceback" not in r.err
    assert str(path) in lines[0]
    assert re.search(pattern, lines[0])


def test_toml_syntax_error_reports_line(tmp_path, v6_text):
    path = tmp_path / "broken.toml"
    path.write_text(v6_text.replace("mass = 276.70", "mass = = 276.70"), encoding="utf-8")
    with pytest.raises(ProblemFileError) as info:
        mountopt.load_problem(path)
    line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if "mass = =" in t)
    assert str(info.value).startswith(f"{path}:{line}: ")


def test_semantic_error_reports_line_of_key(tmp_path, v6_text):
    path = tmp_path / "neg.toml"
    path.write_text(v6_text.replace("[170167.0, 126050.0, 48619.0]", "[170167.0, -1.0, 48619.0]"))
    line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if "-1.0, 48619" in t)
    with pytest.raises(ProblemFileError) as info:
        mountopt.load_problem(path)
    assert str(info.value).startswith(f"{path}:{line}: mounts[1].stiffness (mount 2): ")


def test_missing_file(tmp_path, cli):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ProblemFileError, match="no such file"):
        mountopt.load_problem(missing)
    r = cli("analyze", missing)
    assert r.code == 2
    assert "no such file" in r.err
    assert len(r.err.strip().splitlines()) == 1


def test_unknown_problem_name_suggests(cli):
    with pytest.raises(ProblemFileError, match=r"did you mean 'v6_diesel'\?"):
        mountopt.load_problem("v6_diesl")
    r = cli("analyze", "v6_diesl")
    assert r.code == 2
    assert "did you mean 'v6_diesel'?" in r.err


def test_folder_is_not_a_problem(tmp_path):
    with pytest.raises(ProblemFileError, match="folder"):
        mountopt.load_problem(tmp_path)


def test_not_utf8(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ProblemFileError, match="not a text file"):
        mountopt.load_problem(p)


def test_api_validation_without_files():
    with pytest.raises(mountopt.InvalidSystemError, match=r"body\.mass: must be positive"):
        mountopt.Body(-1.0, [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="expected 3 numbers"):
        mountopt.Mount("a", (0, 0), (1, 1, 1))
    with pytest.raises(ValueError, match="expected a number, got True"):
        mountopt.Mount("a", (0, 0, True), (1, 1, 1))


def test_single_free_motion_is_named():
    """No fore/aft rate anywhere on the decoupled table: only translation along x is free."""
    mounts = tuple(
        mountopt.Mount(f"m{i}", (x, y, 0.0), (2e5, 8e4, 0.0), (0.0, -90.0, 0.0))
        for i, (x, y) in enumerate([(0.4, 0.3), (0.4, -0.3), (-0.4, 0.3), (-0.4, -0.3)])
    )
    body = mountopt.Body(100.0, [[5, 0, 0], [0, 6, 0], [0, 0, 7]])
    system = mountopt.MountSystem(body, mounts)
    with pytest.raises(
        mountopt.UnrestrainedSystemError, match=r"one motion is free: translation along x 100%$"
    ):
        mountopt.analyze(system)


# --- the options an error names: flags on the command line, keywords in Python -------------
@pytest.mark.parametrize(
    ("argv", "cli_text", "api_words"),
    [
        (["optimize", "v6_diesel", "--variant", "price"], "give --catalogue PARTS", "catalogue="),
        (["optimize", "transverse_progressive", "--band", "9", "13.5", "--robust-stiffness", "10"],
         "error: --robust-stiffness: its rate corners", "robust_clearance"),
        (["optimize", "v6_diesel", "--robust-stiffness", "10"],
         "the penalty variant needs a band in Hz: --band LO HI", "band="),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--curve-form", "spline"],
         "unknown --curve-form 'spline'", "curve_form"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--vary", "rates", "--link-rates",
          "lateral=foreaft"], "--link-rates: unknown axis 'foreaft'", "link_rates"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--scale", "positon=1"],
         "--scale: unknown group 'positon'; did you mean 'position'?", "scales"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--fix", "7.x"],
         "--fix '7.x': unknown mount '7'", "error: fix"),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--variant", "reliability", "--catalogue",
          "genset_parts", "--tolerance", "stiffness=5%"],
         "(--variant price or --variant clear-band) and run --variant reliability", "variant="),
        (["update", "v6_diesel", "--measured", "v6_diesel_table3", "--fit", "none"],
         "name groups with --fit GROUP (rates", "fit=["),
        (["optimize", "v6_diesel", "--band", "9", "13.5", "--catalogue", "genset_parts", "--same",
          "1=9"], "--same '1=9': unknown mount '9'", "error: same"),
        (["analyze", "v6_diesel", "--criteria-module", "my mod"],
         "--criteria-module: 'my mod' is not a module name", "trust_module"),
    ],
)  # fmt: skip
def test_cli_errors_name_flags_not_keywords(cli, argv, cli_text, api_words):
    r = cli(*argv)
    assert r.code == 2 and cli_text in r.err and api_words not in r.err, r.err
    assert len(r.err.strip().splitlines()) == 1


def test_python_errors_name_keywords(tmp_path):
    from mountopt.analysis import frequency_response
    from mountopt.errors import DesignError
    from mountopt.io.atomic import write_text_atomic
    from mountopt.optimize.problem import RedesignProblem

    v6 = mountopt.load_problem("v6_diesel")
    with pytest.raises(DesignError, match=r"give catalogue=\.\.\.$"):
        RedesignProblem(v6, variant="price")
    with pytest.raises(DesignError, match=r"needs a band in Hz: band=\(lo, hi\)$"):
        RedesignProblem(v6, constraints=[mountopt.criteria.RobustClearance(0.1)]).require_band()
    with pytest.raises(DesignError, match=r"^unknown curve_form 'spline'"):
        RedesignProblem(v6, (9.0, 13.5), curve_form="spline")
    with pytest.raises(DesignError, match=r"name groups with fit=\[\.\.\.\] \(rates"):
        mountopt.update(v6, "v6_diesel_table3", fit=())
    idle = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    no_range = mountopt.loads_problem(idle.replace("[operating]\nrpm = [600.0, 750.0]", ""))
    with pytest.raises(DesignError, match=r"give rpm=\(lo, hi\) or frequency_hz=\(lo, hi\), or"):
        frequency_response(no_range)
    (tmp_path / "out.toml").write_text("x")
    with pytest.raises(FileExistsError, match=r"exists; pass overwrite=True to replace it$"):
        write_text_atomic(tmp_path / "out.toml", "y")


def test_an_existing_output_names_the_commands_flag(cli, tmp_path):
    out = tmp_path / "out.toml"
    out.write_text("x")
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--out", out)
    assert (
        r.code == 2
        and r.err.strip() == f"mountopt: error: {out}: exists; pass --force to replace it"
    )


def test_a_frequency_table_in_an_eigen_redesign_names_the_flags_that_take_it(cli, tmp_path):
    text = mountopt.shipped_problems()["v6_diesel_idle"].read_text()
    table = "dynamic = { frequency_hz = [0.0, 20.0], stiffness = [[1, 1, 1], [1.5, 1.5, 1.5]] }"
    path = tmp_path / "tabled.toml"
    path.write_text(text.replace('name = "1"', f'name = "1"\n{table}', 1))
    r = cli("optimize", path, "--band", "9", "13.5", "--variant", "clear-band",
            "--robust-stiffness", "10")  # fmt: skip
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1, r.err
    assert "which band clearance, --robust-stiffness (one stiffness matrix" in r.err, r.err
    assert "--variant force with --max-size S redesigns it" in r.err, r.err
