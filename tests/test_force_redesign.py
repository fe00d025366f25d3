"""Redesign for transmitted force: the force variant, --max-force, grid honesty, the sweep."""

import json
from importlib import resources

import numpy as np
import pytest

import mountopt
from mountopt.analysis import frequency_response
from mountopt.criteria import MaxForce
from mountopt.optimize import Redesign, RedesignProblem, optimize
from mountopt.studies import row_system, sweep

BAND = (9.0, 13.5)
IDLE = (600.0, 750.0)


@pytest.fixture(scope="module")
def idle():
    return mountopt.load_problem("v6_diesel_idle")


def fine_peak(system, points=2001, rpm=IDLE, measure="rss_mount_force_n"):
    """Independent: numpy forced response on a grid 100x finer than the NLP's 21 points."""
    return frequency_response(system, rpm=rpm, points=points).peak(measure)[0]


@pytest.fixture(scope="module")
def clear_band(idle):
    return optimize(idle, BAND, variant="clear-band", starts=10)


@pytest.fixture(scope="module")
def force_same_size(idle, clear_band):
    size = float(np.sum(clear_band.E**2))
    return optimize(idle, variant="force", max_size=size, starts=10)


@pytest.mark.xdist_group("force_optima")  # one worker runs the two optima
def test_force_optimum_beats_clear_band_at_the_same_size(idle, clear_band, force_same_size):
    """issue 12's must-show: same size of change, lower peak RSS mount force at idle."""
    r = force_same_size
    assert r.success, r.message
    assert float(np.sum(r.E**2)) <= float(np.sum(clear_band.E**2)) * (1 + 1e-6)
    ours, theirs = fine_peak(r.final), fine_peak(clear_band.final)
    assert ours < theirs
    # the proxy and the real goal differ: the force optimum keeps a frequency in the band
    f = mountopt.natural_frequencies(r.final)
    assert np.any((f > BAND[0]) & (f < BAND[1]))
    # and the band-clearing design already lowers the force a lot
    assert theirs < 0.6 * fine_peak(idle)


@pytest.mark.xdist_group("force_optima")  # one worker runs the two optima
def test_reported_peak_comes_from_the_fine_grid(force_same_size):
    r = force_same_size.response
    assert r.fine_points >= 10 * (r.nlp_points - 1)
    # the reported value is the fine grid's: recompute it independently, finer still
    assert r.value == pytest.approx(fine_peak(force_same_size.final), rel=1e-3)
    assert force_same_size.peak_force_n == r.value  # measure rss, statistic peak
    # the NLP's grid never sees more than the fine grid; refinement keeps them close
    assert r.nlp_value <= r.value * (1 + 1e-9)
    assert r.value <= r.nlp_value * (1 + 1e-3) or r.refinements == 5
    assert r.initial_peak_force_n == pytest.approx(
        fine_peak(mountopt.load_problem("v6_diesel_idle")), rel=1e-3
    )
    d = force_same_size.to_dict()
    assert d["peak_force_n"] == r.peak_force_n
    assert d["response"]["refinements"] == r.refinements


def test_coarse_grid_is_refined(idle):
    """With 4 grid points the optimiser hides the peak between them; the fine check finds it,
    the grid's points move there (same size: no new build) and the problem is solved again
    until the grid agrees. (The lifted form: the modal form's optimum on this grid, 7.73 N
    against 8.24 N, peaks on the range's end, a grid point, and needs no refinement.)"""
    r = optimize(
        idle, variant="force", max_size=2.0, grid_points=4, starts=2, response_form="lifted"
    )
    assert r.success
    assert r.response.refinements >= 1
    assert r.response.nlp_points == 4
    grid = np.asarray(r.problem.nlp_grid)
    assert not np.allclose(grid, np.linspace(*IDLE, 4))
    assert grid[0] == IDLE[0] and grid[-1] == IDLE[1]  # the range's ends stay
    assert r.response.value == pytest.approx(fine_peak(r.final), rel=1e-3)


@pytest.mark.xdist_group("force_optima")  # one worker runs the two optima
def test_max_force_constraint_holds_on_the_fine_grid(idle, clear_band):
    limit = 0.9 * fine_peak(clear_band.final)
    r = optimize(idle, BAND, variant="clear-band", constraints=[MaxForce(limit)], starts=5)
    assert r.success, r.message
    assert fine_peak(r.final) <= limit * (1 + 1e-5)
    assert r.S > clear_band.S  # the constraint costs change
    rows = r.constraints[r.constraints["criterion"] == "peak RSS mount force (N)"]
    assert bool(rows["ok"].iloc[0])
    f = mountopt.natural_frequencies(r.final)
    assert not np.any((f > BAND[0]) & (f < BAND[1]))


def test_mean_square_statistic(idle):
    r = optimize(idle, variant="force", max_size=2.0, statistic="mean_square", starts=2)
    assert r.success
    fine = frequency_response(r.final, rpm=IDLE, points=r.response.fine_points)
    rms = np.sqrt(np.trapezoid(fine.rss_mount_force_n**2, fine.values) / (IDLE[1] - IDLE[0]))
    assert r.response.value == pytest.approx(rms, rel=1e-9)
    assert r.response.label == "RMS RSS mount force"
    start = frequency_response(idle, rpm=IDLE, points=r.response.fine_points)
    assert rms < np.sqrt(np.trapezoid(start.rss_mount_force_n**2, start.values) / 150.0)


def cycle_peak(vectors):
    """The largest |Re(v e^{i theta})| over a cycle, by sampling 720 phases (independent of the
    ellipse formula; sampling error below 1e-5 relative), for complex vectors (N, 3)."""
    theta = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
    turned = np.real(vectors[:, None, :] * np.exp(1j * theta)[None, :, None])
    return float(np.linalg.norm(turned, axis=2).max())


@pytest.mark.parametrize(
    ("measure", "check"),
    [
        (
            "resultant",
            lambda s: cycle_peak(frequency_response(s, rpm=IDLE, points=2001).support_force[0]),
        ),
        (
            "mount:3",
            lambda s: cycle_peak(
                frequency_response(s, rpm=IDLE, points=2001).mount_forces_local[0][:, 2]
            ),
        ),
    ],
)
def test_other_measures(idle, measure, check):
    r = optimize(idle, variant="force", max_size=1.0, measure=measure, starts=2)
    assert r.success, r.message
    assert r.response.value == pytest.approx(check(r.final), rel=2e-3)
    assert r.response.value < r.response.initial_value


def test_acceleration_measure(idle):
    p = (0.3, 0.2, 0.1)
    r = optimize(
        idle, variant="force", max_size=1.0, measure="acceleration", measure_point=p, starts=2
    )
    assert r.success
    fine = frequency_response(r.final, rpm=IDLE, points=2001)
    acc = cycle_peak(fine.point_motion(p, "acceleration")[0])  # the vector's peak over a cycle
    assert r.response.value == pytest.approx(acc, rel=2e-3)
    assert r.response.unit == "m/s^2"


def test_force_with_band_clears_it(idle):
    r = optimize(idle, BAND, variant="force", max_size=5.0, starts=3)
    assert r.success
    f = mountopt.natural_frequencies(r.final)
    assert not np.any((f > BAND[0]) & (f < BAND[1]))


def test_lifted_response_disagreeing_with_numpy_is_check_failed(idle, monkeypatch):
    from mountopt.optimize import SolverOptions

    problem = RedesignProblem(idle, variant="force", max_size=1.0)
    redesign = Redesign(problem, options=SolverOptions(response_form="lifted"))
    real = redesign.nlp.solve

    def lying(*args, **kwargs):
        raw = real(*args, **kwargs)
        x = raw.x.copy()
        x[-30:-1] *= 1.01  # the lifted responses, off by 1 %
        return type(raw)(**{**raw.__dict__, "x": x})

    monkeypatch.setattr(redesign.nlp, "solve", lying)
    r = redesign.solve(raise_on_failure=False)
    assert r.status == "check_failed"
    assert "forced responses differ" in r.message


def test_bad_force_options(idle, v6):
    from mountopt.errors import DesignError

    with pytest.raises(DesignError, match="no \\[\\[excitations\\]\\]"):
        RedesignProblem(v6, variant="force")
    with pytest.raises(DesignError, match="did you mean 'resultant'"):
        RedesignProblem(idle, variant="force", measure="resultnt")
    with pytest.raises(DesignError, match="unknown mount '9'"):
        Redesign(RedesignProblem(idle, variant="force", measure="mount:9"))
    with pytest.raises(DesignError, match="needs a band"):
        RedesignProblem(idle, variant="clear-band").require_band()


def test_cli_force_variant(cli):
    r = cli("optimize", "v6_diesel_idle", "--variant", "force", "--max-size", "2", "--json")
    assert r.code == 0, r.err
    d = json.loads(r.out)
    assert d["success"] and d["peak_force_n"] > 0
    assert d["peak_force_n"] == d["response"]["peak_force_n"]
    assert "n_in_band" not in d  # no band given
    text = cli(
        "optimize",
        "v6_diesel_idle",
        "--variant",
        "clear-band",
        "--band",
        "9",
        "13.5",
        "--max-force",
        "6",
    )
    assert text.code == 0, text.err
    assert "peak RSS mount force" in text.out
    assert cli("optimize", "v6_diesel_idle", "--variant", "penalty").code == 2


def test_force_sweep_front(idle, tmp_path):
    out = tmp_path / "force.csv"
    r = sweep(idle, None, "force", points=5, value_range=(0.0, 6.0), starts=3, out=out, jobs=2)
    t = r.table
    assert t["success"].astype(str).eq("True").all()
    # a larger allowed change never transmits more (each point is an optimum of its limit)
    peaks = t.sort_values("max_size")["response_value"].to_numpy()
    assert np.all(np.diff(peaks) <= 1e-3 * peaks[:-1])
    assert np.all(t["S"] <= t["max_size"] * (1 + 1e-6) + 1e-7)
    for _, row in t.iterrows():
        # the check's grid (401 points) samples the peak a 4001-point grid finds (1e-5 here)
        finer = fine_peak(row_system(row, r.spec), points=4001)
        assert finer * (1 - 1e-4) <= row["response_value"] <= finer * (1 + 1e-9)
    # S <= 0 is met to IPOPT's tolerance (S ~ 1e-8, |E| ~ 1e-4): the force moves to first
    # order in E, a few 1e-4 of itself at most
    assert peaks[0] == pytest.approx(fine_peak(idle, points=201), rel=1e-3)


@pytest.mark.slow
def test_symbolic_response_form_passes_the_same_check(idle):
    """The symbolic 12x12 solve (the benchmark's alternative): its responses agree with numpy
    on the grid (else check_failed), and it lowers the force under the same size limit."""
    from mountopt.optimize import SolverOptions

    problem = RedesignProblem(idle, variant="force", max_size=1.0, grid_points=3)
    symbolic = Redesign(problem, options=SolverOptions(response_form="symbolic")).solve(starts=1)
    assert symbolic.success, symbolic.message
    assert symbolic.response.value < 0.8 * symbolic.response.initial_value
    assert float(np.sum(symbolic.E**2)) <= 1.0 * (1 + 1e-6)


# --- the modal response form ---------------------------------------------------------------
def _grid_measure_at(nlp, problem, E, settings):
    """The NLP's response expressions on its grid at the design ``E``, every lifted variable
    at its start: eigh's eigenpairs (converged), the lifted form's motion by numpy's solve."""
    values = nlp.values_for(problem)
    x, p, _ = nlp.start_vector(E, values)
    return np.array(nlp.grid_measure_function(settings)(x, p)).ravel()


@pytest.mark.parametrize("measure", ["rss", "resultant", "acceleration"])
def test_modal_form_equals_the_lifted_at_random_designs(idle, measure):
    """Where the damping is proportional the modes diagonalise K*(w) = (1 + i eta) K: the
    modal form's explicit responses equal the lifted form's (and numpy's, independently) at
    any design, to round-off."""
    from mountopt.optimize import SolverOptions
    from mountopt.optimize.check import CheckedDesign
    from mountopt.optimize.nlp import RedesignNLP
    from mountopt.optimize.response_block import measure_values

    problem = RedesignProblem(idle, variant="force", max_size=50.0, measure=measure)
    settings = problem.response_settings()
    modal = RedesignNLP(problem, SolverOptions(response_form="modal"))
    lifted = RedesignNLP(problem, SolverOptions(response_form="lifted"))
    assert modal.context.response(settings).form == "modal"
    # no variables per slot (the RSS's 6x6 Gram matrix: 21 for all slots)
    assert modal.n_variables <= lifted.n_variables - 12 * settings.points + 21
    space = problem.space
    rng = np.random.default_rng(7)
    for _ in range(5):
        E = rng.uniform(np.maximum(space.lower, -3.0), np.minimum(space.upper, 3.0))
        m = _grid_measure_at(modal, problem, E, settings)
        ref = _grid_measure_at(lifted, problem, E, settings)
        numpy = measure_values(
            CheckedDesign(space, E, settings).response(settings, "nlp"), settings
        )
        assert np.max(np.abs(m - ref)) <= 1e-9 * np.max(ref)
        assert np.max(np.abs(m - numpy)) <= 1e-9 * np.max(numpy)


@pytest.mark.xdist_group("force_optima")  # one worker runs the optima
def test_modal_and_lifted_forms_reach_the_same_optimum(idle, force_same_size):
    """The default form on v6_diesel_idle is modal (one loss factor 0.1); the lifted form
    from the same starts reaches the same peak on the fine grid, every start succeeding."""
    from mountopt.optimize import SolverOptions

    problem = force_same_size.problem
    redesign = Redesign(problem)
    assert redesign.nlp.context.response(problem.response_settings()).form == "modal"
    lifted = Redesign(problem, options=SolverOptions(response_form="lifted")).solve(starts=10)
    assert lifted.success and force_same_size.success
    assert force_same_size.peak_force_n == pytest.approx(lifted.peak_force_n, rel=1e-5)
    assert force_same_size.peak_force_n == pytest.approx(fine_peak(force_same_size.final), rel=1e-3)
    assert (force_same_size.starts["status"] == "optimal").sum() == (
        lifted.starts["status"] == "optimal"
    ).sum()


def test_modal_form_is_refused_without_proportional_damping(idle, cli, tmp_path):
    """One mount's loss factor changed: K* is no longer (1 + i eta) K, the modes do not
    diagonalise it; "auto" builds the lifted form, an explicit "modal" says why not."""
    from mountopt.errors import DesignError
    from mountopt.optimize import SolverOptions
    from mountopt.optimize.response_block import proportional_loss_factor

    mounts = list(idle.mounts)
    mounts[0] = mounts[0].replace(loss_factor=(0.2, 0.2, 0.2))
    uneven = idle.replace(mounts=tuple(mounts))
    assert proportional_loss_factor(uneven) == (None, "the loss factors differ (0.1 to 0.2)")
    damped = list(idle.mounts)
    damped[1] = damped[1].replace(damping=(0.0, 0.0, 50.0))
    viscous = idle.replace(mounts=tuple(damped))
    assert proportional_loss_factor(viscous)[1] == "mount 2 has viscous damping"
    problem = RedesignProblem(uneven, variant="force", max_size=1.0, grid_points=3)
    auto = Redesign(problem)
    assert auto.nlp.context.response(problem.response_settings()).form == "lifted"
    with pytest.raises(DesignError, match="modal response form needs proportional damping, but "
                       "the loss factors differ"):  # fmt: skip
        Redesign(problem, options=SolverOptions(response_form="modal"))
    with pytest.raises(DesignError, match="unknown response form 'modl'; did you mean 'modal'"):
        SolverOptions(response_form="modl")
    text = (resources.files("mountopt.problems") / "v6_diesel_idle.toml").read_text()
    uneven_file = tmp_path / "uneven.toml"
    uneven_file.write_text(text.replace("loss_factor = 0.1", "loss_factor = 0.2", 1))
    r = cli("optimize", str(uneven_file), "--variant", "force", "--max-size", "1",
            "--response-form", "modal")  # fmt: skip
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1, r.err
    assert "the loss factors differ (0.1 to 0.2)" in r.err and "use lifted" in r.err
