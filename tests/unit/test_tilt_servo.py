"""Tilt servo (tilt_servo.hpp): trapezoidal velocity profile whose full 90 deg move
takes exactly T_tilt, checked analytically and against reference_model.tilt_angle."""
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import reference_model as rm
from tturt import _core

HALF_PI = np.pi / 2
DURATIONS = [0.01, 0.3, 0.305, 0.6, 0.9, 1.5]
FRACTIONS = [0.25, 0.1, 0.5]
MOVES = {"up": (0.0, HALF_PI), "down": (HALF_PI, 0.0)}


def make_servo(tilt_duration, accel_fraction=0.25):
    params = _core.TiltServoParams()
    params.tilt_duration = tilt_duration
    params.accel_fraction = accel_fraction
    return _core.TiltServo(params)


def start_move(servo, alpha_start, alpha_end, t_start):
    """A servo state resting at alpha_start, commanded to alpha_end at t_start."""
    state = _core.TiltServoState()
    state.alpha_start = state.alpha_end = alpha_start
    state.t_start = t_start - 10.0  # long settled
    servo.command(state, alpha_end, t_start)
    assert state.alpha_start == alpha_start and state.alpha_end == alpha_end and state.t_start == t_start
    return state


def sample(servo, state, t):
    return (np.array([servo.angle(state, x) for x in t]), np.array([servo.rate(state, x) for x in t]))


def trapezoid(y, x):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def test_default_params_are_the_model_md_ones():
    params = _core.TiltServoParams()
    assert params.tilt_duration == 0.6
    assert params.accel_fraction == 0.25


@pytest.mark.parametrize("direction", sorted(MOVES))
@pytest.mark.parametrize("T", DURATIONS)
def test_full_move_takes_exactly_tilt_duration(T, direction):
    a0, a1 = MOVES[direction]
    servo = make_servo(T)
    state = start_move(servo, a0, a1, 0.0)
    assert servo.move_duration(HALF_PI) == T
    assert servo.moving(state, 0.0)
    assert servo.moving(state, np.nextafter(T, 0.0))
    assert not servo.moving(state, T)
    assert not servo.moving(state, T + 1e-9)
    assert servo.angle(state, 0.0) == a0
    assert servo.angle(state, T) == a1
    assert servo.angle(state, T + 1.0) == a1
    assert servo.rate(state, 0.0) == 0.0
    assert servo.rate(state, T) == 0.0
    assert servo.rate(state, 0.999 * T) != 0.0  # still on its way


@pytest.mark.parametrize("T", DURATIONS)
def test_move_with_nonzero_start_time_ends_on_time(T):
    t0 = 1.25
    servo = make_servo(T)
    state = start_move(servo, 0.0, HALF_PI, t0)
    assert servo.moving(state, t0 + T - 1e-9)
    assert not servo.moving(state, t0 + T + 1e-12)
    assert servo.angle(state, t0 + T + 1e-12) == HALF_PI
    assert servo.angle(state, t0) == 0.0


@pytest.mark.parametrize("direction", sorted(MOVES))
@pytest.mark.parametrize("f", FRACTIONS)
@pytest.mark.parametrize("T", DURATIONS)
def test_profile_shape(T, f, direction):
    a0, a1 = MOVES[direction]
    sign = np.sign(a1 - a0)
    t0 = 0.5
    servo = make_servo(T, f)
    state = start_move(servo, a0, a1, t0)
    peak = HALF_PI / ((1.0 - f) * T)

    # Peak rate, as documented and as reached.
    assert_allclose(servo.peak_rate(), peak, rtol=1e-15)
    assert_allclose(servo.rate(state, t0 + 0.5 * T), sign * peak, rtol=1e-12)

    # Starts and ends at rest.
    for t in (t0 - 0.1, t0, t0 + T + 0.1):
        assert servo.rate(state, t) == 0.0
    assert abs(servo.rate(state, t0 + T)) < 1e-12 * peak  # t0 + T is rounded
    assert abs(servo.rate(state, t0 + 1e-9 * T)) < 1e-6 * peak
    assert abs(servo.rate(state, t0 + T - 1e-9 * T)) < 1e-6 * peak

    # Dense sampling: continuous, monotone, rate integrates to the angle.
    t = t0 + np.linspace(-0.05 * T, 1.05 * T, 22001)
    angle, rate = sample(servo, state, t)
    dt = t[1] - t[0]
    steps = sign * np.diff(angle)
    assert np.all(steps >= 0.0), "angle not monotone"
    assert np.max(steps) <= peak * dt * (1 + 1e-6), "angle jumps"
    assert np.all(sign * rate >= 0.0)
    assert np.max(np.abs(rate)) <= peak * (1 + 1e-12)
    assert_allclose(trapezoid(rate, t), a1 - a0, rtol=1e-6)
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    assert_allclose(a0 + cumulative, angle, rtol=0, atol=1e-6)

    # Accel and decel phases each last f T: the rate is at its peak exactly on [f T, (1 - f) T].
    at_peak = np.abs(rate) >= peak * (1 - 1e-12)
    first, last = t[at_peak][0] - t0, t[at_peak][-1] - t0
    assert abs(first - f * T) <= dt * (1 + 1e-9)
    assert abs(last - (1 - f) * T) <= dt * (1 + 1e-9)
    # ... and the rate is linear in each ramp (constant acceleration peak / (f T)).
    accel = peak / (f * T)
    for x in (0.25, 0.5, 0.75):
        assert_allclose(servo.rate(state, t0 + x * f * T), sign * accel * x * f * T, rtol=1e-9)
        assert_allclose(servo.rate(state, t0 + T - x * f * T), sign * accel * x * f * T, rtol=1e-9)
    # Angle at the end of the acceleration phase: half the peak rate over f T.
    assert_allclose(servo.angle(state, t0 + f * T) - a0, sign * 0.5 * peak * f * T, rtol=1e-9)


@pytest.mark.parametrize("T", DURATIONS)
def test_half_move_takes_half_the_time(T):
    servo = make_servo(T)
    state = start_move(servo, 0.0, np.pi / 4, 0.0)
    assert_allclose(servo.move_duration(np.pi / 4), T / 2, rtol=1e-15)
    half = servo.move_duration(np.pi / 4)
    assert servo.moving(state, np.nextafter(half, 0.0))
    assert not servo.moving(state, half)
    assert servo.angle(state, half) == np.pi / 4
    assert servo.angle(state, 0.0) == 0.0
    t = np.linspace(0.0, half, 5001)
    angle, rate = sample(servo, state, t)
    assert np.all(np.diff(angle) >= 0.0)
    assert_allclose(np.max(rate), servo.peak_rate(), rtol=1e-12)  # same peak rate as a full move
    assert_allclose(trapezoid(rate, t), np.pi / 4, rtol=1e-6)
    assert rate[0] == 0.0 and rate[-1] == 0.0


def test_zero_tilt_duration_is_instant():
    servo = make_servo(0.0)
    state = start_move(servo, 0.0, HALF_PI, 2.0)
    assert servo.move_duration(HALF_PI) == 0.0
    assert not servo.moving(state, 2.0)
    assert servo.angle(state, 2.0) == HALF_PI
    assert servo.angle(state, 3.0) == HALF_PI
    assert servo.rate(state, 2.0) == 0.0
    assert math.isinf(servo.peak_rate())


def test_command_to_the_present_target_is_a_no_op():
    servo = make_servo(0.6)
    state = start_move(servo, 0.0, HALF_PI, 1.0)
    servo.command(state, HALF_PI, 1.3)
    assert (state.alpha_start, state.alpha_end, state.t_start) == (0.0, HALF_PI, 1.0)


@pytest.mark.parametrize("value", [0.0, 0.6, -0.1, math.nan, math.inf])
def test_bad_accel_fraction_raises_naming_the_field(value):
    params = _core.TiltServoParams()
    params.accel_fraction = value
    with pytest.raises(ValueError, match="accel_fraction"):
        params.validate()
    with pytest.raises(ValueError, match="accel_fraction"):
        _core.TiltServo(params)
    plant = _core.PlantParams()
    plant.servo = params
    with pytest.raises(ValueError, match="accel_fraction"):
        _core.Plant(plant)


@pytest.mark.parametrize("value", [-0.1, -1e-12, math.nan, math.inf])
def test_bad_tilt_duration_raises_naming_the_field(value):
    params = _core.TiltServoParams()
    params.tilt_duration = value
    with pytest.raises(ValueError, match="tilt_duration"):
        params.validate()
    with pytest.raises(ValueError, match="tilt_duration"):
        _core.TiltServo(params)


def test_limit_accel_fraction_is_accepted():
    make_servo(0.6, 0.5).params.validate()  # triangular profile


@pytest.mark.parametrize("direction", sorted(MOVES))
@pytest.mark.parametrize("f", FRACTIONS)
@pytest.mark.parametrize("T", DURATIONS + [0.0])
@pytest.mark.parametrize("t0", [0.0, 3.0])
def test_profile_matches_reference_model(T, f, direction, t0):
    a0, a1 = MOVES[direction]
    servo = make_servo(T, f)
    state = start_move(servo, a0, a1, t0)
    since = np.linspace(0.0, 1.2 * max(T, 0.1), 4001)
    got = np.array([servo.angle(state, t0 + x) for x in since])
    expected = rm.tilt_angle(since, T, a0, a1, accel_fraction=f)
    assert_allclose(got, expected, rtol=0, atol=1e-12)
    assert_array_equal(got[since >= T], a1)


def test_progress_goes_from_zero_to_one_with_the_angle():
    servo = _core.TiltServo(_core.TiltServoParams())
    state = _core.TiltServoState()
    servo.command(state, math.pi / 2, 1.0)
    times = np.linspace(0.5, 2.0, 301)
    progress = np.array([servo.progress(state, t) for t in times])
    angles = np.array([servo.angle(state, t) for t in times])
    assert progress[0] == 0.0 and progress[-1] == 1.0
    assert np.all(np.diff(progress) >= 0)
    np.testing.assert_allclose(angles, progress * math.pi / 2, atol=1e-15)
