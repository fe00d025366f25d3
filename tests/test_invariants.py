"""Physical invariants of the analysis (hypothesis-driven where it helps)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import mountopt
from mountopt.model.assembly import angles_from_rotation, rotation_matrix


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


@settings(max_examples=40, deadline=None)
@given(s=st.floats(0.01, 100.0))
def test_scaling_stiffness_scales_frequencies_by_sqrt(v6, s):
    f0 = mountopt.natural_frequencies(v6)
    f1 = mountopt.natural_frequencies(v6.with_design(rates=v6.rates * s))
    np.testing.assert_allclose(f1, f0 * math.sqrt(s), rtol=1e-10)


@settings(max_examples=20, deadline=None)
@given(perm=st.permutations(range(4)))
def test_reordering_mounts_changes_nothing(v6, perm):
    shuffled = v6.replace(mounts=tuple(v6.mounts[i] for i in perm))
    np.testing.assert_allclose(
        mountopt.natural_frequencies(shuffled), mountopt.natural_frequencies(v6), rtol=1e-12
    )


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_turning_body_and_mounts_together_keeps_frequencies(v6, seed):
    q = random_rotation(np.random.default_rng(seed))
    body = v6.body
    cg = np.asarray(body.cg)
    new_body = mountopt.Body(
        body.mass,
        q @ body.inertia_matrix @ q.T,
        cg=tuple(cg),
        gravity=tuple(q @ np.asarray(body.gravity)),
    )
    mounts = tuple(
        m.replace(
            position=tuple(cg + q @ (np.asarray(m.position) - cg)),
            orientation=tuple(angles_from_rotation(q @ rotation_matrix(np.asarray(m.orientation)))),
        )
        for m in v6.mounts
    )
    turned = v6.replace(body=new_body, mounts=mounts)
    np.testing.assert_allclose(
        mountopt.natural_frequencies(turned), mountopt.natural_frequencies(v6), rtol=1e-9
    )
    # the static sag is the same motion seen in turned axes
    d0 = mountopt.analyze(v6).static.cg_displacement.to_numpy()
    d1 = mountopt.analyze(turned).static.cg_displacement.to_numpy()
    np.testing.assert_allclose(d1[:3], q @ d0[:3], atol=1e-12)
    np.testing.assert_allclose(d1[3:], q @ d0[3:], atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_energy_percentages_sum_to_100(v6, seed):
    rng = np.random.default_rng(seed)
    design = v6.with_design(
        positions=v6.positions + rng.normal(scale=0.05, size=(4, 3)),
        rates=v6.rates * rng.uniform(0.5, 2.0, size=(4, 1)),
        orientations=v6.orientations + rng.uniform(-90, 90, size=(4, 3)),
    )
    energy = mountopt.analyze(design).energy_distribution.to_numpy()
    np.testing.assert_allclose(energy.sum(axis=0), 100.0, rtol=1e-10)


def test_modes_are_mass_orthonormal(v6):
    r = mountopt.analyze(v6)
    u = r.modes
    np.testing.assert_allclose(u.T @ v6.mass_matrix() @ u, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(
        u.T @ v6.stiffness_matrix() @ u, np.diag(r.eigenvalues), atol=1e-7 * r.eigenvalues.max()
    )


def test_stiffness_matrix_is_symmetric_positive_definite(v6):
    k = v6.stiffness_matrix()
    np.testing.assert_allclose(k, k.T, rtol=0, atol=1e-9 * np.abs(k).max())
    assert np.linalg.eigvalsh(k).min() > 0


@settings(max_examples=50, deadline=None)
@given(angles=st.tuples(st.floats(-180, 180), st.floats(-89.9, 89.9), st.floats(-180, 180)))
def test_rotation_is_proper_and_angles_round_trip(angles):
    r = rotation_matrix(np.array(angles))
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(r), 1.0, abs_tol=1e-12)
    np.testing.assert_allclose(rotation_matrix(angles_from_rotation(r)), r, atol=1e-9)


def test_rotation_order_is_x_then_y_then_z_about_fixed_axes():
    def rx(a):
        c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def ry(a):
        c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def rz(a):
        c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    np.testing.assert_allclose(
        rotation_matrix(np.array([20.0, -35.0, 150.0])), rz(150) @ ry(-35) @ rx(20), atol=1e-15
    )
