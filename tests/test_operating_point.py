"""Force-deflection curves, nonlinear static equilibria and the modes at an operating point.

The independent side is written here by hand: the curves through scipy's PchipInterpolator
(the issue's definition) with straight lines at the end slopes, the kinematics from the
paper's conventions (``tests/independent.py``'s rotations), a plain Newton with a
residual-norm backtracking, and scipy's ``eigh`` of a stiffness matrix assembled from the
tangent rates. No mountopt code is used for those numbers.
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.interpolate import PchipInterpolator

import mountopt
from mountopt.analysis.operating_point import operating_point, travel_table
from mountopt.analysis.static import static_deflection
from mountopt.errors import DesignError, InvalidSystemError, NoEquilibriumError
from mountopt.model.curves import ForceDeflection
from mountopt.model.system import MOUNT_AXES, STANDARD_GRAVITY, LoadCase

sys.path.insert(0, str(Path(__file__).parent))
from independent import rotation

EXAMPLE = "transverse_progressive"


# --- the independent side ---------------------------------------------------------------------
def hand_law(deflection, force):
    """``(f, f')`` of a table: PCHIP inside, straight lines with the end slopes outside."""
    p = PchipInterpolator(deflection, force)
    dp = p.derivative()
    x0, x1 = deflection[0], deflection[-1]
    s0, s1 = float(dp(x0)), float(dp(x1))

    def f(d):
        if d < x0:
            return force[0] + s0 * (d - x0)
        if d > x1:
            return force[-1] + s1 * (d - x1)
        return float(p(d))

    def k(d):
        return s0 if d < x0 else s1 if d > x1 else float(dp(d))

    return f, k


def hand_mounts(data: dict):
    """Per mount: ``B = R^T [I, -skew(r)]`` (3x6) and per axis its law (or its rate)."""
    cg = np.asarray(data["body"].get("cg", [0.0, 0.0, 0.0]), float)
    out = []
    for m in data["mounts"]:
        ax, ay, az = m.get("orientation", [0.0, 0.0, 0.0])
        R = rotation(2, az) @ rotation(1, ay) @ rotation(0, ax)
        rx, ry, rz = np.asarray(m["position"], float) - cg
        skew = np.array([[0.0, -rz, ry], [rz, 0.0, -rx], [-ry, rx, 0.0]])
        B = R.T @ np.hstack([np.eye(3), -skew])
        laws = []
        for a, axis in enumerate(MOUNT_AXES):
            table = m.get("curve", {}).get(axis)
            if table is None:
                k = m["stiffness"][a]
                laws.append((lambda d, k=k: k * d, lambda d, k=k: k))
            else:
                laws.append(hand_law(table["deflection"], table["force"]))
        out.append((B, laws))
    return out


def hand_load(data: dict, case: dict) -> np.ndarray:
    body = data["body"]
    m = body["mass"]
    f = np.asarray(case.get("force", [0.0, 0.0, 0.0]), float)
    if case.get("gravity", False):
        f = f + m * np.asarray(body.get("gravity", [0.0, 0.0, -9.81]), float)
    f = f - m * 9.80665 * np.asarray(case.get("acceleration_g", [0.0, 0.0, 0.0]), float)
    return np.concatenate([f, np.asarray(case.get("moment", [0.0, 0.0, 0.0]), float)])


def hand_newton(mounts, load: np.ndarray):
    """Plain Newton from rest, halving the step until the residual norm drops."""

    def residual(x):
        r = -load.copy()
        J = np.zeros((6, 6))
        for B, laws in mounts:
            d = B @ x
            f = np.array([laws[a][0](d[a]) for a in range(3)])
            k = np.array([laws[a][1](d[a]) for a in range(3)])
            r += B.T @ f
            J += B.T @ np.diag(k) @ B
        return r, J

    x = np.zeros(6)
    r, J = residual(x)
    for _ in range(300):
        if np.linalg.norm(r) <= 1e-10 * np.linalg.norm(load):
            return x
        dx = np.linalg.solve(J, -r)
        alpha = 1.0
        while alpha > 1e-12:
            r_new, J_new = residual(x + alpha * dx)
            if np.linalg.norm(r_new) < np.linalg.norm(r):
                break
            alpha /= 2
        if np.linalg.norm(r_new) > 0.5 * np.linalg.norm(r) and np.linalg.norm(
            r_new
        ) <= 1e-8 * np.linalg.norm(load):
            return x + alpha * dx  # at the round-off floor: Newton would halve it
        x, r, J = x + alpha * dx, r_new, J_new
    raise AssertionError("the hand Newton did not converge")


def hand_tangent_frequencies(data: dict, mounts, x: np.ndarray) -> np.ndarray:
    K = np.zeros((6, 6))
    for B, laws in mounts:
        d = B @ x
        K += B.T @ np.diag([laws[a][1](d[a]) for a in range(3)]) @ B
    body = data["body"]
    M = np.zeros((6, 6))
    M[:3, :3] = body["mass"] * np.eye(3)
    M[3:, 3:] = np.asarray(body["inertia"], float)
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * np.pi)


# --- random curves and cases ------------------------------------------------------------------
@st.composite
def curves(draw):
    """A strictly increasing table through the origin, 2 to 7 points, 1-6 mm apart, with
    segment rates of 2e4-8e5 N/m (progressive, degressive or neither)."""
    below = draw(st.integers(0, 3))
    above = draw(st.integers(0 if below else 1, 3))
    gaps = draw(st.lists(st.floats(1e-3, 6e-3), min_size=below + above, max_size=below + above))
    rates = draw(st.lists(st.floats(2e4, 8e5), min_size=below + above, max_size=below + above))
    d = [0.0]
    f = [0.0]
    for g, k in zip(gaps[:below], rates[:below], strict=True):
        d.insert(0, d[0] - g)
        f.insert(0, f[0] - k * g)
    for g, k in zip(gaps[below:], rates[below:], strict=True):
        d.append(d[-1] + g)
        f.append(f[-1] + k * g)
    return d, f


@st.composite
def curved_v6(draw):
    """The V-6 (Table 1) with curves on random axes of random mounts, and a random case."""
    data = tomllib.loads(mountopt.shipped_problems()["v6_diesel"].read_text(encoding="utf-8"))
    data.pop("reference")
    count = 0
    for m in data["mounts"]:
        table = {}
        for axis in MOUNT_AXES:
            if draw(st.booleans()):
                d, f = draw(curves())
                try:
                    c = ForceDeflection(tuple(d), tuple(f))
                except InvalidSystemError:  # PCHIP flat at the origin (an end): refused
                    assume(False)
                assume(min(c.end_slopes) > 1e3)  # a flat end may carry no more: no equilibrium
                table[axis] = {"deflection": d, "force": f}
        if table:
            m["curve"] = table
            count += 1
    assume(count)
    case = {
        "name": "random",
        "force": draw(st.lists(st.floats(-3000, 3000), min_size=3, max_size=3)),
        "moment": draw(st.lists(st.floats(-400, 400), min_size=3, max_size=3)),
        "gravity": draw(st.booleans()),
        "acceleration_g": draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)),
    }
    data["load_cases"] = [case]
    assume(np.abs(hand_load(data, case)).max() > 20.0)  # a load, not round-off
    return data


def load_curved(data: dict):
    import warnings

    with warnings.catch_warnings():  # the V-6's rates on curve axes are replaced: said, known
        warnings.simplefilter("ignore")
        return mountopt.io.problem_file.system_from_dict(data)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(curved_v6())
def test_equilibria_agree_with_a_newton_written_by_hand(data):
    system = load_curved(data)
    mounts = hand_mounts(data)
    load = hand_load(data, data["load_cases"][0])
    np.testing.assert_allclose(system.static_loads()["random"], load, rtol=1e-14, atol=1e-9)
    x_hand = hand_newton(mounts, load)
    st_ = static_deflection(system, case="random")
    # every mount's deflection and force, relative to the largest of them
    d_hand = np.array([B @ x_hand for B, _ in mounts])
    f_hand = np.array(
        [[laws[a][0](d[a]) for a in range(3)] for (_, laws), d in zip(mounts, d_hand, strict=True)]
    )
    table = st_.mounts
    d = table[[f"deflection_{a}_m" for a in MOUNT_AXES]].to_numpy()
    f = table[[f"force_{a}_N" for a in MOUNT_AXES]].to_numpy()
    assert np.abs(d - d_hand).max() <= 1e-8 * np.abs(d_hand).max()
    assert np.abs(f - f_hand).max() <= 1e-8 * np.abs(f_hand).max()
    for part in (slice(0, 3), slice(3, 6)):  # translations (m) and rotations (rad) apart
        scale = np.abs(x_hand[part]).max()
        assert np.abs(st_.displacement[part] - x_hand[part]).max() <= 1e-8 * scale
    # the mount forces, turned to body axes, carry the load
    assert np.abs(st_.solution.residual) <= 1e-9 * np.abs(load).max()
    # modes at this operating point against eigh with the tangent rates at the hand's equilibrium
    f_modes = mountopt.analyze(system, at="random").frequencies_hz.to_numpy()
    np.testing.assert_allclose(f_modes, hand_tangent_frequencies(data, mounts, x_hand), rtol=1e-7)


def test_the_tangent_stiffness_is_the_residuals_exact_jacobian():
    from mountopt.analysis.equilibrium import ForceLaws

    system = mountopt.load_problem(EXAMPLE)
    laws = ForceLaws(system)
    load = system.static_loads()["drive_away"]
    x = static_deflection(system, case="drive_away").displacement
    kt = laws.tangent_matrix(laws.evaluate(x))
    h = 1e-7
    fd = np.column_stack(
        [
            (
                laws.residual(laws.evaluate(x + h * e), load)
                - laws.residual(laws.evaluate(x - h * e), load)
            )
            / (2 * h)
            for e in np.eye(6)
        ]
    )
    np.testing.assert_allclose(kt, fd, rtol=1e-6, atol=1e-6 * np.abs(kt).max())


# --- a straight curve is the linear model ------------------------------------------------------
def with_straight_curves(system, span: float = 0.01):
    """``system`` with every rate a straight curve of the same slope over ``+-span``."""
    return system.replace(
        mounts=tuple(
            m.replace(
                curve={
                    a: ForceDeflection((-span, 0.0, span), (-span * k, 0.0, span * k))
                    for a, k in zip(MOUNT_AXES, m.stiffness, strict=True)
                    if k > 0
                }
            )
            for m in system.mounts
        )
    )


@pytest.mark.parametrize("name", ["v6_diesel", "three_mount_engine", "genset_eight_mounts"])
@pytest.mark.parametrize("shape", ["two points", "one slope"])
def test_straight_curves_reproduce_the_linear_statics_and_modes(name, shape):
    linear = mountopt.load_problem(name)
    mounts = []
    for m in linear.mounts:
        table = {}
        for a, axis in enumerate(MOUNT_AXES):
            k = m.stiffness[a]
            if k == 0:
                continue
            d = (0.0, 0.01) if shape == "two points" else (-0.012, -0.004, 0.0, 0.003, 0.02)
            table[axis] = ForceDeflection(d, tuple(k * v for v in d))
        mounts.append(m.replace(curve=table))
    curved = linear.replace(mounts=tuple(mounts))
    assert curved.has_curves and not linear.has_curves
    np.testing.assert_allclose(curved.rates, linear.rates, rtol=1e-14)
    for case in linear.static_loads():
        a, b = static_deflection(curved, case=case), static_deflection(linear, case=case)
        assert a.solution is not None and b.solution is None  # Newton against K x = F
        np.testing.assert_allclose(a.displacement, b.displacement, rtol=1e-12, atol=1e-18)
        pd_a, pd_b = a.mounts.to_numpy(), b.mounts.to_numpy()
        np.testing.assert_allclose(pd_a, pd_b, rtol=1e-11, atol=1e-11 * np.abs(pd_b).max())
        if shape == "one slope":  # a table from 0 to 10 mm has every rebound past its end
            assert a.bump_stops.empty
    f_curved = mountopt.analyze(curved).frequencies_hz.to_numpy()
    np.testing.assert_allclose(f_curved, mountopt.analyze(linear).frequencies_hz, rtol=1e-12)
    np.testing.assert_allclose(
        mountopt.analyze(curved).mode_shapes, mountopt.analyze(linear).mode_shapes, atol=1e-10
    )


def test_straight_curves_on_supports_reproduce_the_series_rates():
    """A support in series composes with a curve as with a linear rate (issue 27's k s / (k + s)
    in the linear model): straight curves on supports give the linear model's statics and
    modes."""
    v6 = mountopt.load_problem("v6_diesel")
    linear = v6.replace(
        mounts=tuple(m.replace(support_stiffness=(1.5e6, 8e5, 2e6)) for m in v6.mounts)
    )
    curved = with_straight_curves(linear)
    for case in linear.static_loads():
        a, b = static_deflection(curved, case=case), static_deflection(linear, case=case)
        np.testing.assert_allclose(a.displacement, b.displacement, rtol=1e-10)
        np.testing.assert_allclose(a.mounts.to_numpy(), b.mounts.to_numpy(), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(
        mountopt.natural_frequencies(curved), mountopt.natural_frequencies(linear), rtol=1e-10
    )


# --- the curve itself -------------------------------------------------------------------------
def test_a_curve_is_the_pchip_inside_and_straight_outside():
    c = ForceDeflection((-0.006, -0.004, 0.0, 0.003, 0.009), (-2000.0, -600.0, 0.0, 390.0, 2400.0))
    p = PchipInterpolator(c.deflection, c.force)
    inside = np.linspace(-0.006, 0.009, 301)
    np.testing.assert_allclose(c.force_at(inside), p(inside), rtol=1e-13, atol=1e-10)
    np.testing.assert_allclose(c.tangent_at(inside), p.derivative()(inside), rtol=1e-12)
    s0, s1 = float(p.derivative()(-0.006)), float(p.derivative()(0.009))
    assert c.end_slopes == pytest.approx((s0, s1), rel=1e-13)
    assert float(c.force_at(-0.016)) == pytest.approx(-2000.0 - 0.01 * s0, rel=1e-13)
    assert float(c.force_at(0.019)) == pytest.approx(2400.0 + 0.01 * s1, rel=1e-13)
    assert c.beyond([-0.007, 0.0, 0.0095]).tolist() == [-1, 0, 1]
    # its energy is its force's integral
    e = c.energy_at(inside)
    integral = p.antiderivative()
    np.testing.assert_allclose(e, integral(inside) - integral(0.0), atol=1e-12 * np.abs(e).max())
    beyond = np.array([-0.016, 0.019])  # and beyond the table: the straight lines' integral
    np.testing.assert_allclose(
        c.energy_at(beyond),
        [
            integral(-0.006) - integral(0.0) - 2000.0 * -0.01 + s0 * 0.01**2 / 2,
            integral(0.009) - integral(0.0) + 2400.0 * 0.01 + s1 * 0.01**2 / 2,
        ],
        rtol=1e-12,
    )


@given(curves(), st.lists(st.floats(-0.03, 0.03), min_size=1, max_size=8), st.floats(0.1, 10))
def test_one_point_values_are_the_arrays_values(table, points, factor):
    # the equilibrium's scalar path (one look-up, Python floats) gives what the array
    # methods give, to the bit, also on a scaled curve (its pieces are the original's scaled)
    try:
        curve = ForceDeflection(*table)
    except InvalidSystemError:  # a table flat at the origin: refused (tested elsewhere)
        assume(False)
    for c in (curve, curve.scaled(factor)):
        for d in [*points, *c.deflection]:
            f, k, e = c.values_at(d)
            assert (f, k, e) == (
                float(c.force_at(d)),
                float(c.tangent_at(d)),
                float(c.energy_at(d)),
            )


def test_the_casadi_forms_against_the_pchip():
    import casadi as ca

    c = ForceDeflection((-0.006, -0.004, 0.0, 0.003, 0.009), (-2000.0, -600.0, 0.0, 390.0, 2400.0))
    d = ca.SX.sym("d")
    grid = np.linspace(-0.02, 0.025, 2001)
    scale = max(abs(v) for v in c.force)
    for form in ("pchip", "smooth"):
        fn = ca.Function("f", [d], [c.symbolic(d, form), c.symbolic_tangent(d, form)])
        force, tangent = (np.array(v).ravel() for v in fn.map(grid.size)(grid))
        # the written-out tangent is the expression's derivative
        dfn = ca.Function("df", [d], [ca.jacobian(c.symbolic(d, form), d)])
        np.testing.assert_allclose(np.array(dfn.map(grid.size)(grid)).ravel(), tangent, rtol=1e-9)
        if form == "pchip":  # exact
            np.testing.assert_allclose(force, c.force_at(grid), atol=1e-10 * scale)
            np.testing.assert_allclose(tangent, c.tangent_at(grid), rtol=1e-9)
        else:  # the same, to the stated smoothing error
            err = c.smoothing_error()
            assert np.abs(force - c.force_at(grid)).max() <= err["force"] * scale * (1 + 1e-9)
            assert err["force"] < 1e-4 and err["min_smooth_tangent"] > 0
            # outside +-h of every knot, exactly the PCHIP
            h = c.widths()
            far = np.all(np.abs(grid[:, None] - np.array(c.deflection)) > h, axis=1)
            np.testing.assert_allclose(force[far], c.force_at(grid[far]), atol=1e-10 * scale)

    # the smooth form is C3: its third derivative's change across a knot's zone edge shrinks
    # with the distance (continuous); the PCHIP's second derivative jumps at the knot
    def jumps(expr, at):
        fn = ca.Function("fn", [d], [expr])
        return [abs(float(fn(at + h)) - float(fn(at - h))) for h in (1e-7, 1e-8, 1e-9)]

    third = ca.jacobian(ca.jacobian(ca.jacobian(c.symbolic(d, "smooth"), d), d), d)
    for at in (0.003 + c.widths()[3], 0.003 - c.widths()[3], 0.003):
        j = jumps(third, at)
        assert j[2] < 0.2 * j[1] < 0.04 * j[0], (at, j)
    second = ca.jacobian(ca.jacobian(c.symbolic(d, "pchip"), d), d)
    j = jumps(second, 0.003)
    assert j[2] > 0.9 * j[0] > 0


def test_a_stiffness_factor_scales_the_whole_curve(tmp_path):
    system = mountopt.load_problem(EXAMPLE)
    rates = system.rates.copy()
    rates[2] *= 1.1  # the torque rod, all three rates
    new = system.with_design(rates=rates)
    rod0, rod1 = system.mounts[2], new.mounts[2]
    np.testing.assert_allclose(
        rod1.curve["compression"].force, 1.1 * np.array(rod0.curve["compression"].force), rtol=1e-15
    )
    assert rod1.curve["compression"].deflection == rod0.curve["compression"].deflection
    assert rod1.stiffness[0] == pytest.approx(1.1 * rod0.stiffness[0], rel=1e-14)
    assert rod1.stiffness[0] == rod1.curve["compression"].origin_rate  # the invariant
    path = mountopt.save_problem(new, tmp_path / "new.toml")
    assert mountopt.load_problem(path) == new  # written scaled, read back equal


@settings(max_examples=60, deadline=None)
@given(curves(), st.floats(0.05, 20.0))
def test_a_scaled_curve_is_the_curve_of_the_scaled_table(table, factor):
    """``scaled`` scales the PCHIP's pieces (linear in the forces) instead of building them
    again: the same forces, tangents and energies as the table built afresh, to round-off."""
    d, f = table
    try:
        curve = ForceDeflection(d, f)
    except InvalidSystemError:  # flat at the origin: refused, not scaled
        assume(False)
    scaled = curve.scaled(factor)
    fresh = ForceDeflection(scaled.deflection, scaled.force)  # an accepted curve stays one
    assert scaled == fresh
    x = np.linspace(d[0] - 0.01, d[-1] + 0.01, 201)
    for a, b in (
        (scaled.force_at(x), fresh.force_at(x)),
        (scaled.tangent_at(x), fresh.tangent_at(x)),
        (scaled.energy_at(x), fresh.energy_at(x)),
        (scaled.symbolic(x, "smooth"), fresh.symbolic(x, "smooth")),
    ):
        # round-off of the table's scale: a nearly flat end slope is a difference of the
        # cubic's terms (1.3e-12 of the largest value at worst over 3000 random curves)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-11 * np.abs(b).max())
    assert scaled.origin_rate == pytest.approx(fresh.origin_rate, rel=1e-13)


def test_acceleration_loads_and_the_3g_bump():
    system = mountopt.load_problem(EXAMPLE)
    loads = system.static_loads()
    m = system.body.mass
    np.testing.assert_allclose(loads["bump_3g"][:3], [0.0, 0.0, -m * (9.81 + 2 * STANDARD_GRAVITY)])
    drive = loads["drive_away"]
    assert drive[0] == pytest.approx(-0.4 * m * STANDARD_GRAVITY)  # pushed back on its mounts
    assert LoadCase("a", acceleration_g=(1, 0, 0)).load_vector(system.body)[0] == -m * 9.80665


# --- the example's numbers --------------------------------------------------------------------
def test_the_example_travel_bump_stops_and_preload_modes():
    system = mountopt.load_problem(EXAMPLE)
    travel = travel_table(system)
    assert list(travel.index.get_level_values("case").unique()) == [
        "gravity", "idle_torque", "drive_away", "reverse", "bump_3g"
    ]  # fmt: skip
    # the weight compresses the top mounts by 4-5 mm; drive-away puts the transmission
    # mount's fore/aft travel past its table (its bump stop), nothing else
    top = travel.loc["gravity"]["compression (mm)"]
    assert 3.5 < top["engine"] < 5 and 4 < top["transmission"] < 5.5
    stops = {(c, m): s for (c, m), s in travel["bump stop"].items() if s}
    assert stops == {("drive_away", "transmission"): "fore_aft -"}
    # the linear model (rates at the origin) has its modes below 13.5 Hz; at the idle
    # operating point the roll mode is in the idle band 13.5-22 Hz
    free = system.replace(mounts=tuple(m.replace(curve=None) for m in system.mounts))
    f_linear = mountopt.natural_frequencies(free)
    f_idle = mountopt.natural_frequencies(system, at="idle_torque")
    assert f_linear.max() < 13.5 < f_idle.max() < 22
    assert mountopt.analyze(system, at="idle_torque").dominant_dof["dof"].iloc[-1] == "rx"


def test_the_examples_reference_is_the_hand_solution():
    from mountopt.io.problem_file import problem_reference

    data = tomllib.loads(mountopt.shipped_problems()[EXAMPLE].read_text(encoding="utf-8"))
    mounts = hand_mounts(data)
    x = hand_newton(mounts, hand_load(data, {"gravity": True}))
    f_hand = hand_tangent_frequencies(data, mounts, x)
    ref = problem_reference(EXAMPLE)
    np.testing.assert_allclose(f_hand, ref.frequencies_hz, atol=ref.frequency_tolerance_hz / 2)
    f = mountopt.natural_frequencies(mountopt.load_problem(EXAMPLE))
    np.testing.assert_allclose(f, f_hand, rtol=1e-9)


def test_operating_points_of_a_linear_system_change_nothing(v6):
    op = operating_point(v6, "gravity")
    assert op.is_linear and op.linear is v6
    assert mountopt.analyze(v6, at="gravity").system is v6
    with pytest.raises(DesignError, match="unknown load case 'idle'; valid choices: 'gravity'"):
        mountopt.analyze(v6, at="idle")


def test_the_modes_say_where_they_are_taken():
    system = mountopt.load_problem(EXAMPLE)
    a = mountopt.analyze(system, at="idle_torque")
    op = a.operating_point
    assert op.case == "idle_torque" and not op.is_linear
    assert op.description.startswith("operating point: the equilibrium under 'idle_torque'")
    assert a.system.has_curves is False and a.operating_point.system is system
    # the tangent rates are the curves' at the rubber's deflection of that equilibrium
    st_ = static_deflection(system, case="idle_torque")
    for i, m in enumerate(system.mounts):
        for axis, curve in m.curve.items():
            j = MOUNT_AXES.index(axis)
            d = st_.mounts.loc[m.name, f"deflection_{axis}_m"]
            assert op.tangent_rates[m.name][axis] == pytest.approx(float(curve.tangent_at(d)))
            assert a.system.mounts[i].stiffness[j] == op.tangent_rates[m.name][axis]
    data = a.to_dict()
    assert data["operating_point"]["case"] == "idle_torque"
    # the static deflection reported is the nonlinear one under the weight, not the tangent's
    np.testing.assert_allclose(
        a.static.displacement, static_deflection(system).displacement, rtol=1e-15
    )


# --- no equilibrium, and supports in series -----------------------------------------------------
def test_a_load_the_curves_cannot_carry_names_case_and_mount(cli, tmp_path):
    # the V-6 on mounts that give way past 5 mm on every axis (flat end slopes): their force
    # is bounded, so 1 MN down has no equilibrium
    data = tomllib.loads(mountopt.shipped_problems()["v6_diesel"].read_text(encoding="utf-8"))
    data.pop("reference")
    for m in data["mounts"]:
        m["curve"] = {
            axis: {
                "deflection": [-0.01, -0.005, 0.0, 0.005, 0.01],
                "force": [k * v for v in (-0.0055, -0.005, 0.0, 0.005, 0.0055)],
            }
            for axis, k in zip(MOUNT_AXES, m.pop("stiffness"), strict=True)
        }
    data["load_cases"] = [{"name": "crash", "force": [0.0, 0.0, -1e6]}]
    system = load_curved({**data, "name": "weak"})
    assert all(max(c.end_slopes) < 1e-6 for m in system.mounts for c in m.curve.values())
    with pytest.raises(NoEquilibriumError) as info:
        static_deflection(system, case="crash")
    message = str(info.value)
    assert message.startswith("weak: load case 'crash': no equilibrium: mount ")
    assert "runs past the end of its table" in message and "levels off at" in message
    assert message.endswith("the load is more than the curves carry") and "\n" not in message
    path = tmp_path / "weak.toml"
    path.write_text(mountopt.dumps_problem(system))
    r = cli("analyze", path, "--samples", "0")  # the weight is fine, the crash case is not
    assert r.code == 2 and r.err.count("\n") == 1, r.err
    assert r.err.startswith("mountopt: error: weak: load case 'crash': no equilibrium")


def test_a_curve_on_a_support_shares_its_deflection_in_series():
    system = mountopt.load_problem(EXAMPLE)
    s = 4e5
    on_support = system.replace(
        mounts=tuple(m.replace(support_stiffness=(s, s, s)) for m in system.mounts)
    )
    st_ = static_deflection(on_support, case="drive_away")
    sol = st_.solution
    for i, m in enumerate(on_support.mounts):
        for a, axis in enumerate(MOUNT_AXES):
            u, d, f = sol.rubber[i, a], sol.deflection[i, a], sol.force[i, a]
            assert d == pytest.approx(u + f / s, rel=1e-10, abs=1e-15)  # rubber + support
            if axis in m.curve:
                curve = m.curve[axis]
                assert f == pytest.approx(float(curve.force_at(u)), rel=1e-12)
                k = float(curve.tangent_at(u))
                assert sol.tangent[i, a] == pytest.approx(k * s / (k + s), rel=1e-12)
                assert sol.rubber_tangent[i, a] == pytest.approx(k, rel=1e-12)
    # a support softens the whole: more travel at the attachment point than on rigid ground
    rigid = static_deflection(system, case="drive_away")
    assert np.abs(st_.displacement[:3]).max() > np.abs(rigid.displacement[:3]).max()
    # the linear system at the operating point keeps the support and the rubber's tangent
    op = operating_point(on_support, "drive_away")
    assert op.linear.mounts[0].support_stiffness == (s, s, s)
    assert op.linear.mounts[0].stiffness[0] == pytest.approx(sol.rubber_tangent[0, 0])


def test_analyze_cli_shows_the_operating_point_and_every_case(cli):
    r = cli("analyze", EXAMPLE, "--samples", "0", "--at", "idle_torque")
    assert r.code == 0, r.err
    assert "operating point: the equilibrium under 'idle_torque'" in r.out
    assert "Static equilibria on the force-deflection curves, every load case" in r.out
    assert "fore_aft -" in r.out  # the drive-away bump stop
    r = cli("analyze", EXAMPLE, "--samples", "0", "--at", "idle_torqe")
    assert r.code == 2 and "unknown load case 'idle_torqe'; did you mean 'idle_torque'?" in r.err
    r = cli("analyze", EXAMPLE, "--samples", "0", "--json")
    import json

    data = json.loads(r.out)
    assert data["operating_point"]["case"] == "gravity"
    assert data["load_cases"]["drive_away"]["bump_stops"][0]["mount"] == "transmission"


def test_curves_in_a_units_file_round_trip():
    """The example in mm and kN: the same equilibria."""
    system = mountopt.load_problem(EXAMPLE)
    text = mountopt.dumps_problem(
        dataclasses.replace(system, units=(("length", "mm"), ("force", "kN")))
    )
    assert "[units]" in text and 'force = "kN"' in text
    again = mountopt.loads_problem(text)
    for case in system.static_loads():
        np.testing.assert_allclose(
            static_deflection(again, case=case).displacement,
            static_deflection(system, case=case).displacement,
            rtol=1e-9,
            atol=1e-15,
        )
    assert math.isclose(again.mounts[0].curve["compression"].force[-1], 4540.0, rel_tol=1e-12)


def test_response_and_report_take_the_same_operating_point(cli, tmp_path):
    from mountopt.analysis.response import frequency_response
    from mountopt.plotting.report import build_report

    system = mountopt.load_problem(EXAMPLE)
    r = frequency_response(system, points=41, at="idle_torque")
    assert r.system.has_curves is False  # about the operating point, at tangent rates
    assert any(
        n.startswith("operating point: the equilibrium under 'idle_torque'") for n in r.notes
    )
    direct = frequency_response(operating_point(system, "idle_torque").linear, points=41)
    np.testing.assert_allclose(r.rss_mount_force_n, direct.rss_mount_force_n, rtol=1e-12)
    out = cli("response", EXAMPLE, "--at", "idle_torque", "--points", "21")
    assert out.code == 0 and "note: operating point: the equilibrium under 'idle_torque'" in out.out
    page = build_report(system, band=(13.5, 22), samples=0, at="idle_torque")
    assert "Force-deflection curves and load cases" in page
    assert "operating point: the equilibrium under &#x27;idle_torque&#x27;" in page
    assert "1 mount axis/axes on a bump stop: transmission in drive_away (fore_aft -)" in page


def test_travel_limits_name_their_mount_axes():
    from mountopt.criteria.operating import TravelLimits

    system = mountopt.load_problem(EXAMPLE)
    items = TravelLimits({"drive_away": {"table": "table"}}).items(system)
    assert [lim.label for lim in items] == [
        "drive_away: engine compression", "drive_away: engine fore_aft",
        "drive_away: transmission compression", "drive_away: transmission fore_aft",
        "drive_away: torque_rod compression",
    ]  # fmt: skip
    rod = items[-1]
    assert (rod.lower, rod.upper, rod.table) == (-0.006, 0.006, True)
    items = TravelLimits({"reverse": {"compression": 0.005, "torque_rod.lateral": 0.002}}).items(
        system
    )
    assert [(lim.mount, lim.axis, lim.upper) for lim in items] == [
        (0, 0, 0.005), (1, 0, 0.005), (2, 0, 0.005), (2, 1, 0.002)
    ]  # fmt: skip
    bad = {
        "drive": "unknown load case 'drive'; did you mean 'drive_away'?",
    }
    for case, message in bad.items():
        with pytest.raises(DesignError, match=re.escape(message)):
            TravelLimits({case: {"table": "table"}}).items(system)
    with pytest.raises(DesignError, match="mount 'engine' has no lateral curve"):
        TravelLimits({"reverse": {"engine.lateral": "table"}}).items(system)
    with pytest.raises(DesignError, match="unknown travel limit axis 'compresion'"):
        TravelLimits({"reverse": {"compresion": 0.004}}).items(system)
    with pytest.raises(DesignError, match="unknown mount 'torque_rd'; did you mean 'torque_rod'"):
        TravelLimits({"reverse": {"torque_rd.compression": 0.004}}).items(system)
    with pytest.raises(DesignError, match="must be positive"):
        TravelLimits({"reverse": {"compression": -0.004}})


#: Found by docs/operating_point_agreement.py: on these random curves plain Newton steps cycle
#: between two points about the curves' kinks in f'' (the residual drops, the potential
#: rises); the line search on the potential converges.
CYCLING_CURVES = {
    "2": {
        "compression": {
            "deflection": [0.0, 0.003637956474958309],
            "force": [0.0, 274.4859262059217],
        }
    },
    "3": {
        "compression": {
            "deflection": [
                -0.011171960375561927,
                -0.008459038566773708,
                -0.003147484711112934,
                0.0,
                0.00576802252387954,
                0.007740306007856492,
            ],
            "force": [
                -2482.046938910195,
                -2168.346433707955,
                -465.2904338205334,
                0.0,
                3555.7562850044783,
                4084.5062648033786,
            ],
        },
        "lateral": {
            "deflection": [
                -0.007440614247215834,
                -0.005558670193476489,
                -0.0029657258534213117,
                0.0,
                0.0053027314247717505,
                0.008930743266072976,
                0.014552442800903245,
            ],
            "force": [
                -1917.508614489818,
                -1652.8255887886796,
                -516.6117196182756,
                0.0,
                248.9008085451029,
                2192.7652183830805,
                5710.505599201129,
            ],
        },
        "fore_aft": {
            "deflection": [
                -0.0072066507579739885,
                -0.0044714376826016835,
                -0.00272574102868289,
                0.0,
                0.004456525299303694,
                0.008975520894766347,
                0.010601970663689932,
            ],
            "force": [
                -2840.988482809999,
                -2250.7447939242993,
                -2020.0999034183667,
                0.0,
                3010.527050118674,
                6289.5096577837085,
                7012.586344844808,
            ],
        },
    },
    "4": {
        "compression": {
            "deflection": [0.0, 0.0059979265287778034],
            "force": [0.0, 215.78999484938808],
        },
        "lateral": {
            "deflection": [
                -0.01244079273104258,
                -0.009790097183980027,
                -0.004447736264756574,
                0.0,
                0.001502517563142711,
            ],
            "force": [
                -2083.789554236858,
                -1562.7779333084163,
                -1161.9973813992785,
                0.0,
                1183.9431015461878,
            ],
        },
    },
}
CYCLING_CASE = {
    "name": "random",
    "force": [1452.776063007389, -1471.053350324887, -2900.7131491115592],
    "moment": [347.0062083988249, 226.72640671619297, -91.33922578939507],
    "gravity": True,
    "acceleration_g": [0.9676249015292024, 0.16650876494065425, -0.9061349520512345],
}


def test_the_line_search_stops_newton_cycling_about_the_kinks():
    from mountopt.analysis.equilibrium import ForceLaws

    data = tomllib.loads(mountopt.shipped_problems()["v6_diesel"].read_text(encoding="utf-8"))
    data.pop("reference")
    for m in data["mounts"]:
        if m["name"] in CYCLING_CURVES:
            m["curve"] = CYCLING_CURVES[m["name"]]
    data["load_cases"] = [CYCLING_CASE]
    system = load_curved(data)
    load = system.static_loads()["random"]
    laws = ForceLaws(system)
    x = np.linalg.solve(system.stiffness_matrix(), load)
    residuals = []
    for _ in range(40):  # full Newton steps, no line search
        state = laws.evaluate(x)
        r = laws.residual(state, load)
        residuals.append(float(np.abs(r).max()))
        x = x + np.linalg.solve(laws.tangent_matrix(state), -r)
    assert min(residuals[20:]) > 1e3  # still cycling about 1.8 kN after 40 steps
    st_ = static_deflection(system, case="random")
    assert st_.solution.iterations < 20 and st_.solution.residual < 1e-9 * np.abs(load).max()
    mounts = hand_mounts(data)
    x_hand = hand_newton(mounts, hand_load(data, CYCLING_CASE))
    np.testing.assert_allclose(st_.displacement, x_hand, rtol=1e-8, atol=1e-10)
