"""Frequency sensitivities from CasADi AD against central finite differences of eigh."""

import numpy as np
import pytest

import mountopt
from mountopt.analysis import frequency_sensitivities
from mountopt.model import DesignSpace

# Central-difference steps per group (m, rate factor, deg): the truncation error is
# O(h^2 f''') ~ 1e-9 relative and the round-off O(eps / h) ~ 1e-10, so 1e-6 is generous.
STEPS = {"position": 1e-5, "stiffness": 1e-5, "orientation": 1e-3}


@pytest.mark.parametrize("name", ["v6_diesel", "v6_diesel_paper_allfree"])
def test_sensitivities_match_central_differences(name):
    system = mountopt.load_problem(name)
    sens = frequency_sensitivities(system)
    space = DesignSpace(system, scales={"position": 1.0, "stiffness": 1.0, "orientation": 1.0})
    fd = np.empty((space.size, 6))
    for j, p in enumerate(space.parameters):
        h = STEPS[p.group]
        e = np.zeros(space.size)
        e[j] = h
        up = mountopt.natural_frequencies(space.system_at(e))
        down = mountopt.natural_frequencies(space.system_at(-e))
        fd[j] = (up - down) / (2 * h)
    ad = sens.drop(columns="unit").to_numpy()
    scale = np.abs(fd).max(axis=0)
    np.testing.assert_allclose(ad, fd, rtol=0, atol=1e-6 * scale.max())
    assert list(sens.index.names) == ["mount", "group", "parameter"]
    assert len(sens) == 28


def test_subset_and_units(v6):
    sens = frequency_sensitivities(v6, vary=["orientation"], mounts=["2"])
    assert sens.index.get_level_values("parameter").tolist() == ["theta_x", "theta_y", "theta_z"]
    assert set(sens["unit"]) == {"Hz/deg"}


def test_stiffness_sensitivity_sums_to_half_frequency(v6):
    """f ~ sqrt(k): scaling every rate by (1+e) gives df/de = f/2 at e = 0, summed over mounts."""
    sens = frequency_sensitivities(v6, vary=["stiffness"]).drop(columns="unit")
    np.testing.assert_allclose(
        sens.sum(axis=0).to_numpy(), mountopt.natural_frequencies(v6) / 2, rtol=1e-10
    )
