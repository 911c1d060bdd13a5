"""The switching controller on hand-made inputs: switching functions, the switching
logic (including the tie), the tick counting of a tilt, and the control law."""
import math

import numpy as np
import pytest

import tturt
from tturt import _core

H, V = tturt.Configuration.HORIZONTAL, tturt.Configuration.VERTICAL
SF = tturt.SwitchingFunction
DEG = math.pi / 180


def make_controller(**overrides):
    params = tturt.ControllerParams()
    for key, value in overrides.items():
        setattr(params, key, value)
    return tturt.SwitchingController(params, tturt.VehicleParams())


def at_rest(state):
    """The measured tilt angle of a servo at rest where the controller left it: the
    angle of the configuration in force (or, during a tilt, of its target: the tilt
    gate does not apply while tilting, so any angle would do there)."""
    return _core.configuration_angle(state.configuration)


def dimless_vector(x=0.0, y=0.0, z=0.0, roll=0.0, pitch=0.0, yaw=0.0):
    return np.array([x, y, z, roll, pitch, yaw])


# --- switching functions and thrust saturation -----------------------------

@pytest.mark.parametrize("a", [0.5, 1.87, 15.49])
def test_sigmoid_is_odd_bounded_and_has_slope_a_over_2(a):
    s = np.linspace(-20, 20, 401)
    values = np.array([_core.switching_function_value(SF.SIGMOID, x, a) for x in s])
    np.testing.assert_allclose(values, -values[::-1], atol=1e-15)
    assert np.all(np.abs(values) < 1.0 + 1e-15)
    assert np.all(np.diff(values) >= 0)
    np.testing.assert_allclose(values, 2 / (1 + np.exp(-a * s)) - 1, rtol=1e-14, atol=1e-15)
    slope = (_core.switching_function_value(SF.SIGMOID, 1e-6, a) - _core.switching_function_value(SF.SIGMOID, -1e-6, a)) / 2e-6
    assert slope == pytest.approx(a / 2, rel=1e-6)


def test_sign_and_saturation():
    assert _core.switching_function_value(SF.SIGN, 0.0, 3.0) == 0.0
    assert _core.switching_function_value(SF.SIGN, 1e-300, 3.0) == 1.0
    assert _core.switching_function_value(SF.SIGN, -2.0, 3.0) == -1.0
    assert _core.switching_function_value(SF.SATURATION, 0.1, 2.0) == pytest.approx(0.2)
    assert _core.switching_function_value(SF.SATURATION, 0.6, 2.0) == 1.0
    assert _core.switching_function_value(SF.SATURATION, -0.6, 2.0) == -1.0


def test_saturation_keeps_the_thrust_direction():
    rng = np.random.default_rng(1)
    for _ in range(100):
        f = rng.normal(scale=50, size=4)
        limited = _core.saturate_thrust(f, 20.0)
        assert np.max(np.abs(limited)) <= 20.0 + 1e-12
        if np.max(np.abs(f)) > 20.0:
            assert np.max(np.abs(limited)) == pytest.approx(20.0)
            np.testing.assert_allclose(limited / np.linalg.norm(limited), f / np.linalg.norm(f), atol=1e-15)
        else:
            np.testing.assert_array_equal(limited, f)
    np.testing.assert_array_equal(_core.saturate_thrust(np.full(4, 7.0), math.inf), np.full(4, 7.0))


def test_wrap_angle_range():
    for angle in np.linspace(-10 * math.pi, 10 * math.pi, 1001):
        w = _core.wrap_angle(angle)
        assert -math.pi < w <= math.pi
        assert math.isclose(math.cos(w), math.cos(angle), abs_tol=1e-12)
    assert _core.wrap_angle(math.pi) == math.pi
    assert _core.wrap_angle(-math.pi) == math.pi


def test_error_wraps_angles_but_not_positions():
    eta = np.array([5.0, 0, 0, 170 * DEG, 0, -170 * DEG])
    eta_d = np.array([-5.0, 0, 0, -170 * DEG, 0, 170 * DEG])
    e = tturt.SwitchingController.error(eta, eta_d)
    np.testing.assert_allclose(e, [-10.0, 0, 0, 20 * DEG, 0, -20 * DEG], atol=1e-12)


# --- switching logic -------------------------------------------------------

@pytest.mark.parametrize("d, wanted", [
    (dimless_vector(x=2.0, z=1.0), H),
    (dimless_vector(y=0.5, roll=0.6), V),
    (dimless_vector(yaw=3.0, pitch=2.9), H),
    (dimless_vector(x=1.0, z=1.0), H),            # tie goes horizontal (h >= v)
    (dimless_vector(3, 3, 3, 3, 3, 3), H),         # the paper's start: all equal
    (dimless_vector(), H),                         # at the set point
    (dimless_vector(x=0.1, y=0.2, yaw=0.3, z=0.31), V),
])
def test_wanted_configuration(d, wanted):
    assert tturt.SwitchingController.wanted_configuration(d) == wanted


def test_dimensionless_references():
    controller = make_controller()
    e = np.array([0.1, -0.2, 0.05, 10 * DEG, -5 * DEG, 20 * DEG])
    np.testing.assert_allclose(controller.dimensionless(e), [1, 2, 0.5, 1, 0.5, 2], rtol=1e-12)


def pose_with_vertical_error():
    """A pose whose largest error is in z (vertical): set point 0.3 m below."""
    return np.zeros(6), np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("tilt_duration, control_period, ticks", [
    (0.6, 0.01, 60), (0.3, 0.01, 30), (0.305, 0.01, 31), (0.9, 0.02, 45),
    (0.7, 0.1, 7),  # 0.7 / 0.1 = 6.999999999999999 in floats: the tolerance makes it 7
    (0.0, 0.01, 0),
])
def test_tilt_ticks(tilt_duration, control_period, ticks):
    controller = make_controller(tilt_duration=tilt_duration, control_period=control_period)
    assert controller.tilt_ticks == ticks


def test_tick_counting_of_a_tilt():
    controller = make_controller(tilt_duration=0.3)
    state = tturt.ControllerState()
    eta, eta_d = pose_with_vertical_error()
    nu = np.zeros(6)
    start = 17
    out = controller.step(state, start, eta, nu, eta_d, at_rest(state))
    # Tilt decided at this tick: thrust zero from this tick on, target configuration reported.
    assert out.tilting and out.configuration == V and state.switches == 1
    assert out.alpha_command == pytest.approx(math.pi / 2)
    np.testing.assert_array_equal(out.thrust, np.zeros(4))
    assert state.tilt_end_tick == start + 30
    for tick in range(start + 1, start + 30):
        out = controller.step(state, tick, eta, nu, eta_d, at_rest(state))
        assert out.tilting, tick
        np.testing.assert_array_equal(out.thrust, np.zeros(4))
    out = controller.step(state, start + 30, eta, nu, eta_d, at_rest(state))  # servo arrived
    assert not out.tilting and out.configuration == V
    assert np.any(out.thrust != 0.0)
    assert state.switches == 1


def test_switching_logic_runs_again_when_a_tilt_ends():
    controller = make_controller(tilt_duration=0.1)
    state = tturt.ControllerState()
    eta, eta_d = pose_with_vertical_error()
    controller.step(state, 0, eta, np.zeros(6), eta_d, at_rest(state))
    assert state.configuration == V and state.tilting
    # The error moved to x while tilting: at the tilt's end a new tilt starts at once.
    eta_x = np.array([0.5, 0.0, 0.3, 0.0, 0.0, 0.0])
    for tick in range(1, 10):
        assert controller.step(state, tick, eta_x, np.zeros(6), eta_d, at_rest(state)).tilting
    out = controller.step(state, 10, eta_x, np.zeros(6), eta_d, at_rest(state))
    assert out.tilting and out.configuration == H and state.switches == 2
    assert state.tilt_end_tick == 20


def test_instant_tilt_controls_in_the_same_tick():
    controller = make_controller(tilt_duration=0.0)
    state = tturt.ControllerState()
    eta, eta_d = pose_with_vertical_error()
    # An instant servo: already at the angle this tick commands (vertical).
    out = controller.step(state, 0, eta, np.zeros(6), eta_d, _core.configuration_angle(V))
    assert not out.tilting and out.configuration == V and state.switches == 1
    assert np.any(out.thrust != 0.0)


def test_no_switch_without_a_larger_other_error():
    controller = make_controller()
    state = tturt.ControllerState()
    eta_d = np.array([0.2, 0.0, 0.1, 0.0, 0.0, 0.0])
    for tick in range(50):
        out = controller.step(state, tick, np.zeros(6), np.zeros(6), eta_d, at_rest(state))
        assert out.configuration == H and not out.tilting
    assert state.switches == 0


# --- control law -----------------------------------------------------------

def test_control_force_acts_on_the_active_dofs_only():
    gains = tturt.Gains.table1()
    rng = np.random.default_rng(2)
    e, e_dot = rng.normal(size=6), rng.normal(size=6)
    for law in (tturt.ControlLaw.PD, tturt.ControlLaw.PDSMC):
        controller = make_controller(law=law)
        for config, active in ((H, [0, 1, 5]), (V, [2, 3, 4])):
            tau = controller.control_force(config, e, e_dot)
            inactive = [i for i in range(6) if i not in active]
            np.testing.assert_array_equal(tau[inactive], 0.0)
            expected = gains.kp * e + gains.kd * e_dot
            if law == tturt.ControlLaw.PDSMC:
                s = e_dot + gains.lambda_ * e
                expected = expected + gains.p * (2 / (1 + np.exp(-gains.a * s)) - 1)
            np.testing.assert_allclose(tau[active], expected[active], rtol=1e-13)


def test_table1_gains_in_eta_order():
    g = tturt.Gains.table1()
    # Table 1 columns x, y, yaw | z, roll, pitch mapped to eta order x, y, z, roll, pitch, yaw.
    np.testing.assert_array_equal(g.kp, [44.46, 150.35, 40.39, 5.16, 43.43, 11.40])
    np.testing.assert_array_equal(g.kd, [439.86, 996.01, 103.06, 3.14, 41.11, 60.85])
    np.testing.assert_array_equal(g.p, [41.63, 40.94, 58.45, 2.78, 3.62, 7.91])
    np.testing.assert_array_equal(g.lambda_, [0.95, 0.95, 0.44, 0.47, 0.30, 0.94])
    np.testing.assert_array_equal(g.a, [15.49, 13.28, 1.87, 5.49, 3.04, 1.95])


def test_step_allocates_the_law_through_b_plus_j_transpose():
    controller = make_controller()
    state = tturt.ControllerState()
    eta = np.array([0.05, -0.02, 0.01, 3 * DEG, -2 * DEG, 4 * DEG])
    nu = np.array([0.01, 0.02, -0.01, 0.01, 0.0, -0.02])
    eta_d = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    out = controller.step(state, 0, eta, nu, eta_d, at_rest(state))
    assert out.configuration == H and not out.tilting
    e = tturt.SwitchingController.error(eta, eta_d)
    e_dot = -tturt.jacobian(eta) @ nu
    tau_eta = controller.control_force(H, e, e_dot)
    np.testing.assert_allclose(out.tau_eta, tau_eta, rtol=1e-14)
    expected = np.linalg.pinv(tturt.thrust_matrix(0.0)) @ tturt.jacobian(eta).T @ tau_eta
    np.testing.assert_allclose(out.thrust, expected, rtol=1e-10, atol=1e-12)


# --- output stage: thrust limit and tilt gate --------------------------------

def test_output_stage_scales_to_max_thrust_keeping_direction():
    eta = np.array([0.05, -0.02, 0.01, 3 * DEG, -2 * DEG, 4 * DEG])
    eta_d = np.array([2.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    free = make_controller().step(tturt.ControllerState(), 0, eta, np.zeros(6), eta_d, 0.0)
    assert np.max(np.abs(free.thrust)) > 5.0
    limited = make_controller(max_thrust=5.0).step(tturt.ControllerState(), 0, eta, np.zeros(6), eta_d, 0.0)
    assert np.max(np.abs(limited.thrust)) == pytest.approx(5.0, rel=1e-15)
    np.testing.assert_allclose(limited.thrust, free.thrust * 5.0 / np.max(np.abs(free.thrust)), rtol=1e-15)
    np.testing.assert_array_equal(limited.tau_eta, free.tau_eta)  # the law is unchanged


@pytest.mark.parametrize("offset, gated", [
    (0.0, False), (4.9 * DEG, False), (-4.9 * DEG, False), (5.1 * DEG, True), (-5.1 * DEG, True),
    (90 * DEG, True), (math.nan, True),
])
def test_tilt_gate_outside_a_tilt(offset, gated):
    controller = make_controller()
    state = tturt.ControllerState()
    eta_d = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])  # horizontal wanted: no tilt
    out = controller.step(state, 0, np.zeros(6), np.zeros(6), eta_d, 0.0 + offset)
    assert out.configuration == H and not out.tilting
    assert out.tilt_mismatch == gated
    assert np.any(out.thrust != 0.0) != gated
    assert np.any(out.tau_eta != 0.0)  # the law ran; only the output stage held the thrust


def test_tilt_gate_threshold_is_max_tilt_error():
    controller = make_controller(max_tilt_error=20 * DEG)
    eta_d = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    out = controller.step(tturt.ControllerState(), 0, np.zeros(6), np.zeros(6), eta_d, 19 * DEG)
    assert not out.tilt_mismatch and np.any(out.thrust != 0.0)
    out = controller.step(tturt.ControllerState(), 0, np.zeros(6), np.zeros(6), eta_d, 21 * DEG)
    assert out.tilt_mismatch and np.all(out.thrust == 0.0)


def test_tilt_gate_is_not_applied_during_a_tilt():
    controller = make_controller(tilt_duration=0.3)
    state = tturt.ControllerState()
    eta, eta_d = pose_with_vertical_error()
    for tick, alpha in enumerate([0.0, 0.4, 1.0, 1.5]):  # the servo on its way up
        out = controller.step(state, tick, eta, np.zeros(6), eta_d, alpha)
        assert out.tilting and not out.tilt_mismatch
        np.testing.assert_array_equal(out.thrust, np.zeros(4))  # thrust off: no tilt_control
