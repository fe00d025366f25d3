"""Closed-form answers: decoupled symmetric systems, and single-DOF sqrt(k/m)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import mountopt
from mountopt import Body, Mount, MountSystem

TWO_PI = 2 * math.pi


def symmetric_system(m, jxx, jyy, jzz, a, b, kc, kl, kf, cg=(0.0, 0.0, 0.0)):
    """Four identical mounts at (+-a, +-b) in the C.G. plane, compression along Z."""
    mounts = [
        Mount(f"m{i}", (cg[0] + sx * a, cg[1] + sy * b, cg[2]), (kc, kl, kf), (0.0, -90.0, 0.0))
        for i, (sx, sy) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)])
    ]
    body = Body(m, [[jxx, 0, 0], [0, jyy, 0], [0, 0, jzz]], cg=cg)
    return MountSystem(body, tuple(mounts))


def closed_form(m, jxx, jyy, jzz, a, b, kc, kl, kf):
    k = [4 * kf, 4 * kl, 4 * kc, 4 * kc * b**2, 4 * kc * a**2, 4 * (kf * b**2 + kl * a**2)]
    inertia = [m, m, m, jxx, jyy, jzz]
    return sorted(math.sqrt(ki / ii) / TWO_PI for ki, ii in zip(k, inertia, strict=True))


def test_shipped_symmetric_problem_closed_form(table):
    f = mountopt.analyze(table).frequencies_hz.to_numpy()
    expect = closed_form(120.0, 8.0, 12.0, 15.0, 0.4, 0.3, 2e5, 8e4, 5e4)
    np.testing.assert_allclose(f, expect, rtol=1e-12)


def test_symmetric_modes_are_pure(table):
    energy = mountopt.analyze(table).energy_distribution.to_numpy()
    # decoupled: every mode is one DOF, so its energy share is 100 % to round-off
    np.testing.assert_allclose(np.sort(energy.max(axis=0)), 100.0, atol=1e-8)


@st.composite
def rigid_inertia(draw):
    """Principal moments of a real body: J_xx = P_yy + P_zz etc. from second moments P >= 0
    (so J1 + J2 >= J3 holds, as for any rigid body)."""
    p = [draw(st.floats(0.25, 25.0)) for _ in range(3)]
    return (p[1] + p[2], p[0] + p[2], p[0] + p[1])


@settings(max_examples=60, deadline=None)
@given(
    m=st.floats(1.0, 1000.0),
    j=rigid_inertia(),
    a=st.floats(0.05, 1.0),
    b=st.floats(0.05, 1.0),
    k=st.tuples(st.floats(1e4, 1e6), st.floats(1e4, 1e6), st.floats(1e4, 1e6)),
    cg=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
)
def test_decoupled_closed_form_any_parameters(m, j, a, b, k, cg):
    system = symmetric_system(m, *j, a, b, *k, cg=cg)
    f = mountopt.natural_frequencies(system)
    np.testing.assert_allclose(f, closed_form(m, *j, a, b, *k), rtol=1e-8)


def test_single_dof_bounce_sqrt_k_over_m():
    """Bounce of the symmetric system is a single-DOF oscillator: f = sqrt(4 kc / m) / 2 pi."""
    m, kc = 250.0, 3.0e5
    system = symmetric_system(m, 10.0, 20.0, 25.0, 0.5, 0.4, kc, 1e5, 1e5)
    result = mountopt.analyze(system)
    z_mode = result.energy_distribution.loc["z"].idxmax()
    assert math.isclose(
        result.frequencies_hz[z_mode], math.sqrt(4 * kc / m) / TWO_PI, rel_tol=1e-12
    )
    # and the static sag is m g / (4 kc)
    sag = result.static.cg_displacement["z"]
    assert math.isclose(sag, -m * 9.81 / (4 * kc), rel_tol=1e-12)
