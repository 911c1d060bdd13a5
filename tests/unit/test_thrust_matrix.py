"""Thrust vectoring matrix B(alpha) (paper eq. 5) and the controller's allocation
f = B(alpha_cfg)^+ J(eta)^T tau_eta (SwitchingController.allocate)."""
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import reference_model as rm
from tturt import _core

W, L = 0.326, 0.755
HORIZONTAL_ROWS = [0, 1, 5]  # x, y, yaw
VERTICAL_ROWS = [2, 3, 4]    # z, roll, pitch
CONFIGURATIONS = {
    "horizontal": (_core.Configuration.HORIZONTAL, 0.0, HORIZONTAL_ROWS, VERTICAL_ROWS),
    "vertical": (_core.Configuration.VERTICAL, np.pi / 2, VERTICAL_ROWS, HORIZONTAL_ROWS),
}


def eq5(alpha, width=W, length=L):
    """Paper eq. (5), entry by entry."""
    c, s, r2 = np.cos(alpha), np.sin(alpha), np.sqrt(2.0)
    cy = (width + length) * c / (2 * r2)
    return np.array([
        [c / r2, c / r2, c / r2, c / r2],
        [c / r2, -c / r2, c / r2, -c / r2],
        [-s, -s, -s, -s],
        [width * s / 2, -width * s / 2, -width * s / 2, width * s / 2],
        [length * s / 2, length * s / 2, -length * s / 2, -length * s / 2],
        [cy, -cy, -cy, cy],
    ])


@pytest.fixture(scope="module")
def controller():
    return _core.SwitchingController(_core.ControllerParams(), _core.VehicleParams())


def controller_pinv(controller, configuration):
    """The controller's B^+ (4x6), column i = allocate(config, eta = 0, e_i) (J(0) = I)."""
    return np.column_stack([controller.allocate(configuration, np.zeros(6), e) for e in np.eye(6)])


def test_horizontal_configuration_drives_x_y_yaw_only():
    B = _core.thrust_matrix(0.0)
    assert B.shape == (6, 4)
    assert np.all(B[HORIZONTAL_ROWS] != 0.0)
    assert_array_equal(B[VERTICAL_ROWS], np.zeros((3, 4)))


def test_vertical_configuration_drives_z_roll_pitch_only():
    B = _core.thrust_matrix(np.pi / 2)
    assert np.all(np.abs(B[VERTICAL_ROWS]) > 0.1)
    assert_allclose(B[HORIZONTAL_ROWS], np.zeros((3, 4)), rtol=0, atol=1e-15)


@pytest.mark.parametrize("alpha", [0.0, np.pi / 2, 0.3, 1.1])
def test_thrust_matrix_equals_eq5(alpha):
    assert_allclose(_core.thrust_matrix(alpha), eq5(alpha), rtol=1e-15, atol=0.0)
    assert_allclose(_core.thrust_matrix(alpha), rm.thrust_matrix(alpha), rtol=1e-15, atol=0.0)


def test_thrust_matrix_literal_values():
    r2 = np.sqrt(2.0)
    h = 1 / r2
    y = (W + L) / (2 * r2)
    assert_allclose(_core.thrust_matrix(0.0), np.array([
        [h, h, h, h], [h, -h, h, -h], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [y, -y, -y, y],
    ]), rtol=1e-15, atol=0.0)
    assert_allclose(_core.thrust_matrix(np.pi / 2), np.array([
        [0, 0, 0, 0], [0, 0, 0, 0], [-1, -1, -1, -1],
        [W / 2, -W / 2, -W / 2, W / 2], [L / 2, L / 2, -L / 2, -L / 2], [0, 0, 0, 0],
    ]), rtol=1e-15, atol=1e-15)


def test_thrust_matrix_uses_width_and_length():
    width, length = 0.5, 1.2
    assert_allclose(_core.thrust_matrix(0.4, width, length), eq5(0.4, width, length), rtol=1e-15, atol=0)
    assert_array_equal(_core.thrust_matrix(0.4), _core.thrust_matrix(0.4, W, L))
    assert np.any(_core.thrust_matrix(0.4, width, length) != _core.thrust_matrix(0.4))


@pytest.mark.parametrize("name", sorted(CONFIGURATIONS))
def test_controller_pseudoinverse_is_moore_penrose(controller, name):
    configuration, alpha, _, _ = CONFIGURATIONS[name]
    B = _core.thrust_matrix(alpha)
    P = controller_pinv(controller, configuration)
    assert_allclose(B @ P @ B, B, rtol=0, atol=1e-14)
    assert_allclose(P @ B @ P, P, rtol=0, atol=1e-14)
    assert_allclose(B @ P, (B @ P).T, rtol=0, atol=1e-14)
    assert_allclose(P @ B, (P @ B).T, rtol=0, atol=1e-14)
    assert_allclose(P, np.linalg.pinv(B), rtol=0, atol=1e-13)
    assert np.linalg.matrix_rank(P, tol=1e-10) == 3


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("name", sorted(CONFIGURATIONS))
def test_allocation_reproduces_tau_on_the_active_dofs(controller, name, seed):
    configuration, alpha, active, inactive = CONFIGURATIONS[name]
    rng = np.random.default_rng(seed)
    tau = np.zeros(6)
    tau[active] = rng.uniform(-100.0, 100.0, 3)
    f = controller.allocate(configuration, np.zeros(6), tau)
    assert_allclose(_core.thrust_matrix(alpha) @ f, tau, rtol=0, atol=1e-12)
    assert_allclose(f, np.linalg.pinv(_core.thrust_matrix(alpha)) @ tau, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("name", sorted(CONFIGURATIONS))
def test_allocation_matches_reference_at_any_pose(controller, name, seed):
    configuration = CONFIGURATIONS[name][0]
    rng = np.random.default_rng(10 + seed)
    eta = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-1.0, 1.0, 3)])
    tau = rng.uniform(-100.0, 100.0, 6)
    assert_allclose(controller.allocate(configuration, eta, tau),
                    rm.allocate_thrust(eta, tau, int(configuration)), rtol=0, atol=1e-12)


def test_vertical_allocation_does_not_blow_up(controller):
    """cos(pi/2) = 6e-17 leaves tiny x, y, yaw rows in B: a naive inverse of them gives ~1e16."""
    P = controller_pinv(controller, _core.Configuration.VERTICAL)
    assert np.all(np.isfinite(P))
    assert np.max(np.abs(P)) < 2.0  # largest true entry: 1 / (2 W) = 1.53 (roll)
    assert_allclose(P[:, HORIZONTAL_ROWS], np.zeros((4, 3)), rtol=0, atol=1e-12)
    assert_allclose(np.abs(P[:, 3]), np.full(4, 1 / (2 * W)), rtol=1e-12)
    big = np.full(6, 1e3)
    f = controller.allocate(_core.Configuration.VERTICAL, np.zeros(6), big)
    assert np.max(np.abs(f)) < 2.0 * 6 * 1e3


def test_horizontal_allocation_ignores_vertical_dofs(controller):
    P = controller_pinv(controller, _core.Configuration.HORIZONTAL)
    assert_allclose(P[:, VERTICAL_ROWS], np.zeros((4, 3)), rtol=0, atol=1e-15)
    assert np.max(np.abs(P)) < 2.0
