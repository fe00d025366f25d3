"""Shipped examples against an independent assembly.

The stiffness and mass matrices are written out by hand (``tests/independent.py``) from the
paper's conventions, read straight from the TOML with ``tomllib`` and solved with scipy. No
mountopt code is used for the numbers, so a convention slip in the package shows up here.
"""

import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import mountopt
from mountopt.io.problem_file import problem_reference

sys.path.insert(0, str(Path(__file__).parent))
from independent import hand_matrices

EXAMPLES = {  # name: the band its README line redesigns it for
    "compressor_four_mounts": (9.5, 12.5),
    "genset_eight_mounts": (17.7, 35.0),
    "edu_three_mounts": (11.0, 14.0),
    "inline4_pendulum": (10.0, 14.0),
}


@pytest.mark.parametrize("name", ["v6_diesel", "three_mount_engine", *EXAMPLES])
def test_independent_assembly_matches(name):
    data = tomllib.loads(mountopt.shipped_problems()[name].read_text(encoding="utf-8"))
    K, M = hand_matrices(data)
    f_hand = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * np.pi)
    system = mountopt.load_problem(name)
    np.testing.assert_allclose(system.stiffness_matrix(), K, rtol=1e-12, atol=1e-9 * abs(K).max())
    np.testing.assert_allclose(mountopt.natural_frequencies(system), f_hand, rtol=1e-10)
    ref = problem_reference(name)
    # the file's reference is printed to 0.01 Hz: its stated tolerance covers the rounding
    np.testing.assert_allclose(f_hand, ref.frequencies_hz, atol=ref.frequency_tolerance_hz)


@pytest.mark.parametrize(("name", "band"), EXAMPLES.items())
def test_examples_analyse_redesign_and_respond_out_of_the_box(name, band):
    from mountopt.analysis.response import frequency_response
    from mountopt.model.plausibility import plausibility_notes
    from mountopt.optimize import optimize

    system = mountopt.load_problem(name)
    assert plausibility_notes(system) == []
    f0 = mountopt.natural_frequencies(system)
    assert ((f0 > band[0]) & (f0 < band[1])).any()  # there is something to redesign
    r = optimize(system, band, variant="clear-band", starts=3, seed=0)
    assert r.success, r.message
    f = np.asarray(mountopt.natural_frequencies(r.final))
    assert not ((f > band[0]) & (f < band[1])).any()
    response = frequency_response(system, points=101)  # damping, excitations, operating range
    assert np.all(np.isfinite(response.rss_mount_force_n)) and response.rss_mount_force_n.max() > 0
