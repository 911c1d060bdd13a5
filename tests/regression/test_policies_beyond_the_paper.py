"""Issue 6's targets as closed-loop regressions with margins (the full-size figures are
measured by tools/study_policies.py and reported in docs/beyond-the-paper.md): the policies that hold
with 3.5 s tilts, tilt control, no chatter at rest, and the paper's rule unchanged."""
import math

import numpy as np
import pytest

import tturt
from tturt.run.simulation import random_model_errors, random_starts

SIM = tturt.SCENARIOS["simulation"]
DURATIONS = (0.3, 0.6, 0.9, 1.2, 1.5, 2.0, 2.5, 3.0, 3.5)
NOISE = [0.005] * 3 + [math.radians(0.5)] * 3
PREDICTIVE = dict(switching_policy="predictive", gains="tuned")
RATE_GATE = dict(switching_policy="rate-gate", gains="tuned")


def paper_run(tilt, **options):
    return tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=tilt, **options)


def switches_in_last(result, seconds):
    c = result.configuration[result.t >= result.t[-1] - seconds + 1e-9].astype(int)
    return int(np.count_nonzero(np.diff(c)))


@pytest.mark.parametrize("tilt", DURATIONS)
def test_predictive_converges_on_the_papers_scenario_up_to_3_5_s(tilt):
    r = paper_run(tilt, **PREDICTIVE)
    assert r.converged, tilt
    assert r.mean_error_norm < 1.25  # measured 0.43-1.08; the paper's rule: 4.3-13 from 1.5 s


def test_predictive_error_norm_at_1_5_s():
    assert paper_run(1.5, **PREDICTIVE).mean_error_norm <= 0.8  # measured 0.71


@pytest.fixture(scope="module")
def random_cases():
    # Seed 11: used by no tuning and by no other check.
    return list(zip(random_starts(12, 11), random_model_errors(12, 1011)))


@pytest.mark.parametrize("policy, floor", [(PREDICTIVE, 11), (RATE_GATE, 11)])
@pytest.mark.parametrize("tilt", [1.5, 3.0])
def test_random_starts_converge_nominal_and_with_model_error(random_cases, policy, floor, tilt):
    """12 seeded random starts (±0.5 m, ±30 deg), nominal and with ±20 % error on M and D.
    tools/study_policies.py measures 100 % over 50 starts for both; here at least 11 of 12."""
    for with_error in (False, True):
        converged = sum(
            tturt.simulate(eta0, SIM.eta_d, tilt_duration=tilt, model_error=error if with_error else None,
                           **policy).converged
            for eta0, error in random_cases)
        assert converged >= floor, (policy, tilt, with_error, converged)
    # The paper's rule, for contrast: most of these fail at 3 s.
    if tilt == 3.0 and policy is PREDICTIVE:
        assert sum(tturt.simulate(e, SIM.eta_d, tilt_duration=3.0).converged for e, _ in random_cases) <= 3


def test_tilt_control_holds_to_3_s_with_the_lowest_error():
    assert paper_run(1.5, tilt_control=True).mean_error_norm <= 0.6  # measured 0.56
    for tilt in (2.0, 2.5, 3.0):
        assert paper_run(tilt, tilt_control=True).converged, tilt


@pytest.mark.parametrize("policy", [PREDICTIVE, RATE_GATE, dict(switching_policy="predictive")])
@pytest.mark.parametrize("tilt", [0.3, 1.5, 3.0])
def test_no_chatter_at_rest(policy, tilt):
    """At most 2 switches in the last 20 s, with and without sensor noise; the paper's rule
    switches 3-61 times there."""
    quiet = paper_run(tilt, **policy)
    noisy = paper_run(tilt, eta_noise_std=NOISE, seed=3, **policy)
    assert quiet.converged and noisy.converged
    assert switches_in_last(quiet, 20.0) <= 2 and switches_in_last(noisy, 20.0) <= 2


def test_the_papers_rule_chatters_at_rest():
    """What the deadband fixes: the maximum of tiny errors flips between the halves."""
    assert switches_in_last(paper_run(0.3, eta_noise_std=NOISE, seed=3), 20.0) > 10
