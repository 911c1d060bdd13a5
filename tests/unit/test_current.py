"""The time-varying current (vehicle.hpp's CurrentVariation, plant.hpp's CurrentProcess):
its statistics, the plant in a given current, simulate's argument and its refusals."""
import math

import numpy as np
import pytest

import tturt
from tturt import _core

LEVEL = [0.0] * 6


def process(speed=0.2, heading=0.5, speed_std=0.05, direction_std=0.3, tau_speed=3.0, tau_direction=5.0, seed=1):
    d = _core.Disturbance()
    d.current_ned = np.array([speed * math.cos(heading), speed * math.sin(heading), 0.01])
    v = d.variation
    v.speed_std, v.direction_std, v.speed_time_constant, v.direction_time_constant, v.seed = (
        speed_std, direction_std, tau_speed, tau_direction, seed)
    return _core.CurrentProcess(d)


def test_the_variation_is_an_ornstein_uhlenbeck_process_about_the_mean():
    p, dt = process(), 0.01
    xs = np.array([p.next(dt) for _ in range(400_000)])  # 4000 s: over 800 time constants
    speed, heading = np.hypot(xs[:, 0], xs[:, 1]), np.arctan2(xs[:, 1], xs[:, 0])
    assert xs[0] == pytest.approx([0.2 * math.cos(0.5), 0.2 * math.sin(0.5), 0.01])  # starts at the mean
    assert np.all(xs[:, 2] == 0.01)  # the vertical part is not varied
    assert speed.mean() == pytest.approx(0.2, abs=0.005) and speed.std() == pytest.approx(0.05, rel=0.08)
    assert heading.mean() == pytest.approx(0.5, abs=0.03) and heading.std() == pytest.approx(0.3, rel=0.08)
    # Correlation over one time constant: e^-1.
    lag = int(3.0 / dt)
    s = speed - speed.mean()
    assert np.mean(s[:-lag] * s[lag:]) / s.var() == pytest.approx(math.exp(-1), abs=0.05)


def test_without_a_variation_the_current_is_the_mean_and_no_draw_is_made():
    p = process(speed_std=0.0, direction_std=0.0)
    assert not p.varying
    assert all(np.array_equal(p.next(0.01), p.next(0.01)) for _ in range(5))


def test_the_same_seed_draws_the_same_current():
    a, b, c = process(seed=4), process(seed=4), process(seed=5)
    xa = [a.next(0.01).copy() for _ in range(100)]
    assert np.array_equal(xa, [b.next(0.01).copy() for _ in range(100)])
    assert not np.array_equal(xa, [c.next(0.01).copy() for _ in range(100)])


def test_the_plant_in_a_given_current_is_the_plant_with_that_current():
    current = np.array([0.15, -0.1, 0.0])
    with_current = _core.PlantParams()
    with_current.disturbance.current_ned = current
    variation_on = _core.PlantParams()  # a zero mean with a variation: the plant must take the given current
    variation_on.disturbance.variation.speed_std = 0.1
    a, b = _core.Plant(with_current), _core.Plant(variation_on)
    sa, sb = _core.PlantState(), _core.PlantState()
    f = np.array([5.0, -3.0, 2.0, 1.0])
    for k in range(20):
        a.advance(sa, f, k * 10, 10, 1e-3)
        b.advance_in_current(sb, f, k * 10, 10, 1e-3, current)
    np.testing.assert_array_equal(sa.eta, sb.eta)
    np.testing.assert_array_equal(sa.nu, sb.nu)


def test_simulate_varies_the_current_from_the_seed():
    kw = dict(eta0=LEVEL, eta_d=LEVEL, current=[0.2, 0.0, 0.0], t_end=20.0, max_thrust=60.0)
    constant = tturt.simulate(**kw)
    varying = tturt.simulate(**kw, current_variation={"speed_std": 0.1, "speed_time_constant": 2.0}, seed=3)
    again = tturt.simulate(**kw, current_variation={"speed_std": 0.1, "speed_time_constant": 2.0}, seed=3)
    other = tturt.simulate(**kw, current_variation={"speed_std": 0.1, "speed_time_constant": 2.0}, seed=4)
    np.testing.assert_array_equal(varying.eta, again.eta)
    assert not np.array_equal(varying.eta, constant.eta) and not np.array_equal(varying.eta, other.eta)
    assert varying.spec.run().mean_error_norm == varying.mean_error_norm
    zero = tturt.simulate(**kw, current_variation={"speed_std": 0.0})
    np.testing.assert_array_equal(zero.eta, constant.eta)


@pytest.mark.parametrize("variation, match", [
    ({"speed_std": -0.1}, "current_variation.speed_std: must be >= 0"),
    ({"speed_time_constant": 0.0}, "current_variation.speed_time_constant: must be > 0"),
    ({"direction_std": 4.0}, "current_variation.direction_std: must be <= pi"),
    ({"direction_time_constant": math.nan}, "current_variation.direction_time_constant"),
    ({"speed": 0.1}, "current_variation.speed: unknown"),
])
def test_bad_variations_are_refused_naming_the_key(variation, match):
    with pytest.raises(ValueError, match=match):
        tturt.simulate(LEVEL, LEVEL, t_end=1.0, current_variation=variation)


def test_a_bad_variation_in_a_file_names_its_line(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("plant:\n  disturbance:\n    variation:\n      speed_std: -1\n")
    with pytest.raises(ValueError, match=r"s.yaml:4: plant.disturbance.variation.speed_std: must be >= 0"):
        tturt.simulate(scenario=str(path))


@pytest.mark.parametrize("axis", [0, 1])
def test_a_hull_with_the_thrust_off_drifts_with_the_current_as_quadratic_drag_says(axis):
    # At rest over the ground in a current U along a principal axis, the thrust off: the
    # relative velocity obeys m v' = -d v |v| from -U, so the hull has moved
    # U t - (m/d) ln(1 + U d t / m) after t (docs/real-water.md, the drift of a round trip).
    params, U, t = _core.PlantParams(), 0.2, 3.0
    current = np.zeros(3)
    current[axis] = U
    params.disturbance.current_ned = current
    plant, state = _core.Plant(params), _core.PlantState()
    for k in range(3000):
        plant.step(state, np.zeros(4), k * 1e-3, 1e-3)
    m, d = params.vehicle.mass[axis], params.vehicle.quadratic_damping[axis]
    assert state.eta[axis] == pytest.approx(U * t - (m / d) * math.log(1 + U * d * t / m), rel=1e-9)
    assert np.abs(np.delete(state.eta, axis)).max() < 1e-12  # along a principal axis: no other motion
