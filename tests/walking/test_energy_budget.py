"""The walk's work-energy budget on a sprung ankle: its residual is the time
step's error (it halves with dt and extrapolates to nothing), not a missing term
(exodrake.walking.metrics.energy_budget; analyses/energy_residual_study.py
measures 0.5, 0.25 and 0.125 ms)."""

import pytest

from exodrake.machine.anthropometry import PatientConfig
from exodrake.stages.walk import make_config
from exodrake.walking.metrics import energy_budget
from exodrake.walking.simulation import simulate_walk
from tests.helpers import sprung_geometry

#: The residual and the time stepping's own dissipation, at dt / 2 over at dt:
#: a first-order error halves.  Measured 0.50 and 0.54 (2 steps, 0.25 and 0.125 ms).
FIRST_ORDER_RATIO = (0.45, 0.60)
#: |2 r(dt / 2) - r(dt)|, r the residual relative to the energy that flowed:
#: what would be left at dt -> 0 of a first-order error, i.e. a missing term.
#: Measured 8e-4; the 2 % check's tolerance is 0.02.
EXTRAPOLATED_RESIDUAL_TOLERANCE = 3e-3


@pytest.fixture(scope="module")
def walks():
    out = {}
    for dt in (2.5e-4, 1.25e-4):
        config = make_config(PatientConfig(75.0, 1.75), steps=2, time_step_s=dt)
        out[dt] = simulate_walk(sprung_geometry(), config)
    return out


@pytest.mark.slow
def test_the_sprung_residual_is_the_time_steps_error(walks):
    coarse, fine = walks[2.5e-4], walks[1.25e-4]
    b_coarse, b_fine = energy_budget(coarse), energy_budget(fine)
    assert b_coarse.residual_relative > 0.03  # the check is not vacuous: 4.5 % measured
    ratio = b_fine.residual_J / b_coarse.residual_J
    assert FIRST_ORDER_RATIO[0] <= ratio <= FIRST_ORDER_RATIO[1]
    dissipated = (fine.step_energy_terms_J["dissipation"][-1]
                  / coarse.step_energy_terms_J["dissipation"][-1])
    assert FIRST_ORDER_RATIO[0] <= dissipated <= FIRST_ORDER_RATIO[1]
    extrapolated = 2 * b_fine.residual_relative - b_coarse.residual_relative
    assert abs(extrapolated) <= EXTRAPOLATED_RESIDUAL_TOLERANCE
    # The implicit steps' own dissipation is most of it (measured 1.24 x the
    # residual at 0.25 ms; the loop constraints' work gives some back).
    assert 1.0 <= coarse.step_energy_terms_J["dissipation"][-1] / b_coarse.residual_J <= 1.5
