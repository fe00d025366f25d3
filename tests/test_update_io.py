"""Measured-data files (TOML, CSV, UFF), their one-line errors, the covariance file, and the
``mountopt update`` command: JSON keys, outputs, exit codes, report and plots."""

import json

import numpy as np
import pytest

import mountopt
from mountopt.errors import MeasuredDataError
from mountopt.io.covariance import load_covariance
from mountopt.io.measured import load_measured, loads_measured, save_uff, shipped_measured

GOOD = """
name = "bench_test"
[units]
length = "mm"
[[points]]
name = "a"
position = [300.0, 0.0, 200.0]
[[points]]
name = "b"
position = [-300.0, 100.0, 200.0]
[[points]]
name = "c"
position = [0.0, -300.0, -200.0]
[[modes]]
frequency_hz = 4.2
shape = [[0.1, -0.3, 0.0], [0.2, -0.3, 0.1], [0.0, -0.3, 0.0]]
damping_ratio = 0.05
[[modes]]
frequency_hz = 5.7
weight = 2.0
"""


def test_shipped_measured_data_install_with_the_package():
    shipped = shipped_measured()
    assert {"v6_diesel_table3", "v6_diesel_table4"} <= set(shipped)
    assert "site-packages" in str(shipped["v6_diesel_table3"]) or "problems" in str(
        shipped["v6_diesel_table3"]
    )
    t3, t4 = load_measured("v6_diesel_table3"), load_measured("v6_diesel_table4")
    assert t3.frequencies_hz.tolist() == [4.17, 5.66, 6.47, 8.76, 12.47]
    assert t4.frequencies_hz.tolist() == [3.95, 6.43, 9.18, 12.05, 13.64]
    assert [m.model_mode for m in t3.modes] == [1, 2, 3, 4, 5]
    assert "v6_diesel_table3" not in mountopt.shipped_problems()  # data, not a problem


def test_toml_points_in_mm_shapes_weights():
    d = loads_measured(GOOD, "t.toml")
    assert d.point_positions[0].tolist() == pytest.approx([0.3, 0.0, 0.2])
    assert d.modes[0].shape.shape == (3, 3) and d.modes[1].shape is None
    assert d.weights.tolist() == [1.0, 2.0] and d.modes[0].damping_ratio == 0.05


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            ("frequency_hz = 4.2", "frequency_hz = nan"),
            r"t\.toml:\d+: modes\[0\]\.frequency_hz: is NaN",
        ),
        (
            ("frequency_hz = 4.2", "frequency_hz = 0.0"),
            r"modes\[0\]\.frequency_hz: must be positive",
        ),
        (
            ("frequency_hz = 5.7", "frequency_hz = -5.7"),
            r"modes\[1\]\.frequency_hz: must be positive",
        ),
        (
            ("[0.0, -0.3, 0.0]]", "]"),
            r"modes\[0\]\.shape: expected 3 \[ux, uy, uz\] .*got 2",
        ),
        (("[0.2, -0.3, 0.1]", "[0.2, -0.3]"), r"modes\[0\]\.shape\[1\]: expected \[x, y, z\]"),
        (("frequency_hz = 5.7", "frequecy_hz = 5.7"), r"unknown key; did you mean 'frequency_hz'"),
        (("weight = 2.0", "weight = 0.0"), r"modes\[1\]\.weight: must be positive"),
        (('length = "mm"', 'length = "N"'), r"units\.length"),
        (('name = "b"\n', 'name = "a"\n'), r"points\[1\]\.name: duplicate point name"),
    ],
)
def test_bad_measured_files_are_one_line_errors(edit, expected):
    old, new = edit
    assert old in GOOD
    with pytest.raises(MeasuredDataError, match=expected) as info:
        loads_measured(GOOD.replace(old, new, 1), "t.toml")
    assert "\n" not in str(info.value)


def test_shapes_by_point_name():
    by_name = GOOD.replace(
        "shape = [[0.1, -0.3, 0.0], [0.2, -0.3, 0.1], [0.0, -0.3, 0.0]]",
        "shape = { c = [0.0, -0.3, 0.0], a = [0.1, -0.3, 0.0], b = [0.2, -0.3, 0.1] }",
    )
    d, ref = loads_measured(by_name, "t.toml"), loads_measured(GOOD, "t.toml")
    np.testing.assert_array_equal(d.modes[0].shape, ref.modes[0].shape)
    with pytest.raises(MeasuredDataError, match=r"modes\[0\]\.shape\.d: no such point"):
        loads_measured(by_name.replace("c = [", "d = ["), "t.toml")
    with pytest.raises(MeasuredDataError, match="no value at point 'c'"):
        loads_measured(by_name.replace("c = [0.0, -0.3, 0.0], ", ""), "t.toml")


def test_shapes_need_points_and_modes_are_needed():
    with pytest.raises(MeasuredDataError, match=r"modes\[0\]\.shape: a shape needs \[\[points\]\]"):
        loads_measured("[[modes]]\nfrequency_hz = 4.0\nshape = [[1.0, 0.0, 0.0]]\n", "x.toml")
    with pytest.raises(MeasuredDataError, match="no measured modes: at least one frequency"):
        loads_measured('name = "empty"\n', "x.toml")
    seven = "".join(f"[[modes]]\nfrequency_hz = {4 + k}.0\n" for k in range(7))
    with pytest.raises(MeasuredDataError, match="a rigid body has six"):
        loads_measured(seven, "x.toml")
    twice = "[[modes]]\nfrequency_hz = 4.0\nmodel_mode = 1\n[[modes]]\nfrequency_hz = 5.0\nmodel_mode = 1\n"
    with pytest.raises(MeasuredDataError, match=r"modes\[1\]\.model_mode: model mode 1 is also"):
        loads_measured(twice, "x.toml")


def test_csv_of_frequencies(tmp_path):
    p = tmp_path / "test.csv"
    p.write_text("mode,frequency_hz,weight,model_mode\n1,4.17,1,1\n2,5.66,2,2\n")
    d = load_measured(p)
    assert d.frequencies_hz.tolist() == [4.17, 5.66] and d.weights.tolist() == [1.0, 2.0]
    assert d.labels == ["1", "2"] and [m.model_mode for m in d.modes] == [1, 2]
    p.write_text("frequency_hz\n4.17\nabc\n")
    with pytest.raises(
        MeasuredDataError, match=r"test\.csv:3: modes\[1\]\.frequency_hz: expected a number"
    ):
        load_measured(p)
    p.write_text("frequency_hz\n4.17\n-1\n")
    with pytest.raises(
        MeasuredDataError, match=r"test\.csv:3: modes\[1\]\.frequency_hz: must be positive"
    ):
        load_measured(p)
    p.write_text("frequency_hz\n4.17\nnan\n")
    with pytest.raises(MeasuredDataError, match=r"test\.csv:3: modes\[1\]\.frequency_hz: is NaN"):
        load_measured(p)
    p.write_text("frequency\n4.17\n")  # rad/s? its unit is asked for (frequency [Hz] is read)
    with pytest.raises(
        MeasuredDataError, match=r"test\.csv:1: frequency: no unit: frequency \[Hz\]"
    ):
        load_measured(p)
    p.write_text("frequncy_hz\n4.17\n")
    with pytest.raises(MeasuredDataError, match="unknown column; did you mean 'frequency_hz'"):
        load_measured(p)


def test_uff_round_trip(tmp_path):
    """Datasets 15 (nodes) and 55 (normal modes) through pyuff, written and read back."""
    d = loads_measured(
        GOOD.replace(
            "frequency_hz = 5.7\nweight = 2.0",
            "frequency_hz = 5.7\nshape = [[1.0, 0.0, 0.0], [1.0, 0.1, 0.0], [1.0, 0.0, 0.2]]",
        ),
        "t.toml",
    )
    path = tmp_path / "test.uff"
    save_uff(d, path)
    back = load_measured(path)
    np.testing.assert_allclose(back.frequencies_hz, d.frequencies_hz)
    np.testing.assert_allclose(back.point_positions, d.point_positions, atol=1e-9)
    for a, b in zip(back.modes, d.modes, strict=True):
        np.testing.assert_allclose(a.shape, b.shape, atol=1e-9)
    path.write_text("not a universal file\n")
    with pytest.raises(MeasuredDataError, match=r"test\.uff: "):
        load_measured(path)


def test_a_missing_name_suggests_the_shipped_ones():
    with pytest.raises(MeasuredDataError, match="did you mean 'v6_diesel_table3'"):
        load_measured("v6_diesel_tabel3")


def test_points_in_mm_without_units_are_caught(v6):
    text = GOOD.replace('[units]\nlength = "mm"\n', "")
    with pytest.raises(
        MeasuredDataError,
        match=r"points\[1\]\.position: 374.166 m from the C.G. .*a length in mm\?",
    ):
        mountopt.update(v6, loads_measured(text, "t.toml"), ["rates"], starts=1)


# --- the command line ------------------------------------------------------------------------
def test_cli_update_json_and_files(cli, tmp_path):
    out = tmp_path / "v6_updated.toml"
    r = cli(
        "update", "v6_diesel", "--measured", "v6_diesel_table3", "--fit", "rates", "orientation",
        "--starts", "3", "--out", out, "--json",
    )  # fmt: skip
    assert r.code == 0, r.err
    data = json.loads(r.out)
    for key in (
        "success", "measured_hz", "initial_frequencies_hz", "frequencies_hz", "residual_rms_hz",
        "parameters", "identifiability",
    ):  # fmt: skip
        assert key in data
    assert data["success"] is True
    assert list(data["measured_hz"]) == ["1", "2", "3", "4", "5"]
    assert data["residual_rms_hz"] < 0.011
    names = [p["name"] for p in data["parameters"]]
    assert names[:4] == ["1.compression", "1.lateral", "1.fore_aft", "1.theta_x"]
    assert set(data["parameters"][0]) >= {"name", "nominal", "updated", "std"}
    ident = data["identifiability"]
    assert ident["rank"] == 5 and len(ident["singular_values"]) == 24
    cov = load_covariance(tmp_path / "v6_updated.covariance.toml")
    assert list(cov.names) == names
    np.testing.assert_allclose(cov.std, [p["std"] for p in data["parameters"]], rtol=1e-12)
    again = mountopt.natural_frequencies(mountopt.load_problem(out))
    np.testing.assert_allclose(again[:5], list(data["frequencies_hz"].values()), atol=1e-9)
    # no overwrite without --force, checked before the fit
    r = cli("update", "v6_diesel", "--measured", "v6_diesel_table3", "--out", out)
    assert r.code == 2 and "exists" in r.err


def test_cli_update_with_shapes_reports_mac(cli, tmp_path):
    from mountopt.updating import simulate_test

    v6 = mountopt.load_problem("v6_diesel")
    truth = v6.with_design(rates=v6.rates * np.random.default_rng(4).uniform(0.75, 1.25, (4, 3)))
    measured = simulate_test(truth)
    lines = ["[[points]]\nposition = " + str(list(p.position)) for p in measured.points]
    for m in measured.modes:
        lines.append(f"[[modes]]\nfrequency_hz = {m.frequency_hz!r}\nshape = {m.shape.tolist()!r}")
    path = tmp_path / "test.toml"
    path.write_text("\n".join(lines) + "\n")
    r = cli("update", "v6_diesel", "--measured", path, "--fit", "rates", "--starts", "2", "--json",
            "--frequency-std", "0.01%", "--shape-std", "0.01%")  # fmt: skip
    assert r.code == 0, r.err
    data = json.loads(r.out)
    assert min(data["mac"]["paired"].values()) > 0.999999
    assert data["identifiability"]["rank"] == 12
    assert data["residual_rms_hz"] < 1e-4


def test_cli_update_defaults_are_the_library_s(cli):
    """Every default once: the help's "default X" is ``update``'s signature and the fit space's
    defaults; argparse holds none of its own (a flag not given leaves the library's)."""
    import inspect

    from mountopt.cli import build_parser
    from mountopt.updating.fit import update
    from mountopt.updating.space import DEFAULT_BOUNDS, DEFAULT_FIT, DEFAULT_PRIORS

    text = " ".join(cli("update", "--help").out.split())
    d = {k: v.default for k, v in inspect.signature(update).parameters.items()}
    f, s_ = d["frequency_std"], d["shape_std"]
    assert f"frequency scatter, a fraction (0.01) or a percentage (1%); default {f:g} " in text
    assert f"or a percentage (5%); default {s_:g} ({100 * s_:g}%)" in text
    assert f"N-1 seeded draws (default {d['starts']})" in text
    assert f"(default {d['seed']})" in text and f"default {d['method']}" in text
    assert f"Default {' '.join(DEFAULT_FIT)}, or none when" in text
    for group, kind in (("rates", ""), ("mass", ""), ("position", "mm"), ("cg", "mm")):
        scale = 1 if kind == "" else 1e3  # fractions as typed: rates=0.3 (or 30%)
        assert f"{group}={scale * DEFAULT_PRIORS[group]:g}{kind}" in text
    assert f"rates={DEFAULT_BOUNDS['rates']:g} orientation={DEFAULT_BOUNDS['orientation']:g}" in (
        text
    )
    args = build_parser().parse_args(["update", "v6_diesel", "--measured", "v6_diesel_table3"])
    for name in ("fit", "fix", "frequency_std", "shape_std", "starts", "seed", "method"):
        assert getattr(args, name) is None, name


def test_cli_update_without_fit_fits_the_marked_elements_only(cli, tmp_path):
    """No --fit on a problem with a fit = true element: update's own default (that element's
    rates only), the same as the API's."""
    text = mountopt.shipped_problems()["v6_diesel"].read_text(encoding="utf-8")
    hose = '\n[[mounts]]\nname = "hose"\nposition = [-0.5, 0.0, 0.2]\n'
    hose += "stiffness = [5e4, 5e4, 5e4]\nfit = true\n"
    path = tmp_path / "with_hose.toml"
    path.write_text(text.split("[reference]")[0] + hose)
    with pytest.warns(mountopt.MountoptWarning):
        api = mountopt.update(mountopt.load_problem(path), "v6_diesel_table4", starts=2)
    r = cli("update", path, "--measured", "v6_diesel_table4", "--starts", "2", "--json")
    assert r.code in (0, 1), r.err  # (the test is not matched by a hose alone: exit 1 is honest)
    names = [p["name"] for p in json.loads(r.out)["parameters"]]
    assert names == api.space.names == ["hose.compression", "hose.lateral", "hose.fore_aft"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--measured", "nowhere.toml"), "nowhere.toml: No such file or directory"),
        (
            ("--measured", "v6_diesel_table3", "--fit", "ratez"),
            "--fit: unknown group 'ratez'; did you mean 'rates'",
        ),
        (
            ("--measured", "v6_diesel_table3", "--prior", "rates=-1"),
            "prior for 'rates' must be a positive",
        ),
        (("--measured", "v6_diesel_table3", "--fix", "9.x"), "unknown mount '9'"),
        (("--measured", "v6_diesel_table3", "--fix", "body.mas"), "did you mean 'body.mass'"),
        (("--measured", "v6_diesel_table3", "--method", "newton"), "unknown method 'newton'"),
        (
            ("--measured", "v6_diesel_table3", "--frequency-std", "x"),
            "--frequency-std: 'x' is not a fraction",
        ),
    ],
)
def test_cli_update_bad_input_is_one_line_exit_2(cli, args, message):
    r = cli("update", "v6_diesel", *args)
    assert r.code == 2
    assert message in r.err
    assert r.err.count("\n") == 1 and "Traceback" not in r.err


def test_cli_bad_measured_file_names_file_and_mode(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[[modes]]\nfrequency_hz = 4.1\n[[modes]]\nfrequency_hz = nan\n")
    r = cli("update", "v6_diesel", "--measured", bad, "--fit", "rates")
    assert r.code == 2
    assert f"{bad}:4: modes[1].frequency_hz: is NaN" in r.err and r.err.count("\n") == 1


def test_cli_update_text_report_and_plots(cli, tmp_path):
    report = tmp_path / "update.html"
    r = cli("update", "v6_diesel", "--measured", "v6_diesel_table3", "--fit", "rates",
            "--starts", "2", "--report", report)  # fmt: skip
    assert r.code == 0, r.err
    assert "Identifiability: the data determine 5 of 12" in r.out
    assert "1.lateral" in r.out and "not determined" in r.out
    page = report.read_text()
    assert "Model update to the test v6_diesel_table3" in page
    assert page.count("<img") >= 4 and "5 measured values cannot determine 12" in page


def test_plots_draw_what_they_say(v6):
    from mountopt.plotting.style import pyplot
    from mountopt.plotting.updating import plot_mac, plot_parameter_changes, plot_update

    r = mountopt.update(v6, "v6_diesel_table3", ["rates"], starts=1)
    fig = plot_update(r)
    assert len(fig.axes) >= 3
    ax = plot_parameter_changes(r)
    assert len(ax.get_yticklabels()) == 12
    ax = plot_mac(r)
    assert ax.get_title() == "pairing stated by the test file (no shapes measured)"
    assert not ax.texts  # no numbers that look like MAC values
    pyplot().close("all")


def test_shapes_must_fit_the_points_in_the_api(v6):
    from mountopt.io.measured import MeasuredData, MeasuredMode

    bad = MeasuredData((MeasuredMode(4.2, np.ones((2, 3))),), (), name="api")
    with pytest.raises(MeasuredDataError, match=r"<measured>: modes\[0\]\.shape: expected 0"):
        mountopt.update(v6, bad, ["rates"], starts=1)


# --- invariants and fuzz ---------------------------------------------------------------------
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=30, deadline=None)
@given(
    scales=st.lists(st.floats(0.01, 100.0) | st.floats(-100.0, -0.01), min_size=6, max_size=6),
    theta=st.lists(st.floats(-2.0, 2.0), min_size=12, max_size=12),
)
def test_a_shape_counts_whatever_its_scale_and_sign(scales, theta):
    """Measured shapes come in any scale and sign: residual and Jacobian do not change."""
    from mountopt.io.measured import MeasuredData, MeasuredMode
    from mountopt.updating import FitSpace, simulate_test
    from mountopt.updating.residuals import ModalData, Noise, evaluate

    v6 = mountopt.load_problem("v6_diesel")
    test = simulate_test(v6)
    scaled = MeasuredData(
        tuple(
            MeasuredMode(m.frequency_hz, c * m.shape)
            for m, c in zip(test.modes, scales, strict=True)
        ),
        test.points,
    )
    space = FitSpace(v6, ["rates"])
    a = evaluate(space, ModalData.of(test), Noise(), tuple(range(6)), np.array(theta))
    b = evaluate(space, ModalData.of(scaled), Noise(), tuple(range(6)), np.array(theta))
    # a sign flips the residual rows of that shape: the squares, and J^T J, are the same
    np.testing.assert_allclose(a.residual**2, b.residual**2, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(
        a.jacobian.T @ a.jacobian, b.jacobian.T @ b.jacobian, rtol=1e-8, atol=1e-8
    )


JUNK = [0, -1, 1e400, "nan", "x", [], [1.0], [[1.0, 2.0]], True, {"a": 1}, 4.2, [1.0, 2.0, 3.0]]


@settings(
    max_examples=120, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    key=st.sampled_from(
        [
            "frequency_hz",
            "shape",
            "weight",
            "damping_ratio",
            "model_mode",
            "name",
            "position",
            "length",
            "bogus",
        ]
    ),
    value=st.sampled_from(JUNK),
    cut=st.integers(0, 400),
)
def test_mutated_measured_files_give_one_line_errors(key, value, cut):
    """A measured file with any key set to junk, or cut short, loads or is a one-line
    MeasuredDataError; nothing else escapes."""
    import json

    text = GOOD
    literal = json.dumps(value) if not isinstance(value, dict) else "{ a = 1 }"
    literal = literal.replace("Infinity", "inf")
    if key == "frequency_hz":
        text = text.replace("frequency_hz = 4.2", f"frequency_hz = {literal}", 1)
    elif key == "weight":
        text = text.replace("weight = 2.0", f"weight = {literal}", 1)
    else:
        text = text.replace("[[modes]]\n", f"[[modes]]\n{key} = {literal}\n", 1)
    for candidate in (text, text[:cut]):
        message = ""
        try:
            loads_measured(candidate, "fuzz.toml")
        except MeasuredDataError as exc:
            message = str(exc)
        assert "\n" not in message
        assert not message or message.startswith("fuzz.toml")
