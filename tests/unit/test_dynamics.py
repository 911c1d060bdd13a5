"""Analytic properties of the 6-DOF model (vehicle.hpp) and a cross-check against
the independent NumPy model (reference_model.py): Coriolis skew-symmetry and the
paper's (A.3), damping, passivity of the unforced plant, the rotation and the
kinematic Jacobian, restoring forces and the full acceleration."""
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import reference_model as rm
from tturt import _core

SEEDS = list(range(8))


def random_nu(rng, scale=1.0):
    """Body velocity: up to `scale` m/s and `scale` rad/s per component, random signs."""
    return rng.uniform(-scale, scale, 6)


def random_eta(rng):
    """Pose away from the Euler singularity: |theta| < 70 deg."""
    return np.concatenate([
        rng.uniform(-5.0, 5.0, 3),
        [rng.uniform(-np.pi, np.pi), rng.uniform(-1.2, 1.2), rng.uniform(-np.pi, np.pi)],
    ])


def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


# --------------------------------------------------------------------------
# Coriolis C(nu)
# --------------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_coriolis_is_skew_symmetric_and_does_no_work(seed):
    rng = np.random.default_rng(seed)
    nu = random_nu(rng, 2.0)
    C = _core.coriolis_matrix(_core.VehicleParams(), nu)
    assert C.shape == (6, 6)
    assert_array_equal(C, -C.T)
    scale = np.max(rm.MASS) * np.dot(nu, nu) * np.max(np.abs(nu))
    assert abs(nu @ C @ nu) <= 1e-14 * scale
    assert np.any(C != 0.0)  # a zero matrix would pass the two checks above


@pytest.mark.parametrize("seed", SEEDS)
def test_coriolis_equals_paper_A3(seed):
    u, v, w, p, q, r = random_nu(np.random.default_rng(100 + seed), 2.0)
    # (A.3) of the paper, entry by entry.
    expected = np.array([
        [0, 0, 0, 0, 168.57 * w, -133.04 * v],
        [0, 0, 0, -168.57 * w, 0, 96.3 * u],
        [0, 0, 0, 133.04 * v, -96.3 * u, 0],
        [0, 168.57 * w, -133.04 * v, 0, 8.1 * r, -9.26 * q],
        [-168.57 * w, 0, 96.3 * u, -8.1 * r, 0, 4.47 * p],
        [133.04 * v, -96.3 * u, 0, 9.26 * q, -4.47 * p, 0],
    ])
    C = _core.coriolis_matrix(_core.VehicleParams(), np.array([u, v, w, p, q, r]))
    assert_allclose(C, expected, rtol=1e-15, atol=0.0)


# --------------------------------------------------------------------------
# Damping D(nu)
# --------------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_damping_is_diagonal_positive_and_quadratic(seed):
    rng = np.random.default_rng(200 + seed)
    nu = random_nu(rng, 2.0)
    D = _core.damping_matrix(_core.VehicleParams(), nu)
    assert_array_equal(D - np.diag(np.diag(D)), np.zeros((6, 6)))
    assert np.all(np.diag(D) > 0.0)
    assert_allclose(np.diag(D), rm.DAMPING * np.abs(nu), rtol=1e-15, atol=0.0)
    # Quadratic: D(-nu) = D(nu), so D(nu) nu is odd in nu and dissipates.
    assert_array_equal(_core.damping_matrix(_core.VehicleParams(), -nu), D)
    assert nu @ D @ nu > 0.0


# --------------------------------------------------------------------------
# Passivity of the unforced plant
# --------------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_unforced_plant_never_gains_kinetic_energy(seed):
    rng = np.random.default_rng(300 + seed)
    params = _core.PlantParams()  # no CG offset, no current, no wrench, ideal thrusters
    plant = _core.Plant(params)
    state = _core.PlantState()
    state.eta = random_eta(rng)
    state.nu = random_nu(rng, 1.5)
    h = 0.001
    energy = [_core.kinetic_energy(params.vehicle, state.nu)]
    for i in range(3000):
        plant.step(state, np.zeros(4), i * h, h)
        energy.append(_core.kinetic_energy(params.vehicle, state.nu))
    energy = np.array(energy)
    assert np.all(np.isfinite(energy))
    increases = np.diff(energy)
    assert np.all(increases <= 0.0), f"energy rose by {increases.max():.3e} J at step {increases.argmax()}"
    assert energy[-1] < 0.5 * energy[0]  # and the damping really dissipated
    assert_array_equal(state.thrust, np.zeros(4))


@pytest.mark.parametrize("seed", SEEDS)
def test_kinetic_energy_is_half_nu_M_nu(seed):
    nu = random_nu(np.random.default_rng(350 + seed), 2.0)
    assert_allclose(_core.kinetic_energy(_core.VehicleParams(), nu), 0.5 * nu @ rm.M @ nu, rtol=1e-14)


# --------------------------------------------------------------------------
# Kinematics: R, T, J
# --------------------------------------------------------------------------

def rx(a):
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def ry(a):
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def rz(a):
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


@pytest.mark.parametrize("seed", SEEDS)
def test_rotation_is_orthonormal_with_det_one(seed):
    R = _core.rotation(random_eta(np.random.default_rng(400 + seed)))
    assert_allclose(R @ R.T, np.eye(3), rtol=0, atol=1e-15)
    assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-15)
    assert_allclose(np.linalg.det(R), 1.0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("seed", SEEDS)
def test_rotation_is_rz_ry_rx(seed):
    eta = random_eta(np.random.default_rng(500 + seed))
    phi, theta, psi = eta[3:]
    assert_allclose(_core.rotation(eta), rz(psi) @ ry(theta) @ rx(phi), rtol=0, atol=1e-15)


def test_rotation_of_single_angles():
    # The core's sin and cos are its own (the batched lanes' too), within 2 ulp of the
    # exact values (cpp/tests/test_sincos.cpp); NumPy's are libm's.
    a = 0.7
    for index, elementary in ((3, rx), (4, ry), (5, rz)):
        eta = np.zeros(6)
        eta[index] = a
        assert_allclose(_core.rotation(eta), elementary(a), rtol=0, atol=2 * np.spacing(0.5))


@pytest.mark.parametrize("seed", SEEDS)
def test_angular_transform_moves_R_along_R_S_omega(seed):
    """d/dt R(eta) = R S(omega) when the Euler angles move with T(eta) omega."""
    rng = np.random.default_rng(600 + seed)
    eta = random_eta(rng)
    omega = rng.uniform(-1.0, 1.0, 3)
    T = _core.angular_transform(eta)
    h = 1e-6
    step = np.concatenate([np.zeros(3), h * T @ omega])
    numeric = (_core.rotation(eta + step) - _core.rotation(eta - step)) / (2 * h)
    assert_allclose(numeric, _core.rotation(eta) @ skew(omega), rtol=0, atol=1e-8)


@pytest.mark.parametrize("seed", SEEDS)
def test_jacobian_and_eta_dot(seed):
    rng = np.random.default_rng(700 + seed)
    eta, nu = random_eta(rng), random_nu(rng, 2.0)
    R, T = _core.rotation(eta), _core.angular_transform(eta)
    J = _core.jacobian(eta)
    assert_array_equal(J[:3, :3], R)
    assert_array_equal(J[3:, 3:], T)
    assert_array_equal(J[:3, 3:], np.zeros((3, 3)))
    assert_array_equal(J[3:, :3], np.zeros((3, 3)))
    eta_dot = _core.eta_dot(eta, nu)
    assert_allclose(eta_dot[:3], R @ nu[:3], rtol=1e-14, atol=1e-14)  # linear part: R v
    assert_allclose(eta_dot[3:], T @ nu[3:], rtol=1e-14, atol=1e-14)
    assert_allclose(eta_dot, J @ nu, rtol=1e-14, atol=1e-14)
    assert_allclose(J, rm.jacobian(eta), rtol=1e-15, atol=1e-15)


# --------------------------------------------------------------------------
# Restoring g(eta)
# --------------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_restoring_matches_reference(seed):
    rng = np.random.default_rng(800 + seed)
    eta = random_eta(rng)
    r_g = rng.uniform(-0.05, 0.05, 3)
    params = _core.VehicleParams()
    params.cg_offset = r_g
    g = _core.restoring(params, eta)
    assert_array_equal(g[:3], np.zeros(3))  # weight = buoyancy: no net force
    assert_allclose(g, rm.restoring(eta, r_g), rtol=1e-13, atol=1e-13)
    assert np.any(g[3:] != 0.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_restoring_is_zero_without_cg_offset(seed):
    eta = random_eta(np.random.default_rng(900 + seed))
    params = _core.VehicleParams()
    assert_array_equal(params.cg_offset, np.zeros(3))
    assert_array_equal(_core.restoring(params, eta), np.zeros(6))


def test_cg_below_cb_rights_the_vehicle():
    """z_g > 0 (CG below CB, NED body z down): roll and pitch accelerate back to level."""
    params = _core.VehicleParams()
    params.cg_offset = np.array([0.0, 0.0, 0.01])
    eta = np.array([0.0, 0.0, 0.0, 0.2, -0.3, 0.0])
    nu_dot = _core.acceleration(params, _core.Disturbance(), eta, np.zeros(6), np.zeros(6))
    assert nu_dot[3] < 0.0 and nu_dot[4] > 0.0
    assert_allclose(nu_dot[:3], np.zeros(3), atol=0)


# --------------------------------------------------------------------------
# Full acceleration against the reference model
# --------------------------------------------------------------------------

DISTURBANCE_CASES = {
    "none": dict(),
    "cg": dict(r_g=True),
    "current": dict(v_c=True),
    "wrench": dict(tau_dist=True),
    "all": dict(r_g=True, v_c=True, tau_dist=True),
}


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("case", sorted(DISTURBANCE_CASES))
def test_acceleration_matches_reference(case, seed):
    rng = np.random.default_rng(1000 + seed)
    eta, nu = random_eta(rng), random_nu(rng, 1.5)
    tau = rng.uniform(-100.0, 100.0, 6)
    r_g = rng.uniform(-0.05, 0.05, 3) if DISTURBANCE_CASES[case].get("r_g") else None
    v_c = rng.uniform(-0.5, 0.5, 3) if DISTURBANCE_CASES[case].get("v_c") else None
    tau_dist = rng.uniform(-20.0, 20.0, 6) if DISTURBANCE_CASES[case].get("tau_dist") else None

    params = _core.VehicleParams()
    if r_g is not None:
        params.cg_offset = r_g
    disturbance = _core.Disturbance()
    if v_c is not None:
        disturbance.current_ned = v_c
    if tau_dist is not None:
        disturbance.body_wrench = tau_dist

    got = _core.acceleration(params, disturbance, eta, nu, tau)
    expected = rm.nu_dot(eta, nu, tau, r_g=r_g, tau_dist=tau_dist, v_c=v_c)
    assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    if case != "none":  # the disturbance must have changed something
        plain = _core.acceleration(_core.VehicleParams(), _core.Disturbance(), eta, nu, tau)
        assert np.max(np.abs(got - plain)) > 1e-6


def test_acceleration_with_current_at_rest_relative_to_water():
    """A body drifting with the current (nu = [R^T v_c; 0]) feels no hydrodynamic force."""
    rng = np.random.default_rng(2000)
    eta = random_eta(rng)
    v_c = np.array([0.3, -0.2, 0.1])
    disturbance = _core.Disturbance()
    disturbance.current_ned = v_c
    nu = np.concatenate([_core.rotation(eta).T @ v_c, np.zeros(3)])
    assert_allclose(_core.acceleration(_core.VehicleParams(), disturbance, eta, nu, np.zeros(6)),
                    np.zeros(6), rtol=0, atol=1e-15)
