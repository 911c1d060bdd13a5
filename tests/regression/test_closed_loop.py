"""Closed-loop behaviour: the simulate() contract and the sweep's qualitative result."""
import math

import numpy as np
import pytest

import tturt

SIM = tturt.SCENARIOS["simulation"]
EXP = tturt.SCENARIOS["experiment"]


@pytest.fixture(scope="module")
def paper_sweep():
    """The paper's sweep (PD and PD-SMC, the paper's rule and durations), each run once
    for the whole module (about 0.3 s)."""
    results = tturt.sweep("simulation", controllers=["pd", "pdsmc"], tilt_durations=tturt.PAPER_TILT_DURATIONS,
                          workers=2)
    return {(r.case.controller, r.case.tilt_duration): r.result for r in results}


# --- the contract ----------------------------------------------------------

def test_result_arrays_follow_the_contract():
    r = tturt.simulate(SIM.eta0, SIM.eta_d, t_end=3.0, control_period=0.02, step=0.002, tilt_duration=0.3)
    n = 150
    assert r.t.shape == (n,) and r.eta.shape == (n, 6) and r.nu.shape == (n, 6)
    assert r.alpha.shape == (n,) and r.thrust.shape == (n, 4) and r.dimless.shape == (n, 6)
    assert r.configuration.shape == (n,) and r.tilting.shape == (n,) and r.tilting.dtype == bool
    np.testing.assert_array_equal(r.t, np.arange(n) * 0.02)  # whole ticks, not summed floats
    np.testing.assert_array_equal(r.eta[0], SIM.eta0)       # the state before the first integration
    np.testing.assert_array_equal(r.nu[0], np.zeros(6))     # starts at rest
    np.testing.assert_allclose(r.dimless[0], 3.0, rtol=1e-12)  # the paper: every error starts at 3
    assert r.configuration[0] == 0 and not r.tilting[0]


def test_ticks_are_consistent(paper_sweep):
    r = paper_sweep[("pdsmc", 0.6)]
    # Thrust is zero exactly while tilting, and never zero for a whole control tick otherwise.
    np.testing.assert_array_equal(r.thrust[r.tilting], 0.0)
    assert np.all(np.any(r.thrust[~r.tilting] != 0.0, axis=1))
    # Outside tilts the servo rests at the configuration's angle.
    np.testing.assert_allclose(r.alpha[~r.tilting], r.configuration[~r.tilting] * math.pi / 2, atol=1e-12)
    # A tilt lasts ceil(T / dt) = 60 ticks and each starts with a configuration change.
    starts = np.flatnonzero(np.diff(r.tilting.astype(int)) == 1) + 1
    ends = np.flatnonzero(np.diff(r.tilting.astype(int)) == -1) + 1
    assert len(starts) == r.switches
    assert np.all(ends - starts[: len(ends)] == 60)
    changes = np.flatnonzero(np.diff(r.configuration) != 0) + 1
    np.testing.assert_array_equal(changes, starts)


def test_converged_is_the_last_ten_seconds_below_one(paper_sweep):
    """The documented rule (README, docs/model.md): every |e_i| / ref_i below 1 over the
    last 10 s. The same run cut at different t_end is the same trajectory, so cutting it
    just before and just after 10 s past its last excursion above 1 moves that excursion
    out of the window: the flag must flip there, and only a 10 s window (within a few
    ticks) flips it there."""
    for key in (("pdsmc", 1.2), ("pd", 0.9)):
        full = paper_sweep[key]
        excursions = np.flatnonzero(np.max(full.dimless, axis=1) >= 1.0)
        assert full.converged and 5.0 < full.t[excursions[-1]] < 40.0, key  # a late last excursion
        last = full.t[excursions[-1]]
        cut = {}
        for offset in (-0.05, 0.05):
            t_end = round(last + 10.0 + offset, 2)
            r = tturt.simulate(SIM.eta0, SIM.eta_d, controller=key[0], tilt_duration=key[1], t_end=t_end)
            np.testing.assert_array_equal(r.eta, full.eta[:len(r.t)])  # the same trajectory, cut
            cut[offset] = r.converged
        assert cut == {-0.05: False, 0.05: True}, (key, last)
    for r in paper_sweep.values():
        # The run's own metrics (accumulated in C++ over every tick) against its record.
        assert r.mean_error_norm == pytest.approx(np.mean(np.linalg.norm(r.dimless, axis=1)), rel=1e-12)
        assert r.final_max_dimless == pytest.approx(np.max(r.dimless[-1]), rel=1e-12)
    # Both outcomes occur in the paper's sweep, so the flag is not constant.
    assert {r.converged for r in paper_sweep.values()} == {True, False}


def test_instant_tilts_converge_to_the_set_point():
    for controller in ("pd", "pdsmc"):
        r = tturt.simulate(SIM.eta0, SIM.eta_d, controller=controller, tilt_duration=0.0, t_end=60.0)
        assert r.converged
        np.testing.assert_allclose(r.eta[-1], SIM.eta_d, atol=5e-3)


def test_divergence_is_flagged_not_silent():
    # A pitching moment beyond what the thrusters can hold drives the state out of the
    # model's Euler-angle domain (a set point there is refused up front).
    r = tturt.simulate(np.zeros(6), np.zeros(6), tilt_duration=0.0, t_end=20.0, body_wrench=[0, 0, 0, 0, 400.0, 0])
    assert r.diverged and not r.converged
    assert math.isinf(r.final_max_dimless) and math.isinf(r.mean_error_norm)
    k = int(round(r.diverged_at / 0.01))
    assert np.all(np.isfinite(r.eta[:k])) and np.all(np.isnan(r.eta[k:]))


# --- the sweep's qualitative result -----------------------------------------

def test_pdsmc_beats_pd_up_to_900_ms(paper_sweep):
    for duration in (0.3, 0.6, 0.9):
        pd, smc = paper_sweep[("pd", duration)], paper_sweep[("pdsmc", duration)]
        assert smc.mean_error_norm < 0.8 * pd.mean_error_norm, duration


def test_slower_tilts_are_harder(paper_sweep):
    """The paper's Fig 9 trend, with margins that are not knife-edge: the longest converging
    tilt (1.2 s) costs clearly more than the shortest (0.3 s; measured +30 % PD, +165 %
    PD-SMC), and at 1.5 s both laws fall into the roll/pitch limit cycle, not converging and
    at least twice the error norm of any shorter tilt (measured 2.9 x and 3.4 x). The
    step-by-step order is pinned by tests/regression/test_published_tables.py against the docs' table."""
    for controller in ("pd", "pdsmc"):
        norms = {d: paper_sweep[(controller, d)].mean_error_norm for d in tturt.PAPER_TILT_DURATIONS}
        assert norms[1.2] > 1.2 * norms[0.3], (controller, norms)
        assert all(paper_sweep[(controller, d)].converged for d in tturt.PAPER_TILT_DURATIONS if d < 1.5), controller
        assert not paper_sweep[(controller, 1.5)].converged
        assert norms[1.5] > 2.0 * max(norms[d] for d in tturt.PAPER_TILT_DURATIONS if d < 1.5), (controller, norms)


def test_experiment_scenario_pdsmc_reduces_the_error_norm_at_300_ms():
    runs = {c: tturt.simulate(EXP.eta0, EXP.eta_d, controller=c, tilt_duration=0.3, **EXP.options)
            for c in ("pd", "pdsmc")}
    assert runs["pdsmc"].mean_error_norm < 0.9 * runs["pd"].mean_error_norm
    # The CG offset's restoring moment pulls the pitch towards level: a steady offset
    # from the -30 deg set point that the vehicle without it does not have.
    clean = tturt.simulate(EXP.eta0, EXP.eta_d, controller="pdsmc", tilt_duration=0.3)
    last = runs["pdsmc"].t >= 50.0
    offset = np.mean(runs["pdsmc"].eta[last, 4]) - EXP.eta_d[4]
    clean_offset = np.mean(clean.eta[last, 4]) - EXP.eta_d[4]
    assert offset > 2 * math.pi / 180
    assert abs(clean_offset) < offset


def test_sign_function_chatters_and_sigmoid_does_not():
    """The paper's Fig 4: sign(s) makes the thrust command oscillate."""
    variation = {}
    for kind in ("sigmoid", "sign", "saturation"):
        r = tturt.simulate(SIM.eta0, SIM.eta_d, switching_function=kind, tilt_duration=0.3, t_end=30.0)
        variation[kind] = np.sum(np.abs(np.diff(r.thrust, axis=0)))
    assert variation["sign"] > 20 * variation["sigmoid"]
    assert variation["sign"] > 20 * variation["saturation"]


def test_options_change_the_run():
    base = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=5.0)
    limited = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=5.0, max_thrust=5.0)
    assert np.max(np.abs(limited.thrust)) <= 5.0 + 1e-12 < np.max(np.abs(base.thrust))
    noisy_a = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=5.0, eta_noise_std=0.01, seed=1)
    noisy_b = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=5.0, eta_noise_std=0.01, seed=1)
    noisy_c = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=5.0, eta_noise_std=0.01, seed=2)
    np.testing.assert_array_equal(noisy_a.eta, noisy_b.eta)  # seeded: reproducible
    assert not np.array_equal(noisy_a.eta, noisy_c.eta)
    assert not np.array_equal(noisy_a.eta, base.eta)
    # The record holds the true state: the noise never reaches the plant's own state rows.
    np.testing.assert_array_equal(noisy_a.eta[0], base.eta[0])


def test_failed_thruster_never_pushes():
    r = tturt.simulate(np.zeros(6), [0.3, 0, 0, 0, 0, 0], tilt_duration=0.0, t_end=2.0, failed_thrusters=[0, 1, 2, 3])
    np.testing.assert_array_equal(r.eta, np.zeros_like(r.eta))  # no thrust at all: nothing moves
    assert np.any(r.thrust != 0.0)  # while the controller still asks for some


def test_paper_simplification_holds_x_and_y_while_vertical():
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, t_end=20.0, restrict_xy_in_vertical=True)
    vertical = np.flatnonzero(r.configuration == 1)
    vertical = vertical[vertical + 1 < len(r.t)]
    vertical = vertical[r.configuration[vertical + 1] == 1]  # ticks whose whole interval is vertical
    assert len(vertical) > 100
    np.testing.assert_array_equal(r.eta[vertical + 1, :2], r.eta[vertical, :2])
    np.testing.assert_array_equal(r.nu[vertical + 1, :2], 0.0)
    full = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, t_end=20.0)
    assert np.any(full.eta[vertical + 1, :2] != full.eta[vertical, :2])


def test_paper_simplification_reproduces_pd_failing_from_900_ms():
    """With the paper's own plant simplification, its PD claim holds in this model."""
    results = tturt.sweep("simulation", controllers=["pd", "pdsmc"], tilt_durations=[0.6, 0.9],
                          workers=2, restrict_xy_in_vertical=True)
    outcome = {(r.case.controller, r.case.tilt_duration): r.result.converged for r in results}
    assert outcome == {("pd", 0.6): True, ("pd", 0.9): False, ("pdsmc", 0.6): True, ("pdsmc", 0.9): True}


def test_dimensionless_errors_of_logged_poses_match_the_simulators():
    from tturt.run.simulation import dimensionless_errors

    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=5.0)
    np.testing.assert_allclose(dimensionless_errors(r.eta, SIM.eta_d), r.dimless, rtol=0, atol=1e-14)
    assert dimensionless_errors(np.zeros((0, 6)), SIM.eta_d).shape == (0, 6)
