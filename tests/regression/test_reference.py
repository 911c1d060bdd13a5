"""Closed loop: tturt.simulate (C++) against reference_model.simulate_reference (NumPy),
tick by tick, for option sets covering every switching function, both laws, the
thruster options, disturbances and the timing corner cases."""
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import reference_model as rm
import tturt

DEG = math.pi / 180
PAPER = dict(eta0=[0.3, -0.3, 0.0, 30 * DEG, -30 * DEG, 30 * DEG], eta_d=[0.0, 0.0, 0.3, 0.0, 0.0, 0.0])
NEAR = dict(eta0=[0.02, -0.01, 0.28, 2 * DEG, -1 * DEG, 1 * DEG], eta_d=[0.0, 0.0, 0.3, 0.0, 0.0, 0.0])
EXPERIMENT = dict(eta0=[0.0] * 6, eta_d=[0.3, 0.0, 0.7, 0.0, -30 * DEG, 0.0])

CASES = {
    "pdsmc-0.3-sigmoid": (PAPER, dict(controller="pdsmc", tilt_duration=0.3, t_end=4.0)),
    "pd-0.9-cg": (EXPERIMENT, dict(controller="pd", tilt_duration=0.9, t_end=4.0, cg_offset=[0.0, 0.0, 0.01])),
    "pdsmc-0.6-sign": (PAPER, dict(controller="pdsmc", tilt_duration=0.6, switching_function="sign", t_end=3.0)),
    "pdsmc-thrusters-disturbances": (PAPER, dict(
        controller="pdsmc", tilt_duration=0.6, switching_function="saturation", t_end=3.0,
        max_thrust=20.0, thrust_time_constant=0.05, failed_thrusters=[2],
        current=[0.1, -0.05, 0.02], body_wrench=[1.0, -2.0, 3.0, 0.1, -0.2, 0.3])),
    # A thruster deadband (a vehicle file's thrusters.deadband): commands of a few N vanish.
    "pdsmc-thrusters-deadband": (PAPER, dict(
        controller="pdsmc", tilt_duration=0.6, t_end=3.0, max_thrust=30.0, thrust_time_constant=0.15,
        thrust_deadband=2.0)),
    "instant-tilt": (PAPER, dict(controller="pdsmc", tilt_duration=0.0, t_end=3.0)),
    "tilt-0.305": (PAPER, dict(controller="pdsmc", tilt_duration=0.305, t_end=3.0)),
    "period-0.02-step-0.002": (PAPER, dict(controller="pdsmc", tilt_duration=0.6, t_end=4.0,
                                           control_period=0.02, step=0.002)),
    # Real water's law terms: the observer (with g of the model's CG), the integral
    # (frozen in tilts, clamped low enough to bite), restoring feed-forward; with tilt control.
    "law-terms-observer-integral": (PAPER, dict(
        controller="pdsmc", tilt_duration=0.6, t_end=4.0, max_thrust=30.0, thrust_time_constant=0.15,
        cg_offset=[0.001, -0.001, 0.01], current=[0.2, -0.1, 0.0], body_wrench=[2.0, -1.0, 0.5, 0.1, -0.1, 0.3],
        law_terms={"observer_bandwidth": 2.0, "integral_rate": 0.5, "integral_force_limit": 3.0,
                   "integral_moment_limit": 0.5})),
    "law-terms-restoring-tilt-control": (PAPER, dict(
        controller="pdsmc", tilt_duration=0.9, t_end=4.0, tilt_control=True, cg_offset=[0.0, 0.0, 0.02],
        law_terms={"restoring": True, "integral_rate": 0.3})),
    # Continuous tilt, with tilt control and without (thrust off during each step).
    "continuous-tilt": (PAPER, dict(
        controller="pdsmc", tilt_duration=1.5, t_end=4.0, tilt_control=True, continuous_tilt=True,
        max_thrust=40.0, cg_offset=[0.0, 0.0, 0.01], law_terms={"observer_bandwidth": 1.0})),
    # its integral: on all six DOFs while the servo rests (clamped low enough to bite)
    "continuous-tilt-integral": (PAPER, dict(
        controller="pdsmc", tilt_duration=0.6, t_end=4.0, tilt_control=True, continuous_tilt=True,
        max_thrust=40.0, cg_offset=[0.001, 0.0, 0.01], current=[0.15, 0.05, 0.0],
        law_terms={"observer_bandwidth": 1.0, "integral_rate": 0.5, "integral_force_limit": 2.0,
                   "integral_moment_limit": 0.3})),
    # near the set point in a current: the servo sweeps, and the integral runs while it moves
    "continuous-tilt-integral-near": (NEAR, dict(
        controller="pdsmc", tilt_duration=0.6, t_end=4.0, tilt_control=True, continuous_tilt=True,
        cg_offset=[0.001, 0.0, 0.01], current=[0.25, 0.1, 0.0],
        law_terms={"observer_bandwidth": 1.0, "integral_rate": 0.5})),
    "continuous-tilt-thrust-off": (PAPER, dict(
        controller="pdsmc", tilt_duration=0.6, t_end=4.0, continuous_tilt=True, max_thrust=60.0)),
}

#: tturt.simulate keyword -> simulate_reference keyword.
RENAMED = {"cg_offset": "r_g", "max_thrust": "f_max", "thrust_time_constant": "tau_thr",
           "current": "v_c", "body_wrench": "tau_dist"}
ARRAYS = ("t", "eta", "nu", "alpha", "thrust", "dimless")


def reference_options(options):
    out = {RENAMED.get(k, k): v for k, v in options.items() if k not in ("failed_thrusters", "law_terms")}
    terms = options.get("law_terms", {})
    if terms:
        out.update(integral_rate=terms.get("integral_rate", 0.0), restoring_ff=terms.get("restoring", False),
                   observer_bandwidth=terms.get("observer_bandwidth", 0.0), model_r_g=options.get("cg_offset"),
                   integral_limits=(terms.get("integral_force_limit", 20.0), terms.get("integral_moment_limit", 5.0)))
    if "failed_thrusters" in options:
        out["failed"] = [i in options["failed_thrusters"] for i in range(4)]
    return out


#: Cases only in the slow lane (the fast one stays under a minute): each has a sibling in the
#: fast lane (the paper's law, thrusters and disturbances, the law terms, continuous tilt).
SLOW = {"pd-0.9-cg", "pdsmc-0.6-sign", "pdsmc-thrusters-deadband", "tilt-0.305", "period-0.02-step-0.002",
        "continuous-tilt-integral", "continuous-tilt-integral-near"}


@pytest.fixture(scope="module", params=[pytest.param(case, marks=pytest.mark.slow) if case in SLOW else case
                                        for case in sorted(CASES)])
def runs(request):
    scenario, options = CASES[request.param]
    ours = tturt.simulate(scenario["eta0"], scenario["eta_d"], **options)
    theirs = rm.simulate_reference(scenario["eta0"], scenario["eta_d"], **reference_options(options))
    return request.param, options, ours, theirs


@pytest.mark.slow
def test_same_ticks_and_no_divergence(runs):
    _, options, ours, theirs = runs
    n = round(options["t_end"] / options.get("control_period", 0.01))
    assert len(ours.t) == n == len(theirs["t"])
    assert not ours.diverged
    steps_per_tick = round(options.get("control_period", 0.01) / options.get("step", 0.001))
    assert ours.rk4_steps == n * steps_per_tick


@pytest.mark.parametrize("name", ARRAYS)
def test_recorded_arrays_match(runs, name):
    _, _, ours, theirs = runs
    got, expected = getattr(ours, name), theirs[name]
    assert got.shape == expected.shape
    assert np.all(np.isfinite(got))
    assert_allclose(got, expected, rtol=0, atol=1e-11, err_msg=name)


def test_configuration_and_tilting_identical(runs):
    case, options, ours, theirs = runs
    assert_array_equal(ours.configuration, theirs["configuration"])
    assert_array_equal(ours.tilting, theirs["tilting"])
    if options.get("continuous_tilt"):  # moves are 15 deg steps, counted as switches by both
        assert ours.switches == theirs["switches"] >= 3
        return
    changes = np.count_nonzero(np.diff(np.concatenate([[rm.HORIZONTAL], theirs["configuration"]])))
    assert ours.switches == changes
    assert changes >= 1  # the run exercised at least one tilt
    tilt_ticks = math.ceil(options["tilt_duration"] / options.get("control_period", 0.01) - 1e-9)
    assert np.count_nonzero(ours.tilting) <= changes * tilt_ticks
    if tilt_ticks > 0:
        assert np.any(ours.tilting)
        if not options.get("tilt_control"):
            assert_array_equal(ours.thrust[ours.tilting], 0.0)  # thrust off while tilting

        else:
            assert np.abs(ours.thrust[ours.tilting]).max() > 1.0  # control while tilting
    else:
        assert not np.any(ours.tilting)


def test_thruster_options_took_effect(runs):
    case, options, ours, _ = runs
    if "max_thrust" in options:
        peak = np.max(np.abs(ours.thrust), axis=1)
        assert np.all(peak <= options["max_thrust"] * (1 + 1e-12))
        assert np.any(peak >= options["max_thrust"] * (1 - 1e-12))  # the limit did bind
    else:
        assert np.max(np.abs(ours.thrust)) > 1.0
    if options.get("thrust_deadband"):  # commands inside the deadband were given (and vanished)
        inside = (np.abs(ours.thrust) > 0) & (np.abs(ours.thrust) < options["thrust_deadband"])
        assert inside.sum() > 50
        without = tturt.simulate(CASES[case][0]["eta0"], CASES[case][0]["eta_d"],
                                 **{k: v for k, v in options.items() if k != "thrust_deadband"})
        assert np.max(np.abs(without.eta - ours.eta)) > 1e-4
