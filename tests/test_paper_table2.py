"""The paper's Table 1 input gives its Table 2 output (ENGSIM reproduced)."""

import numpy as np
import pytest

import mountopt
from mountopt.io.problem_file import problem_reference

# Table 2 is printed to 0.01 Hz and 0.001 in the mode shapes, from Table 1 inputs that are
# themselves rounded (rates to 1 N/m, positions to 1 mm): 0.01 Hz and 0.005 cover both.
PAPER_FREQUENCIES = [4.47, 5.97, 7.48, 9.87, 12.26, 16.46]
PAPER_MODES = np.array(
    [
        [0.080, 0.414, -0.137, -0.093, 0.078, 0.018],
        [-0.300, 0.107, 0.058, -0.018, -0.117, 0.180],
        [0.029, 0.050, 1.000, -0.004, 0.029, 0.005],
        [1.000, -0.220, -0.021, -0.134, -0.609, 1.000],
        [0.163, 1.000, 0.015, 1.000, -0.708, -0.491],
        [0.019, -0.195, -0.243, 0.392, 1.000, 0.987],
    ]
)


def test_frequencies_match_table2(v6):
    f = mountopt.analyze(v6).frequencies_hz.to_numpy()
    assert np.abs(f - PAPER_FREQUENCIES).max() <= 0.01


def test_mode_shapes_match_table2(v6):
    shapes = mountopt.analyze(v6).mode_shapes.to_numpy()
    assert np.abs(shapes - PAPER_MODES).max() <= 0.005


def test_mode_shape_convention(v6):
    shapes = mountopt.analyze(v6).mode_shapes.to_numpy()
    assert np.allclose(np.abs(shapes).max(axis=0), 1.0)
    assert np.allclose(shapes[np.abs(shapes).argmax(axis=0), range(6)], 1.0)


@pytest.mark.parametrize("name", sorted(mountopt.shipped_problems()))
def test_every_shipped_problem_matches_its_known_answer(name):
    """pymoo style: each shipped problem with a [reference] is tested against it."""
    ref = problem_reference(name)
    result = mountopt.analyze(mountopt.load_problem(name))
    if ref is None or ref.frequencies_hz is None:
        pytest.fail(f"shipped problem {name} has no [reference] frequencies")
    f = result.frequencies_hz.to_numpy()
    assert np.abs(f - ref.frequencies_hz).max() <= ref.frequency_tolerance_hz
    if ref.mode_shapes is not None:
        err = np.abs(result.mode_shapes.to_numpy() - np.array(ref.mode_shapes)).max()
        assert err <= ref.mode_shape_tolerance


def test_reference_in_file_is_the_paper_table(v6):
    ref = problem_reference("v6_diesel")
    assert list(ref.frequencies_hz) == PAPER_FREQUENCIES
    assert np.array_equal(np.array(ref.mode_shapes), PAPER_MODES)
