"""Problem files: round trips, names, atomic writes."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import mountopt
from mountopt.io.problem_file import save_problem


@pytest.mark.parametrize("name", sorted(mountopt.shipped_problems()))
def test_round_trip_shipped(name, tmp_path):
    system = mountopt.load_problem(name)
    path = save_problem(system, tmp_path / f"{name}.toml")
    again = mountopt.load_problem(path)
    assert again == system
    assert mountopt.dumps_problem(again) == mountopt.dumps_problem(system)


finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


@pytest.mark.filterwarnings("ignore::mountopt.errors.PlausibilityWarning")  # random designs
@settings(max_examples=40, deadline=None)
@given(
    pos=st.lists(st.tuples(finite, finite, finite), min_size=4, max_size=4),
    scale=st.lists(st.floats(0.1, 10.0), min_size=4, max_size=4),
    angles=st.lists(st.tuples(finite, finite, finite), min_size=4, max_size=4),
    title=st.text(max_size=30),
)
def test_round_trip_any_design(v6, pos, scale, angles, title):
    system = v6.with_design(
        positions=v6.positions + np.array(pos) * 0.01,
        rates=v6.rates * np.array(scale)[:, None],
        orientations=v6.orientations + np.array(angles) * 10,
        title=title,
    )
    assert mountopt.loads_problem(mountopt.dumps_problem(system)) == system


def test_open_by_name_and_by_path(v6):
    path = mountopt.shipped_problems()["v6_diesel"]
    assert mountopt.load_problem(str(path)) == v6
    assert mountopt.load_problem(path) == v6
    assert v6.name == "v6_diesel"
    assert math.isclose(v6.body.mass, 276.70)


def test_user_problem_path(tmp_path, monkeypatch, v6):
    save_problem(v6.replace(name="mine"), tmp_path / "mine.toml")
    monkeypatch.setenv("MOUNTOPT_PROBLEM_PATH", str(tmp_path))
    assert "mine" in mountopt.shipped_problems()
    assert mountopt.load_problem("mine").name == "mine"


def test_save_refuses_to_overwrite(tmp_path, v6):
    path = tmp_path / "a.toml"
    save_problem(v6, path)
    before = path.read_bytes()
    with pytest.raises(FileExistsError, match="exists"):
        save_problem(v6.replace(title="other"), path)
    assert path.read_bytes() == before
    save_problem(v6.replace(title="other"), path, overwrite=True)
    assert mountopt.load_problem(path).title == "other"
    assert [p.name for p in tmp_path.iterdir()] == ["a.toml"]  # no temporary left behind


def test_defaults_for_optional_keys(tmp_path):
    path = tmp_path / "minimal.toml"
    path.write_text(
        """
[body]
mass = 10.0
inertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
[[mounts]]
position = [0.1, 0.1, 0.0]
stiffness = [1e4, 1e4, 1e4]
[[mounts]]
position = [-0.1, 0.1, 0.0]
stiffness = [1e4, 1e4, 1e4]
[[mounts]]
position = [0.0, -0.1, 0.0]
stiffness = [1e4, 1e4, 1e4]
"""
    )
    s = mountopt.load_problem(path)
    assert s.name == "minimal"
    assert s.mount_names == ("1", "2", "3")
    assert s.body.cg == (0.0, 0.0, 0.0)
    assert s.body.gravity == (0.0, 0.0, -9.81)
    assert s.mounts[0].orientation == (0.0, 0.0, 0.0)


def test_written_files_follow_the_umask(tmp_path, v6):
    import os
    import stat

    old = os.umask(0o022)
    try:
        path = save_problem(v6, tmp_path / "u.toml")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
