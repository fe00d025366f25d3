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


@pytest.mark.parametrize("name", ["v6_diesel", "three_mount_engine"])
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
