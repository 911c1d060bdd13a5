"""Switching policies, the registry of their names and options, the composed
controller's output stage, and the new simulate() options (issue 6)."""
import math

import numpy as np
import pytest

import tturt
from tturt import _core
from tturt.model.names import SWITCHING_POLICIES

H, V = tturt.Configuration.HORIZONTAL, tturt.Configuration.VERTICAL
SIM = tturt.SCENARIOS["simulation"]
DEG = math.pi / 180


def controller(policy="paper", options=None, **overrides):
    params = tturt.ControllerParams()
    params.policy = tturt.model.names.make_policy(policy, options)
    for key, value in overrides.items():
        setattr(params, key, value)
    return tturt.SwitchingController(params, tturt.VehicleParams())


def step(c, state, tick, eta, nu=np.zeros(6), eta_d=np.zeros(6), alpha=None):
    alpha = _core.configuration_angle(state.configuration) if alpha is None else alpha
    return c.step(state, tick, np.asarray(eta, float), np.asarray(nu, float), np.asarray(eta_d, float), alpha)


# --- the registry ----------------------------------------------------------------

def test_registry_names_and_options():
    assert list(SWITCHING_POLICIES) == ["paper", "hysteresis", "dwell", "rate-gate", "predictive"]
    assert SWITCHING_POLICIES["paper"]["options"] == []
    options = {n: [o["name"] for o in e["options"]] for n, e in SWITCHING_POLICIES.items()}
    assert options["rate-gate"] == ["deadband", "gate", "danger"]
    assert {"horizon", "period", "stay", "gate", "spread_ticks"} <= set(options["predictive"])
    # Every option documents itself and its default is valid for its policy.
    for name, entry in SWITCHING_POLICIES.items():
        for o in entry["options"]:
            assert o["doc"] and math.isfinite(o["default"])
            tturt.model.names.make_policy(name, {o["name"]: o["default"]})


@pytest.mark.parametrize("policy, options, message", [
    ("paper", {"gate": 0.1}, "policy_options.gate: is not an option of policy 'paper'"),
    ("hysteresis", {"gate": 0.1}, "policy_options.gate: is not an option of policy 'hysteresis'"),
    ("rate-gate", {"gate": -0.1}, "policy_options.gate: must be > 0"),
    ("rate-gate", {"gate": math.nan}, "policy_options.gate: must be finite"),
    ("rate-gate", {"deadband": math.inf}, "policy_options.deadband: must be finite"),
    ("predictive", {"spread_ticks": 2.5}, "policy_options.spread_ticks: must be a whole number"),
    ("predictive", {"horizon": 0.0}, "policy_options.horizon: must be > 0"),
    ("predictive", {"period": 0.001}, "policy_options.period: must be >= rollout_step"),
    ("dwell", {"dwell_factor": "long"}, "policy_options['dwell_factor'] must be a number"),
    ("bang-bang", None, "unknown switching_policy 'bang-bang'"),
])
def test_bad_policies_and_options_name_the_problem(policy, options, message):
    with pytest.raises(ValueError, match=None) as info:
        tturt.simulate(SIM.eta0, SIM.eta_d, t_end=0.1, switching_policy=policy, policy_options=options)
    assert message in str(info.value)


def test_numbers_in_messages_are_in_shortest_form():
    with pytest.raises(ValueError, match=r"got -3$"):
        tturt.simulate(SIM.eta0, SIM.eta_d, t_end=0.1, switching_policy="rate-gate", policy_options={"gate": -3})


# --- the rules, on hand-made errors ------------------------------------------------

def test_deadband_keeps_the_configuration_while_the_other_half_is_small():
    for policy in ("hysteresis", "dwell", "rate-gate", "predictive"):
        c = controller(policy, {"deadband": 0.5})
        state = _core.ControllerState()
        out = step(c, state, 0, [0, 0, 0.04, 0, 0, 0])  # z error 0.4 references, nothing else
        assert not out.tilting and state.switches == 0, policy
        out = step(c, state, 1, [0, 0, 0.06, 0, 0, 0])  # 0.6 > deadband: the rules may leave
        # Every rule leaves at once, but dwell: it is still within its minimum stay.
        assert out.tilting == (policy != "dwell"), policy
    # The paper's rule has no deadband.
    c = controller("paper")
    assert step(c, _core.ControllerState(), 0, [0, 0, 0.001, 0, 0, 0]).tilting


def test_hysteresis_needs_the_margin():
    c = controller("hysteresis", {"margin": 0.5, "deadband": 0.0})
    eta = [0.1, 0, 0.14, 0, 0, 0]  # x: 1.0, z: 1.4 < 1.5 x 1.0
    state = _core.ControllerState()
    assert not step(c, state, 0, eta).tilting
    assert step(c, state, 1, [0.1, 0, 0.16, 0, 0, 0]).tilting  # z: 1.6 > 1.5


def test_dwell_waits_dwell_factor_tilts_after_arriving():
    c = controller("dwell", {"dwell_factor": 2.0, "deadband": 0.0}, tilt_duration=0.3, control_period=0.01)
    state = _core.ControllerState()
    eta = [0, 0, 0.3, 0, 0, 0]
    # At the start the vehicle "arrived" at tick 0: it must stay 0.6 s = 60 ticks.
    for tick in range(60):
        assert not step(c, state, tick, eta).tilting, tick
    assert step(c, state, 60, eta).tilting
    assert state.tilt_end_tick == 90


def test_rate_gate_holds_while_this_half_would_coast():
    c = controller("rate-gate", {"gate": 0.1, "deadband": 0.0}, tilt_duration=1.0)
    eta = [0.01, 0, 0.3, 0, 0, 0]  # z wants vertical
    # x moving at 0.02 m/s coasts 0.02 m = 0.2 references over a 1 s tilt: > gate.
    state = _core.ControllerState()
    assert not step(c, state, 0, eta, nu=[0.02, 0, 0, 0, 0, 0]).tilting
    # 0.005 m/s: 0.05 references: may leave.
    assert step(c, state, 1, eta, nu=[0.005, 0, 0, 0, 0, 0]).tilting
    # The rates of the other half do not matter.
    state = _core.ControllerState()
    assert step(c, state, 0, eta, nu=[0, 0, 0.5, 0, 0, 0]).tilting


def test_predictive_stays_when_switching_cannot_pay_and_leaves_when_it_must():
    c = controller("predictive", tilt_duration=1.5)
    # Both halves small: nothing to gain (and the deadband skips the rollouts).
    state = _core.ControllerState()
    assert not step(c, state, 0, [0.01, 0, 0.01, 0, 0, 0]).tilting
    assert state.evaluations == 0
    # Only z is off, by 3 references, while horizontal: switching is the only way.
    state = _core.ControllerState()
    assert step(c, state, 0, [0, 0, -0.3, 0, 0, 0]).tilting
    assert state.evaluations == 1
    # z off by 3 references and x by 2.5: the paper's rule (and the rate gate) would
    # leave, but the model says fixing x first costs less than coasting on it for a tilt.
    state = _core.ControllerState()
    assert step(controller("rate-gate", tilt_duration=1.5), _core.ControllerState(), 0, [0.25, 0, 0.3, 0, 0, 0]).tilting
    assert not step(c, state, 0, [0.25, 0, 0.3, 0, 0, 0]).tilting
    assert state.evaluations == 1
    # x off by 3 references and z by 1.2: the rate gate does not propose a switch, so
    # no rollout is run.
    state = _core.ControllerState()
    assert not step(c, state, 0, [0.3, 0, 0.12, 0, 0, 0]).tilting
    assert state.evaluations == 0


def test_predictive_evaluates_every_period_and_spread_decisions_arrive_later():
    inline = controller("predictive", {"period": 0.1}, tilt_duration=1.5)
    spread = controller("predictive", {"period": 0.1, "spread_ticks": 5}, tilt_duration=1.5)
    eta = [0.25, 0, 0.3, 0, 0, 0]  # the rate gate proposes, the rollouts say stay
    s1, s2 = _core.ControllerState(), _core.ControllerState()
    for tick in range(24):
        assert not step(inline, s1, tick, eta).tilting
        assert not step(spread, s2, tick, eta).tilting
        if tick < 4:
            assert s2.evaluating and s2.evaluations == 0
    assert s1.evaluations == 3  # ticks 0, 10, 20
    assert s2.evaluations == 2 and s2.evaluating  # done at 4 and 14; the third ends at tick 24
    # A decision to switch arrives spread_ticks - 1 ticks later than inline.
    s1, s2 = _core.ControllerState(), _core.ControllerState()
    eta = [0, 0, -0.3, 0, 0, 0]
    assert step(inline, s1, 0, eta).tilting
    assert [step(spread, s2, t, eta).tilting for t in range(5)] == [False] * 4 + [True]


def test_predictive_uses_the_controllers_model_not_the_plants():
    nominal = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=1.5, t_end=10.0, switching_policy="predictive")
    # The same plant error changes the run, but the controller's rollouts stay nominal:
    # a run with model error differs from nominal only through the plant.
    heavy = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=1.5, t_end=10.0, switching_policy="predictive",
                           model_error={"mass": [1.2] * 6, "damping": [0.8] * 6})
    assert not np.allclose(nominal.eta, heavy.eta)
    np.testing.assert_array_equal(nominal.eta[0], heavy.eta[0])


# --- output stage ------------------------------------------------------------------

def test_output_stage_limits_thrust_keeping_direction():
    c = controller(max_thrust=5.0)
    free = controller()
    eta = [1.0, -0.5, 0, 0, 0, 0.3]
    f_free = step(free, _core.ControllerState(), 0, eta).thrust
    f = step(c, _core.ControllerState(), 0, eta).thrust
    assert np.max(np.abs(f_free)) > 5.0
    assert np.max(np.abs(f)) == pytest.approx(5.0, abs=0.0)
    np.testing.assert_allclose(f / np.linalg.norm(f), f_free / np.linalg.norm(f_free), atol=1e-14)


def test_tilt_gate_holds_thrust_until_the_servo_arrives():
    c = controller(max_tilt_error=5 * DEG)
    eta = [0.3, 0, 0, 0, 0, 0]
    out = step(c, _core.ControllerState(), 0, eta, alpha=6 * DEG)
    assert out.tilt_mismatch and not np.any(out.thrust)
    out = step(c, _core.ControllerState(), 0, eta, alpha=4 * DEG)
    assert not out.tilt_mismatch and np.any(out.thrust)


def test_simulate_applies_the_tilt_gate_to_a_slow_servo():
    # The controller believes 0.6 s; the servo needs 1.0 s: thrust waits for it.
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, servo_tilt_duration=1.0, t_end=8.0)
    stuck = (~r.tilting) & (np.abs(r.alpha - np.where(r.configuration == 1, np.pi / 2, 0.0)) > 5 * DEG)
    assert stuck.sum() > 10
    assert not np.any(r.thrust[stuck])
    # Matched timing: the gate never holds thrust, the paper's semantics are kept.
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, t_end=8.0)
    stuck = (~r.tilting) & (np.abs(r.alpha - np.where(r.configuration == 1, np.pi / 2, 0.0)) > 1e-12)
    assert not stuck.any()


def test_tilt_control_thrusts_during_tilts_only_when_asked():
    off = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=1.5, t_end=6.0)
    on = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=1.5, t_end=6.0, tilt_control=True)
    assert off.tilting.any() and not np.any(off.thrust[off.tilting])
    assert on.tilting.any() and np.any(on.thrust[on.tilting])


# --- failed thrusters --------------------------------------------------------------

def test_allocator_never_commands_a_failed_thruster():
    for failed in ([0], [3], [0, 2], [1, 2]):
        r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=3.0,
                           failed_thrusters=failed, controller_failed_thrusters=failed)
        assert not np.any(r.thrust[:, failed]), failed
        assert np.any(r.thrust), failed


@pytest.mark.parametrize("failed", [[0, 1, 2], [0, 1, 2, 3]])
def test_failed_sets_that_leave_no_control_are_refused(failed):
    with pytest.raises(ValueError, match="failed_thrusters: leaves"):
        tturt.simulate(SIM.eta0, SIM.eta_d, t_end=0.1, controller_failed_thrusters=failed)


@pytest.mark.parametrize("value", [2, "0,2", [4], [-1], [True], [0.5]])
def test_bad_failed_thruster_arguments(value):
    for name in ("failed_thrusters", "controller_failed_thrusters"):
        with pytest.raises(ValueError, match=name):
            tturt.simulate(SIM.eta0, SIM.eta_d, t_end=0.1, **{name: value})


def test_one_failed_thruster_known_to_the_controller_still_converges():
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, failed_thrusters=[1],
                       controller_failed_thrusters=[1], switching_policy="rate-gate")
    assert r.converged


# --- model error and the other new arguments ----------------------------------------

@pytest.mark.parametrize("model_error, message", [
    ({"inertia": [1] * 6}, "model_error has unknown key 'inertia'"),
    ({"mass": [1] * 5}, "model_error['mass'] must have shape (6,)"),
    ({"mass": [1, 1, 1, 1, 1, 0]}, "model_error['mass'] factors must be > 0"),
    ({"damping": [1, 1, 1, 1, 1, math.nan]}, "model_error['damping'] must be finite"),
    ([1.2] * 6, "model_error must be a dict"),
])
def test_bad_model_error(model_error, message):
    with pytest.raises(ValueError) as info:
        tturt.simulate(SIM.eta0, SIM.eta_d, t_end=0.1, model_error=model_error)
    assert message in str(info.value)


def test_model_error_scales_the_plant_only():
    base = tturt.simulate(SIM.eta0, SIM.eta_d, t_end=2.0)
    heavy = tturt.simulate(SIM.eta0, SIM.eta_d, t_end=2.0, model_error={"mass": [2.0] * 6})
    # Same first command (same controller), slower response (heavier plant).
    np.testing.assert_array_equal(base.thrust[0], heavy.thrust[0])
    moved = np.abs(base.eta[100] - base.eta[0]).sum()
    assert np.abs(heavy.eta[100] - heavy.eta[0]).sum() < 0.8 * moved


def test_default_policy_keeps_the_papers_semantics():
    a = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.9, t_end=10.0)
    b = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.9, t_end=10.0, switching_policy="paper",
                       max_tilt_error=0.5)
    np.testing.assert_array_equal(a.eta, b.eta)
    assert a.options["switching_policy"] == "paper"
