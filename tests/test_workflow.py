"""What a result says to the engineer (issue 15, results): nearness, plain words, HTML."""

import re

import pytest

import mountopt
from mountopt.optimize import optimize

BAND = (9.0, 13.5)


@pytest.fixture(scope="module")
def cleared(v6):
    return optimize(v6, BAND, variant="clear-band", starts=3, seed=0)


def test_clear_band_says_how_near_the_band_it_sits(cleared):
    m = re.search(r"nearest ([0-9.]+) Hz \(([0-9.e-]+) Hz (below|above)\)", cleared.message)
    assert m, cleared.message
    f = cleared.frequencies_hz
    near = float(m.group(1))
    gap = min(abs(f - BAND[0]).min(), abs(f - BAND[1]).min())
    assert min(abs(f - near)) < 1e-3 and float(m.group(2)) == pytest.approx(gap, rel=1e-2)
    # the quick start's design sits 0.001 Hz from the band: fragile under a 10 % tolerance
    assert "--robust-stiffness" in cleared.message


def test_a_margin_removes_the_advice(v6):
    r = optimize(v6, BAND, variant="clear-band", margin=1.0, starts=3, seed=0)
    assert r.success and "nearest" in r.message and "--robust-stiffness" not in r.message


def test_penalty_says_plainly_that_the_band_is_not_cleared(v6):
    r = optimize(v6, BAND, variant="penalty", vary=["orientation"], starts=3, seed=0)
    assert r.success  # the status stays: the penalty problem was solved
    if r.n_in_band:
        assert r.message.startswith("the band is not cleared:"), r.message
        assert f"{r.n_in_band} frequencies left in 9-13.5 Hz" in r.message
    else:
        assert r.message.startswith("0 frequencies in 9-13.5 Hz"), r.message


def test_jupyter_shows_tables(v6, cleared):
    page = mountopt.analyze(v6)._repr_html_()
    assert page.count("<table") == 2 and "Modes of v6_diesel" in page and "16.4" in page
    page = cleared._repr_html_()
    assert page.count("<table") == 2 and "optimal (success)" in page
    assert "theta_y" in page and "8.999" in page
