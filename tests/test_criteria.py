"""Design criteria beyond the paper: each on a case with a known answer, and what issue 7 must show."""

import math

import numpy as np
import pytest

import mountopt
from mountopt.analysis.montecarlo import Tolerances, monte_carlo
from mountopt.analysis.roll_axis import roll_axes
from mountopt.criteria import (
    FrequencyWindows,
    MinEnergyShare,
    MinSeparation,
    RobustClearance,
    RollAxisAlignment,
    StaticDeflectionLimits,
)
from mountopt.criteria.robust import corner_frequencies
from mountopt.errors import DesignError
from mountopt.optimize import optimize

BAND = (9.0, 13.5)
FAR = (40.0, 41.0)  # a band no mode is near: only the criterion drives the redesign


def shares(system):
    e = mountopt.analyze(system).energy_distribution
    return e.max(axis=0).to_numpy()


def in_band(f, band=BAND):
    return np.any((f > band[0]) & (f < band[1]))


# --- known answers ------------------------------------------------------------------------
def test_window_on_decoupled_bounce_known_answer(table):
    """Bounce f_z ~ sqrt(sum kc): the smallest stiffness change is equal on all mounts."""
    f0 = math.sqrt(4 * 2e5 / 120.0) / (2 * math.pi)
    target = 14.0
    r = optimize(
        table,
        FAR,
        variant="clear-band",
        vary=["stiffness"],
        constraints=[FrequencyWindows({"z": (target, 15.0)})],
    )
    assert r.success
    factor = (target / f0) ** 2
    np.testing.assert_allclose(r.final.rates / table.rates, factor, rtol=1e-6)
    a = mountopt.analyze(r.final)
    bounce = list(a.assigned_dof).index("z")
    assert a.frequencies_hz.iloc[bounce] == pytest.approx(target, rel=1e-6)


def test_static_limit_known_answer(table):
    """Sag m g / (4 kc) capped at 1.2 mm: every compression rate grows by sag / 1.2 mm."""
    sag = 120.0 * 9.81 / (4 * 2e5)
    r = optimize(
        table,
        FAR,
        variant="clear-band",
        vary=["stiffness"],
        constraints=[StaticDeflectionLimits({"z": 1.2e-3})],
    )
    assert r.success
    np.testing.assert_allclose(r.final.rates / table.rates, sag / 1.2e-3, rtol=1e-6)
    z = mountopt.static_deflection(r.final).cg_displacement["z"]
    assert abs(z) == pytest.approx(1.2e-3, rel=1e-6)


def test_mount_axis_deflection_limit(v6):
    r = optimize(
        v6, BAND, variant="clear-band", constraints=[StaticDeflectionLimits({"compression": 0.004})]
    )
    assert r.success
    defl = mountopt.static_deflection(r.final).mounts["deflection_compression_m"].abs()
    assert defl.max() <= 0.004 * (1 + 1e-6)
    assert defl.max() == pytest.approx(0.004, rel=1e-5)  # active: the original has 4.86 mm


def test_static_limit_on_problem_load_case(v6):
    torque = mountopt.LoadCase("drive_torque", moment=(0.0, 300.0, 0.0))
    system = v6.replace(load_cases=(torque,))
    rot0 = abs(mountopt.static_deflection(system, case="drive_torque").cg_displacement["ry"])
    limit_deg = 0.8 * math.degrees(rot0)
    r = optimize(
        system,
        BAND,
        variant="clear-band",
        constraints=[StaticDeflectionLimits({"ry": limit_deg}, load_cases=["drive_torque"])],
    )
    assert r.success
    ry = abs(mountopt.static_deflection(r.final, moment=(0, 300.0, 0)).cg_displacement["ry"])
    assert ry == abs(mountopt.static_deflection(r.final, case="drive_torque").cg_displacement["ry"])
    assert math.degrees(ry) == pytest.approx(limit_deg, rel=1e-5)


def test_separation_binds(table):
    r = optimize(
        table, FAR, variant="clear-band", vary=["stiffness"], constraints=[MinSeparation(1.5)]
    )
    assert r.success
    gaps = np.diff(mountopt.natural_frequencies(r.final))
    assert gaps.min() == pytest.approx(1.5, rel=1e-6)  # the original's smallest gap is 1.34 Hz
    assert np.abs(r.E).max() > 0.01


def test_roll_axis_alignment_binds(v6):
    assert roll_axes(v6).elastic_to_tra_deg > 10
    r = optimize(v6, BAND, variant="clear-band", constraints=[RollAxisAlignment(5.0)])
    assert r.success
    assert roll_axes(r.final).elastic_to_tra_deg == pytest.approx(5.0, abs=1e-4)


def test_roll_axes_of_decoupled_system(table):
    body = table.body
    system = table.replace(
        body=mountopt.Body(body.mass, body.inertia, cg=body.cg, crank_axis=(1.0, 0, 0))
    )
    axes = roll_axes(system)
    np.testing.assert_allclose(axes.torque_roll_axis, [1, 0, 0], atol=1e-12)
    assert axes.elastic_to_tra_deg < 1e-9
    assert axes.roll_mode_to_tra_deg < 1e-9
    f = mountopt.natural_frequencies(system)
    rx = math.sqrt(4 * 2e5 * 0.3**2 / 8.0) / (2 * math.pi)
    assert f[axes.roll_mode - 1] == pytest.approx(rx, rel=1e-12)


def test_energy_share_binds(v6):
    r = optimize(v6, FAR, variant="clear-band", constraints=[MinEnergyShare(70)])
    assert r.success
    s = shares(r.final)
    assert s.min() >= 70 - 1e-4
    assert s.min() == pytest.approx(70, abs=1e-3)  # the original's lowest is 39 %


def test_robust_interval_equals_expanded_band(v6):
    """The exact reduction: +-x on every mount's rates is clear-band on [lo/sqrt(1+x), hi/sqrt(1-x)]."""
    x = 0.10
    robust = optimize(v6, BAND, variant="clear-band", constraints=[RobustClearance(x)])
    expanded = optimize(
        v6, (BAND[0] / math.sqrt(1 + x), BAND[1] / math.sqrt(1 - x)), variant="clear-band"
    )
    assert robust.success and expanded.success
    assert pytest.approx(expanded.S, rel=1e-4) == robust.S


@pytest.mark.slow
def test_robust_corners_method_agrees(v6):
    a = optimize(v6, BAND, variant="clear-band", constraints=[RobustClearance(0.10)], starts=3)
    b = optimize(
        v6, BAND, variant="clear-band", constraints=[RobustClearance(0.10, "corners")], starts=3
    )
    assert a.success and b.success
    assert pytest.approx(b.S, rel=1e-5) == a.S
    assert not in_band(corner_frequencies(b.final, 0.10))


def test_infeasible_combination_is_infeasible(v6):
    crowd = [FrequencyWindows({"x": (7.0, 7.4), "z": (7.0, 7.4)}), MinSeparation(1.0)]
    r = optimize(v6, BAND, variant="clear-band", constraints=crowd, starts=3)
    assert r.status == "infeasible"
    assert not r.success


def test_window_outside_reach_is_infeasible(v6):
    r = optimize(
        v6,
        BAND,
        variant="clear-band",
        vary=["orientation"],
        bounds={"orientation": 3.0},
        constraints=[FrequencyWindows({"z": (12.0, 12.5)})],
    )
    assert not r.success
    assert r.status in ("infeasible", "check_failed")


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: MinEnergyShare(120), "percentage"),
        (lambda: FrequencyWindows({"q": (1, 2)}), "unknown DOF 'q'"),
        (lambda: FrequencyWindows({"z": (5, 4)}), "LO < HI"),
        (lambda: MinSeparation(-1), "positive"),
        (lambda: StaticDeflectionLimits({"compresion": 0.01}), "did you mean 'compression'"),
        (lambda: RollAxisAlignment(95), "between 0 and 90"),
        (lambda: RobustClearance(1.5), "fraction"),
        (lambda: RobustClearance(0.1, "corner"), "did you mean 'corners'"),
    ],
)
def test_bad_criteria(make, match):
    with pytest.raises(DesignError, match=match):
        make()


# --- what issue 7 must show ------------------------------------------------------------------
def test_clear_band_with_80_percent_decoupling(v6):
    original = shares(v6)
    assert original.min() < 50  # the original: 58, 76, 98, 67, 46, 39 %
    r = optimize(v6, BAND, variant="clear-band", constraints=[MinEnergyShare(80)], starts=10)
    assert r.success
    f = mountopt.natural_frequencies(r.final)
    assert not in_band(f)
    assert shares(r.final).min() >= 80 - 1e-4
    assert r.constraints["ok"].all()
    # Monte Carlo, every rate +-10 %: this design sits on the band edges, so it is not robust
    # (about 86 % of samples reach the band), and every sampled frequency lies between the
    # all-soft and all-stiff corner values, as the monotonicity of eigenvalues demands.
    mc = monte_carlo(r.final, Tolerances(stiffness=0.10), samples=100_000, band=BAND)
    f = r.frequencies_hz
    assert np.all(mc.frequencies_hz.min(axis=0) >= math.sqrt(0.9) * f * (1 - 1e-12))
    assert np.all(mc.frequencies_hz.max(axis=0) <= math.sqrt(1.1) * f * (1 + 1e-12))
    assert mc.any_in_band_probability > 0.5


def test_robust_redesign_survives_monte_carlo(v6):
    r = optimize(v6, BAND, variant="clear-band", constraints=[RobustClearance(0.10)], starts=5)
    assert r.success
    assert not in_band(mountopt.natural_frequencies(r.final))
    assert not in_band(corner_frequencies(r.final, 0.10))  # all 16 corners, with eigh
    # every rate of every mount independently within +-10 %: never in the band
    mc = monte_carlo(r.final, Tolerances(stiffness=0.10), samples=100_000, seed=1, band=BAND)
    assert mc.samples == 100_000
    assert mc.any_in_band_probability == 0.0
    # the original design at the same tolerance: always in the band
    assert (
        monte_carlo(
            v6, Tolerances(stiffness=0.10), samples=10_000, band=BAND
        ).any_in_band_probability
        == 1.0
    )


def test_robust_and_decoupled_together(v6):
    r = optimize(
        v6,
        BAND,
        variant="clear-band",
        constraints=[MinEnergyShare(80), RobustClearance(0.10)],
        starts=10,
    )
    assert r.success
    assert shares(r.final).min() >= 80 - 1e-4
    mc = monte_carlo(r.final, Tolerances(stiffness=0.10), samples=100_000, seed=2, band=BAND)
    assert mc.any_in_band_probability == 0.0
