"""The controller's new parts against the independent NumPy model (reference_model.py):
closed loops of tturt.simulate (C++) and simulate_reference compared tick by tick for
the rate-gate switching policy, control while tilting, controller-side thruster
failures and the tilt gate with a servo slower than the controller assumes; and unit
tests of the allocator B_w(alpha)^+ of the working thrusters."""
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import reference_model as rm
import tturt
from tturt import _core

DEG = math.pi / 180
PAPER = dict(eta0=[0.3, -0.3, 0.0, 30 * DEG, -30 * DEG, 30 * DEG], eta_d=[0.0, 0.0, 0.3, 0.0, 0.0, 0.0])
#: Close to the set point: the vertical half's errors (d_z = 0.2, d_roll = 0.15) stay
#: below the default deadband 0.25 while the horizontal ones shrink.
NEAR = dict(eta0=[0.05, -0.03, 0.02, 1.5 * DEG, 0.0, 2 * DEG], eta_d=[0.0] * 6)
#: RK4 step 0.002 s (5 per control tick): fast enough for the NumPy model.
FAST = dict(control_period=0.01, step=0.002)
RATE_GATE = dict(switching_policy="rate-gate")

#: name -> (scenario, tturt.simulate options, least number of switches the run makes).
CASES = {
    # With the default gate (0.1) the first switch the rate gate lets through is at
    # 9.25 s (the horizontal half coasts too fast before): 17 s give two.
    "rate-gate-1.5": (PAPER, dict(tilt_duration=1.5, t_end=17.0, **RATE_GATE, **FAST), 2),
    "rate-gate-1.5-gate-0.5-deadband-0.5": (PAPER, dict(
        tilt_duration=1.5, t_end=7.0, **RATE_GATE, policy_options=dict(gate=0.5, deadband=0.5), **FAST), 2),
    # Near the set point: the default deadband holds every switch the paper rule wants ...
    "rate-gate-near-default": (NEAR, dict(tilt_duration=1.5, t_end=6.0, **RATE_GATE, **FAST), 0),
    # ... a smaller one lets them through, the gate deciding when.
    "rate-gate-near-deadband-0.1-gate-0.3": (NEAR, dict(
        tilt_duration=1.5, t_end=6.0, **RATE_GATE, policy_options=dict(deadband=0.1, gate=0.3), **FAST), 2),
    "rate-gate-near-deadband-0.1": (NEAR, dict(
        tilt_duration=1.5, t_end=6.0, **RATE_GATE, policy_options=dict(deadband=0.1), **FAST), 1),
    "tilt-control-paper-1.5": (PAPER, dict(tilt_duration=1.5, t_end=6.0, tilt_control=True, **FAST), 3),
    "tilt-control-rate-gate-1.5": (PAPER, dict(
        tilt_duration=1.5, t_end=5.5, tilt_control=True, **RATE_GATE,
        policy_options=dict(gate=1.0, deadband=1.0), **FAST), 3),
    # The unharmful allocation while tilting (a tilt-control option), under two policies.
    "tilt-control-unharmful-paper-1.5": (PAPER, dict(
        tilt_duration=1.5, t_end=6.0, tilt_control=True, tilt_allocation="unharmful", **FAST), 2),
    "tilt-control-unharmful-rate-gate-1.5": (PAPER, dict(
        tilt_duration=1.5, t_end=5.5, tilt_control=True, tilt_allocation="unharmful", **RATE_GATE,
        policy_options=dict(gate=1.0, deadband=1.0), **FAST), 2),
    "controller-failed-1": (PAPER, dict(
        tilt_duration=0.6, t_end=4.0, failed_thrusters=[1], controller_failed_thrusters=[1], **FAST), 2),
    "tilt-control-failed-2-max-thrust": (PAPER, dict(
        tilt_duration=1.5, t_end=6.0, tilt_control=True, failed_thrusters=[2],
        controller_failed_thrusters=[2], max_thrust=15.0, **FAST), 3),
    # The plant's servo needs 1.0 s, the controller counts 0.6 s: the tilt gate holds
    # the thrust until the servo is within 5 deg; one switch comes while it still moves.
    "slow-servo-tilt-gate": (PAPER, dict(tilt_duration=0.6, servo_tilt_duration=1.0, t_end=4.0, **FAST), 2),
    "slow-servo-tilt-control": (PAPER, dict(
        tilt_duration=0.6, servo_tilt_duration=1.0, t_end=4.0, tilt_control=True, **FAST), 2),
}

#: Rate-gate runs in which the policy held a switch the paper rule wanted on some ticks.
HELD = {"rate-gate-1.5", "rate-gate-1.5-gate-0.5-deadband-0.5", "rate-gate-near-default",
        "rate-gate-near-deadband-0.1", "tilt-control-rate-gate-1.5"}

ARRAYS = ("t", "eta", "nu", "alpha", "thrust", "dimless")
TOLERANCE = dict(rtol=1e-9, atol=1e-9)


def reference_options(options):
    """tturt.simulate keywords -> simulate_reference keywords."""
    renamed = {"max_thrust": "f_max", "switching_policy": "policy"}
    out = {}
    for key, value in options.items():
        if key == "failed_thrusters":
            out["failed"] = [i in value for i in range(4)]
        elif key == "controller_failed_thrusters":
            out["controller_failed"] = [i in value for i in range(4)]
        elif key == "policy_options":
            out.update(value)  # gate, deadband
        else:
            out[renamed.get(key, key)] = value
    return out


#: Cases only in the slow lane (the fast one stays under a minute): each has a sibling in the
#: fast lane (the rate gate with options, near the set point with a gate, tilt control, the
#: unharmful allocation's own tests below).
SLOW = {"tilt-control-unharmful-paper-1.5", "tilt-control-unharmful-rate-gate-1.5", "rate-gate-1.5",
        "rate-gate-near-deadband-0.1", "tilt-control-rate-gate-1.5"}


@pytest.fixture(scope="module", params=[pytest.param(case, marks=pytest.mark.slow) if case in SLOW else case
                                        for case in sorted(CASES)])
def runs(request):
    scenario, options, least_switches = CASES[request.param]
    ours = tturt.simulate(scenario["eta0"], scenario["eta_d"], **options)
    theirs = rm.simulate_reference(scenario["eta0"], scenario["eta_d"], **reference_options(options))
    return request.param, options, least_switches, ours, theirs


def paper_rule_wants(dimless):
    """(N,) configuration the paper's rule wants for each row of dimless (N, 6)."""
    h = dimless[:, [0, 1, 5]].max(axis=1)
    v = dimless[:, [2, 3, 4]].max(axis=1)
    return np.where(h >= v, rm.HORIZONTAL, rm.VERTICAL)


@pytest.mark.slow
def test_arrays_match_tick_by_tick(runs):
    _, options, _, ours, theirs = runs
    assert not ours.diverged
    assert len(ours.t) == round(options["t_end"] / options["control_period"]) == len(theirs["t"])
    for name in ARRAYS:
        got = getattr(ours, name)
        assert got.shape == theirs[name].shape, name
        assert np.all(np.isfinite(got)), name
        assert_allclose(got, theirs[name], **TOLERANCE, err_msg=name)


def test_switching_is_identical(runs):
    _, _, least_switches, ours, theirs = runs
    assert_array_equal(ours.configuration, theirs["configuration"])
    assert_array_equal(ours.tilting, theirs["tilting"])
    assert ours.switches == theirs["switches"]
    assert ours.switches >= least_switches  # the run did exercise the tilts


def test_the_option_took_effect(runs):
    case, options, _, ours, theirs = runs
    outside = ~ours.tilting
    held = outside & (paper_rule_wants(ours.dimless) != ours.configuration)
    if case in HELD:
        assert np.any(held)  # the gate (or the deadband) held a switch the paper rule wanted
    elif options.get("switching_policy", "paper") == "paper":
        assert not np.any(held)
    if options.get("tilt_control"):
        # Thrust while tilting, and at angles between the configurations.
        between = ours.tilting & (ours.alpha > 1e-6) & (ours.alpha < math.pi / 2 - 1e-6)
        assert np.any(between)
        assert np.all(np.any(ours.thrust[between] != 0.0, axis=1))
    else:
        assert_array_equal(ours.thrust[ours.tilting], 0.0)
    if "controller_failed_thrusters" in options:
        for index in options["controller_failed_thrusters"]:
            assert_array_equal(ours.thrust[:, index], 0.0)  # never commanded
    if "max_thrust" in options:
        peak = np.max(np.abs(ours.thrust), axis=1)
        assert np.all(peak <= options["max_thrust"] * (1 + 1e-12))
        assert np.any(ours.tilting & (peak >= options["max_thrust"] * (1 - 1e-12)))  # binds while tilting
    angle = np.array(rm.ALPHA_OF_CONFIG)[ours.configuration]
    off = outside & (np.abs(ours.alpha - angle) > 5 * DEG)
    # Outside a tilt the gate held the thrust at zero exactly where the servo was off.
    assert_array_equal(theirs["tilt_mismatch"], off)
    assert_array_equal(ours.thrust[off], 0.0)
    if "servo_tilt_duration" in options:
        assert np.count_nonzero(off) >= 10
        # One switch was commanded while the servo still moved (a reversal mid-way).
        starts = np.flatnonzero(np.diff(ours.configuration)) + 1
        assert np.any((ours.alpha[starts] > 1e-6) & (ours.alpha[starts] < math.pi / 2 - 1e-6))
    else:
        assert not np.any(off)


def test_rate_gate_options_change_the_run():
    """Same scenario, other options: a different switching history (they reach the core)."""
    histories = {}
    for name in ("rate-gate-near-default", "rate-gate-near-deadband-0.1", "rate-gate-near-deadband-0.1-gate-0.3"):
        scenario, options, _ = CASES[name]
        options = dict(options, t_end=3.0)
        histories[name] = rm.simulate_reference(scenario["eta0"], scenario["eta_d"],
                                                **reference_options(options))["configuration"]
    names = sorted(histories)
    for a, b in zip(names, names[1:]):
        assert np.any(histories[a] != histories[b]), (a, b)


def test_instant_tilt_controls_in_the_switch_tick():
    """Spec: with T_tilt = 0 (no tilt ticks) control happens in the tick of the switch,
    the instantaneous servo already pointing the new way (test_reference's 'instant-tilt'
    case, the whole closed loop).  Pinned here on the switch ticks alone."""
    ours = tturt.simulate(PAPER["eta0"], PAPER["eta_d"], tilt_duration=0.0, t_end=0.5, **FAST)
    starts = np.flatnonzero(np.diff(np.concatenate([[rm.HORIZONTAL], ours.configuration])))
    assert len(starts) >= 1 and not np.any(ours.tilting)
    assert_array_equal(ours.alpha[starts], np.array(rm.ALPHA_OF_CONFIG)[ours.configuration[starts]])
    assert np.all(np.any(ours.thrust[starts] != 0.0, axis=1))


# --- the allocator -----------------------------------------------------------

FAILED_SETS = [[], [1], [0, 2], [2, 3], [3]]


def flags(indices):
    return [i in indices for i in range(4)]


def numpy_pinv(alpha, failed, rcond):
    B = rm.thrust_matrix(alpha)
    B[:, failed] = 0.0
    return np.linalg.pinv(B, rcond=rcond)


@pytest.mark.parametrize("failed", FAILED_SETS)
@pytest.mark.parametrize("alpha", [0.0, math.pi / 2])
def test_pseudo_inverse_at_the_configurations_is_moore_penrose(failed, alpha):
    P = _core.Allocator(failed=flags(failed)).pseudo_inverse(alpha)
    assert_allclose(P, numpy_pinv(alpha, failed, 1e-10), rtol=0, atol=1e-13)
    assert_allclose(P, rm.allocation_pinv(alpha, flags(failed)), rtol=0, atol=1e-13)
    B = rm.working_thrust_matrix(alpha, flags(failed))
    assert_allclose(B @ P @ B, B, rtol=0, atol=1e-13)
    assert_allclose(P @ B @ P, P, rtol=0, atol=1e-13)


@pytest.mark.parametrize("failed", FAILED_SETS)
@pytest.mark.parametrize("alpha", [0.02, 0.1, 0.3, math.pi / 4, 1.2, 1.5, 1.56])
def test_pseudo_inverse_between_drops_weak_singular_values(failed, alpha):
    P = _core.Allocator(failed=flags(failed)).pseudo_inverse(alpha)
    assert_allclose(P, numpy_pinv(alpha, failed, _core.Allocator.weak_singular_value), rtol=0, atol=1e-13)
    assert_allclose(P, rm.allocation_pinv(alpha, flags(failed)), rtol=0, atol=1e-13)


def test_weak_singular_values_are_really_dropped():
    """B(alpha) has rank 4 between the configurations; near them its fourth singular
    value is tiny and must not be inverted (it would ask for huge thrusts)."""
    assert _core.Allocator.weak_singular_value == rm.PINV_WEAK == 0.2
    # Near horizontal the vertical direction goes first, near vertical two (at 1.5 rad the
    # singular values are 1, 0.38, 0.17, 0.05 of the largest); rank 4 in between.
    for alpha, rank in ((0.1, 3), (0.3, 3), (1.4, 2), (1.5, 2), (0.6, 4), (1.2, 4)):
        s = np.linalg.svd(rm.thrust_matrix(alpha), compute_uv=False)
        assert np.linalg.matrix_rank(rm.thrust_matrix(alpha), tol=1e-9) == 4
        assert (s[3] > rm.PINV_WEAK * s[0]) == (rank == 4)
        P = _core.Allocator().pseudo_inverse(alpha)
        assert np.linalg.matrix_rank(P, tol=1e-9) == rank
        assert np.max(np.abs(P)) < 5.0


@pytest.mark.parametrize("failed", FAILED_SETS[1:])
def test_failed_thrusters_get_no_thrust(failed):
    allocator = _core.Allocator(failed=flags(failed))
    assert list(allocator.failed) == flags(failed)
    rng = np.random.default_rng(len(failed))
    for alpha in (0.0, math.pi / 2, 0.4, 1.3):
        assert_array_equal(allocator.pseudo_inverse(alpha)[failed], 0.0)
        for _ in range(5):
            eta = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3)])
            tau = rng.uniform(-50, 50, 6)
            f = allocator.allocate(alpha, eta, tau)
            assert_array_equal(f[failed], 0.0)
            assert_allclose(f, rm.allocate_at(alpha, eta, tau, flags(failed)), rtol=0, atol=1e-11)


def test_allocator_without_failures_is_the_controllers():
    controller = _core.SwitchingController(_core.ControllerParams(), _core.VehicleParams())
    allocator = _core.Allocator()
    rng = np.random.default_rng(7)
    for configuration in (_core.Configuration.HORIZONTAL, _core.Configuration.VERTICAL):
        eta, tau = rng.uniform(-0.5, 0.5, 6), rng.uniform(-50, 50, 6)
        assert_array_equal(controller.allocate(configuration, eta, tau),
                           allocator.allocate(_core.configuration_angle(configuration), eta, tau))


@pytest.mark.parametrize("failed", [[True, True, True, False], [False, True, True, True], [True] * 4])
def test_fewer_than_two_working_thrusters_are_refused(failed):
    with pytest.raises(ValueError, match="failed_thrusters"):
        _core.Allocator(failed=failed)


def test_two_working_thrusters_are_enough():
    _core.Allocator(failed=[True, False, True, False])


# --- the unharmful allocation while the servo moves ----------------------------

#: Angles between the configurations: near them (0.1, 1.5 rad) a pattern is weak and left out.
BETWEEN = [0.1, 0.3, 0.6, math.pi / 4, 1.0, 1.3, 1.5]


def random_demands(seed, count=200):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3)]), rng.uniform(-60, 60, 6)


@pytest.mark.parametrize("alpha", BETWEEN)
def test_unharmful_allocation_pushes_no_dof_against_or_past_its_demand(alpha):
    allocator = _core.Allocator()
    B = rm.thrust_matrix(alpha)
    pushed_some = 0
    for eta, tau in random_demands(int(alpha * 100)):
        w = rm.jacobian(eta).T @ tau
        f = allocator.allocate_unharmful(alpha, eta, tau)
        made = B @ f
        slack = 1e-9 * (1 + np.abs(w))
        assert np.all(made * np.sign(w) >= -slack)          # never against the demand ...
        assert np.all(np.abs(made) <= np.abs(w) + slack)    # ... nor past it
        pushed_some += np.any(np.abs(made) > 1e-6)
        assert_allclose(f, rm.allocate_unharmful(alpha, eta, tau), rtol=0, atol=1e-11)
    assert pushed_some > 150  # it does act: agreeing demands are served


@pytest.mark.parametrize("alpha", [0.3, 0.6, math.pi / 4, 1.0, 1.3])
def test_unharmful_allocation_is_the_least_squares_one_where_that_harms_nothing(alpha):
    """A wrench B(alpha) can make exactly, with every pattern strong, is made exactly."""
    allocator = _core.Allocator()
    B = rm.thrust_matrix(alpha)
    norms = np.linalg.norm(B @ rm.THRUST_PATTERNS, axis=0)
    rng = np.random.default_rng(3)
    for _ in range(50):
        eta = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3)])
        f0 = rm.THRUST_PATTERNS @ (rng.uniform(-20, 20, 4) * (norms > rm.PINV_WEAK * norms.max()))
        tau = np.linalg.solve(rm.jacobian(eta).T, B @ f0)  # earth-frame tau_eta of wrench B f0
        assert_allclose(allocator.allocate_unharmful(alpha, eta, tau), allocator.allocate(alpha, eta, tau),
                        rtol=0, atol=1e-9)
        assert_allclose(B @ allocator.allocate_unharmful(alpha, eta, tau), B @ f0, rtol=0, atol=1e-9)


def test_unharmful_allocation_is_the_bounded_least_squares_optimum():
    """Checked by another solver: scipy's bounded least squares over the pattern amplitudes,
    each bounded so that every DOF it reaches stays between 0 and its demand (weak
    patterns, as the allocator drops them, left out)."""
    from scipy.optimize import lsq_linear

    allocator = _core.Allocator()
    for alpha in (0.3, math.pi / 4, 1.3):
        G = rm.thrust_matrix(alpha) @ rm.THRUST_PATTERNS
        norms = np.linalg.norm(G, axis=0)
        G[:, norms <= rm.PINV_WEAK * norms.max()] = 0.0
        for eta, tau in random_demands(11, 40):
            w = rm.jacobian(eta).T @ tau
            lo, hi = np.full(4, -np.inf), np.full(4, np.inf)
            for i, j in zip(*np.nonzero(np.abs(G) > 1e-9)):
                ends = sorted([min(w[i], 0.0) / G[i, j], max(w[i], 0.0) / G[i, j]])
                lo[j], hi[j] = max(lo[j], ends[0]), min(hi[j], ends[1])
            hi = np.maximum(hi, lo + 1e-15)  # lsq_linear wants lo < hi
            best = rm.THRUST_PATTERNS @ lsq_linear(G, w, bounds=(lo, hi), method="bvls", tol=1e-14).x
            assert_allclose(allocator.allocate_unharmful(alpha, eta, tau), best, rtol=0, atol=1e-7)


@pytest.mark.parametrize("failed", FAILED_SETS)
def test_unharmful_allocation_is_least_squares_in_the_configurations_and_after_a_failure(failed):
    allocator = _core.Allocator(failed=flags(failed))
    for alpha in (0.0, math.pi / 2) + ((0.4, 1.2) if failed else ()):
        for eta, tau in random_demands(5, 10):
            assert_array_equal(allocator.allocate_unharmful(alpha, eta, tau), allocator.allocate(alpha, eta, tau))
