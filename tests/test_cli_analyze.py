"""``mountopt analyze``: tables, JSON, in-process and as a subprocess."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

import mountopt


def test_analyze_tables(cli):
    r = cli("analyze", "v6_diesel")
    assert r.code == 0, r.err
    for text in (
        "Natural frequencies",
        "Mode shapes",
        "Kinetic energy",
        "mount forces",
        "Static deflection",
    ):
        assert text in r.out
    assert "4.47" in r.out
    assert "16.45" in r.out


def test_analyze_json(cli, v6):
    r = cli("analyze", "v6_diesel", "--json")
    assert r.code == 0
    data = json.loads(r.out)
    assert len(data["frequencies_hz"]) == 6
    assert np.array(data["mode_shapes"]).shape == (6, 6)
    assert data["dof"] == ["x", "y", "z", "rx", "ry", "rz"]
    expected = mountopt.analyze(v6)
    np.testing.assert_allclose(data["frequencies_hz"], expected.frequencies_hz.to_numpy())
    np.testing.assert_allclose(data["mode_shapes"], expected.mode_shapes.to_numpy())
    assert set(data["mount_forces"]) == {"1", "2", "3", "4"}
    assert len(data["static_deflection"]["cg_displacement"]) == 6


def test_python_dash_m_same_as_in_process(cli, cli_subprocess):
    sub = cli_subprocess("analyze", "v6_diesel", "--json")
    assert sub.code == 0, sub.err
    assert json.loads(sub.out) == json.loads(cli("analyze", "v6_diesel", "--json").out)


def test_console_script_installed(tmp_path):
    exe = shutil.which("mountopt") or str(
        __import__("pathlib").Path(sys.executable).with_name("mountopt")
    )
    proc = subprocess.run(
        [exe, "analyze", "symmetric_table", "--json"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert len(json.loads(proc.stdout)["frequencies_hz"]) == 6


def test_subprocess_bad_input_no_traceback(cli_subprocess, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[body]\nmass = -1\n")
    r = cli_subprocess("analyze", bad)
    assert r.code == 2
    assert "Traceback" not in r.err
    assert len(r.err.strip().splitlines()) == 1


def test_problems_list(cli):
    r = cli("problems")
    assert r.code == 0
    assert "v6_diesel" in r.out
    assert "symmetric_table" in r.out


@pytest.mark.parametrize("argv", [["frobnicate"], ["analyze"]])
def test_usage_errors_exit_2(cli, argv):
    assert cli(*argv).code == 2


def test_no_arguments_prints_help(cli):
    r = cli()
    assert r.code == 0
    assert "usage: mountopt" in r.out and "optimize" in r.out


def test_help_exit_0(cli):
    assert cli("--help").code == 0


def test_import_is_light():
    heavy = "('casadi', 'scipy', 'pandas', 'matplotlib')"
    code = (
        "import sys, mountopt; mountopt.load_problem('v6_diesel'); "
        f"print(sorted(m for m in {heavy} if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
