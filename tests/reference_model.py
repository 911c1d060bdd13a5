"""Independent pure-NumPy reference model of the TTURT and its switching PD / PD-SMC.

This module is a *test oracle*: it re-implements, from ``docs/model.md`` (the binding
spec) and the paper's eq. (5) only, the 6-DOF plant, the tilting-thruster servo,
the switching logic and the PD / PD-SMC control laws, so that the C++ core can be
cross-checked against it.  Clarity is preferred over speed.

Conventions (Fossen's notation):

* ``eta = [x, y, z, phi, theta, psi]``  earth-fixed (NED) position (m) and ZYX
  Euler angles (rad).
* ``nu = [u, v, w, p, q, r]``  body-frame linear (m/s) and angular (rad/s) velocity.
* Every per-DOF vector (gains, errors, ``tau_eta``) is in eta order
  ``[x, y, z, roll, pitch, yaw]``.
* Configuration 0 = horizontal (alpha = 0, controls x, y, yaw),
  configuration 1 = vertical (alpha = pi/2, controls z, roll, pitch).

Only ``numpy`` and the standard library are used.
"""

import math

import numpy as np

# --------------------------------------------------------------------------
# Model constants (docs/model.md, paper appendix A)
# --------------------------------------------------------------------------

#: Diagonal of the inertia matrix M = rigid body + added mass (kg, kg m^2), (A.2).
MASS = np.array([96.3, 133.04, 168.57, 4.47, 9.26, 8.1])
#: Translational part M1 = diag(MASS[:3]) (kg).
M1 = np.diag(MASS[:3])
#: Rotational part M2 = diag(MASS[3:]) (kg m^2).
M2 = np.diag(MASS[3:])
#: Full 6x6 inertia matrix (kg, kg m^2).
M = np.diag(MASS)

#: Quadratic damping coefficients, D(nu) = diag(DAMPING * |nu|), (A.4)
#: (N s^2/m^2 for the linear DOFs, N m s^2/rad^2 for the angular ones).
DAMPING = np.array([34.55, 104.4, 146.5, 0.68, 5.34, 3.07])

#: Vehicle mass (kg), width W and length L (m) of the thruster layout.
VEHICLE_MASS = 57.1
GRAVITY = 9.81
WIDTH = 0.326
LENGTH = 0.755
#: Weight (= buoyancy, neutrally buoyant) used for the restoring forces (N).
W_G = VEHICLE_MASS * GRAVITY

#: Servo angles of the two configurations (rad).
ALPHA_HORIZONTAL = 0.0
ALPHA_VERTICAL = np.pi / 2
HORIZONTAL = 0
VERTICAL = 1
ALPHA_OF_CONFIG = (ALPHA_HORIZONTAL, ALPHA_VERTICAL)

#: Active DOFs (eta order) of each configuration, as boolean masks.
ACTIVE_DOFS = (
    np.array([True, True, False, False, False, True]),   # horizontal: x, y, yaw
    np.array([False, False, True, True, True, False]),   # vertical: z, roll, pitch
)

#: Reference magnitudes for the dimensionless errors: 0.1 m, 10 deg (in rad).
DIMLESS_REF = np.array([0.1, 0.1, 0.1, np.deg2rad(10.0), np.deg2rad(10.0),
                        np.deg2rad(10.0)])

#: Fraction of T_tilt spent accelerating (and, equally, decelerating).
TILT_ACCEL_FRACTION = 0.25


def _table1_to_eta_order(values):
    """Re-order a Table 1 row (x, y, yaw | z, roll, pitch) to eta order."""
    x, y, yaw, z, roll, pitch = values
    return np.array([x, y, z, roll, pitch, yaw], dtype=float)


#: Table 1 gains of the paper, each a (6,) array in eta order [x, y, z, roll, pitch, yaw].
TABLE1 = {
    "Kp": _table1_to_eta_order([44.46, 150.35, 11.40, 40.39, 5.16, 43.43]),
    "Kd": _table1_to_eta_order([439.86, 996.01, 60.85, 103.06, 3.14, 41.11]),
    "P": _table1_to_eta_order([41.63, 40.94, 7.91, 58.45, 2.78, 3.62]),
    "Lambda": _table1_to_eta_order([0.95, 0.95, 0.94, 0.44, 0.47, 0.30]),
    "a": _table1_to_eta_order([15.49, 13.28, 1.95, 1.87, 5.49, 3.04]),
}


# --------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------

def rotation_zyx(eta):
    """Body-to-earth rotation R = Rz(psi) Ry(theta) Rx(phi) (3x3, dimensionless).

    eta: (6,) pose, only the angles eta[3:6] (rad) are used.
    """
    phi, theta, psi = eta[3], eta[4], eta[5]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array([
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ])


def transform_T(eta):
    """Euler-angle rate matrix T(phi, theta): [phi, theta, psi]_dot = T [p, q, r] (3x3).

    eta: (6,) pose (rad in eta[3:6]). Singular at theta = +-90 deg.
    """
    phi, theta = eta[3], eta[4]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, tt = np.cos(theta), np.tan(theta)
    return np.array([
        [1.0, sf * tt, cf * tt],
        [0.0, cf, -sf],
        [0.0, sf / ct, cf / ct],
    ])


def jacobian(eta):
    """Kinematic Jacobian J(eta) = blockdiag(R_zyx, T), eta_dot = J nu (6x6)."""
    J = np.zeros((6, 6))
    J[:3, :3] = rotation_zyx(eta)
    J[3:, 3:] = transform_T(eta)
    return J


# --------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------

def skew(a):
    """Skew-symmetric cross-product matrix S(a), S(a) b = a x b (3x3)."""
    return np.array([
        [0.0, -a[2], a[1]],
        [a[2], 0.0, -a[0]],
        [-a[1], a[0], 0.0],
    ])


def coriolis(nu):
    """Coriolis-centripetal matrix C(nu) (6x6, kg/s and kg m^2/s), reproduces (A.3).

    C = [[0, -S(M1 nu1)], [-S(M1 nu1), -S(M2 nu2)]] with nu1 = [u, v, w],
    nu2 = [p, q, r].  Skew-symmetric, so nu^T C(nu) nu = 0.
    """
    S1 = skew(M1 @ nu[:3])
    S2 = skew(M2 @ nu[3:])
    C = np.zeros((6, 6))
    C[:3, 3:] = -S1
    C[3:, :3] = -S1
    C[3:, 3:] = -S2
    return C


def damping(nu):
    """Quadratic hydrodynamic damping matrix D(nu) = diag(DAMPING * |nu|) (6x6), (A.4)."""
    return np.diag(DAMPING * np.abs(nu))


def restoring(eta, r_g=None):
    """Restoring forces/moments g(eta) (6,) in N and N m, for a CG offset r_g (m).

    Weight = buoyancy = W_G, centre of buoyancy at the body origin, CG at
    r_g = [x_g, y_g, z_g] (body frame).  r_g None -> g = 0 (neutral, CG = CB).
    """
    if r_g is None:
        return np.zeros(6)
    xg, yg, zg = np.asarray(r_g, dtype=float)
    phi, theta = eta[3], eta[4]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    return np.array([
        0.0,
        0.0,
        0.0,
        -yg * W_G * ct * cf + zg * W_G * ct * sf,
        zg * W_G * st + xg * W_G * ct * cf,
        -xg * W_G * ct * sf - yg * W_G * st,
    ])


def thrust_matrix(alpha):
    """Thrust vectoring matrix B(alpha) (6x4), paper eq. (5).

    Rows x, y, z, roll, pitch, yaw (N per N, m per N for moments); columns
    thrusters 1..4; alpha (rad) the common tilt angle.
    """
    c, s = np.cos(alpha), np.sin(alpha)
    r2 = np.sqrt(2.0)
    W, L = WIDTH, LENGTH
    return np.array([
        [c / r2, c / r2, c / r2, c / r2],
        [c / r2, -c / r2, c / r2, -c / r2],
        [-s, -s, -s, -s],
        [W * s / 2, -W * s / 2, -W * s / 2, W * s / 2],
        [L * s / 2, L * s / 2, -L * s / 2, -L * s / 2],
        [(W + L) * c / (2 * r2), -(W + L) * c / (2 * r2),
         -(W + L) * c / (2 * r2), (W + L) * c / (2 * r2)],
    ])


def current_body(eta, v_c):
    """Earth-frame current v_c (3,) in m/s expressed in the body frame: R^T v_c."""
    return rotation_zyx(eta).T @ np.asarray(v_c, dtype=float)


def nu_dot(eta, nu, tau_body, r_g=None, tau_dist=None, v_c=None):
    """Body-frame acceleration nu_dot (6,) in m/s^2 and rad/s^2.

    tau_body: (6,) body-frame force/moment from the thrusters, B(alpha) f (N, N m).
    tau_dist: optional (6,) constant body-frame disturbance (N, N m), added to tau.
    v_c: optional (3,) constant earth-frame current (m/s).  The rigid-body +
    hydrodynamic model is evaluated at the relative velocity
    nu_r = nu - [R^T v_c; 0]:
        nu_r_dot = M^-1 (tau - C(nu_r) nu_r - D(nu_r) nu_r - g(eta)),
        nu_dot = nu_r_dot + [ (R^T v_c) x omega ; 0 ],
    the second term being d/dt (R^T v_c) for constant v_c.
    """
    tau = np.asarray(tau_body, dtype=float).copy()
    if tau_dist is not None:
        tau = tau + np.asarray(tau_dist, dtype=float)
    nu = np.asarray(nu, dtype=float)
    if v_c is None:
        nu_r = nu
        current_term = np.zeros(6)
    else:
        vcb = current_body(eta, v_c)
        nu_r = nu - np.concatenate([vcb, np.zeros(3)])
        current_term = np.concatenate([skew(vcb) @ nu[3:], np.zeros(3)])
    rhs = tau - coriolis(nu_r) @ nu_r - damping(nu_r) @ nu_r - restoring(eta, r_g)
    nu_r_dot = rhs / MASS  # M is diagonal
    return nu_r_dot + current_term


def kinetic_energy(nu):
    """Kinetic energy 0.5 nu^T M nu (J) of the body + added mass."""
    nu = np.asarray(nu, dtype=float)
    return 0.5 * nu @ (MASS * nu)


# --------------------------------------------------------------------------
# Tilt servo
# --------------------------------------------------------------------------

def tilt_angle(t_since_start, T_tilt, alpha_start, alpha_end,
               accel_fraction=TILT_ACCEL_FRACTION):
    """Servo angle (rad) t_since_start seconds after a tilt began.

    Trapezoidal velocity profile from alpha_start to alpha_end over T_tilt (s):
    constant acceleration for accel_fraction*T_tilt, cruise, then constant
    deceleration for accel_fraction*T_tilt.  Before the start the angle is
    alpha_start, after T_tilt it is alpha_end.  T_tilt <= 0: instantaneous
    (alpha_end for t_since_start >= 0).  Accepts scalars or arrays.
    """
    t = np.asarray(t_since_start, dtype=float)
    if T_tilt <= 0.0:
        out = np.where(t >= 0.0, alpha_end, alpha_start).astype(float)
    else:
        T = float(T_tilt)
        ta = accel_fraction * T                     # accel (= decel) time
        dist = alpha_end - alpha_start
        v_max = dist / (T - ta)                     # area of the trapezoid = dist
        acc = v_max / ta
        travelled = np.select(
            [t <= 0.0, t < ta, t < T - ta, t < T],
            [0.0,
             0.5 * acc * t**2,
             0.5 * acc * ta**2 + v_max * (t - ta),
             dist - 0.5 * acc * (T - t)**2],
            default=dist,
        )
        out = np.where(t >= T, alpha_end, alpha_start + travelled)
    return float(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------
# Controller
# --------------------------------------------------------------------------

def wrap_angle(a):
    """Wrap angle(s) a (rad) to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


def tracking_error(eta, eta_d):
    """e = eta_d - eta (6,), angle errors (indices 3..5) wrapped to (-pi, pi]."""
    e = np.asarray(eta_d, dtype=float) - np.asarray(eta, dtype=float)
    e[3:] = wrap_angle(e[3:])
    return e


def tracking_error_rate(eta, nu):
    """e_dot = -J(eta) nu (6,) for a constant set point (m/s, rad/s)."""
    return -jacobian(eta) @ np.asarray(nu, dtype=float)


def dimensionless_error(e):
    """d_i = |e_i| / ref_i (6,), ref 0.1 m for positions and 10 deg for angles."""
    return np.abs(e) / DIMLESS_REF


def wanted_configuration(d):
    """Configuration the switching logic wants for dimensionless errors d (6,).

    h = max(d_x, d_y, d_psi), v = max(d_z, d_phi, d_theta);
    HORIZONTAL (0) if h >= v else VERTICAL (1).
    """
    h = max(d[0], d[1], d[5])
    v = max(d[2], d[3], d[4])
    return HORIZONTAL if h >= v else VERTICAL


def half_error(values, config):
    """Largest of `values` (6,) over the three DOFs of configuration `config`."""
    return float(np.max(np.asarray(values)[ACTIVE_DOFS[config]]))


#: The switching policies simulate_reference implements.
POLICIES = ("paper", "rate-gate")


def policy_switches(policy, config, d, e_dot, T_tilt, gate=0.1, deadband=0.25):
    """True when `policy` leaves configuration `config` at a tick outside a tilt.

    d: (6,) dimensionless errors; e_dot (6,) error rates (m/s, rad/s); T_tilt (s)
    the controller's tilt duration.  'paper': switch iff the paper's rule wants the
    other configuration.  'rate-gate': stay while the other half's largest d is
    below `deadband`; otherwise switch iff the paper's rule wants to AND no DOF of
    the current half would coast more than `gate` references over one tilt,
    max_i (|e_dot_i| / ref_i) T_tilt <= gate over the current half's DOFs.
    """
    want_switch = wanted_configuration(d) != config
    if policy == "paper":
        return want_switch
    if policy == "rate-gate":
        if half_error(d, 1 - config) < deadband:
            return False
        coast = half_error(np.abs(e_dot) / DIMLESS_REF * T_tilt, config)
        return want_switch and coast <= gate
    raise ValueError(f"unknown policy {policy!r}; choose one of {POLICIES}")


def sigmoid(s, a):
    """Sigmoid switching function 2 / (1 + exp(-a s)) - 1, paper eq. (15) (dimensionless)."""
    with np.errstate(over="ignore"):
        return 2.0 / (1.0 + np.exp(-np.asarray(a) * np.asarray(s))) - 1.0


def sign_function(s, a=None):
    """Discontinuous switching function sign(s) (a unused; sign(0) = 0)."""
    return np.sign(s)


def saturation(s, a):
    """Boundary-layer switching function clip(a s, -1, 1)."""
    return np.clip(np.asarray(a) * np.asarray(s), -1.0, 1.0)


SWITCHING_FUNCTIONS = {
    "sigmoid": sigmoid,
    "sign": sign_function,
    "saturation": saturation,
}


def sliding_surface(e, e_dot, Lambda):
    """Sliding variable s = e_dot + Lambda e (6,)."""
    return e_dot + Lambda * e


def control_law(e, e_dot, config, gains, switching_function="sigmoid", active=None):
    """Earth-frame generalised force tau_eta (6,) of the PD-SMC law (N, N m).

    tau_eta_i = Kp_i e_i + Kd_i e_dot_i + P_i phi(s_i, a_i) on the three active
    DOFs of `config`, zero on the others.  PD law: pass gains with P = 0.
    active: optional (6,) bool mask overriding the DOFs of `config` (ALL_DOFS:
    every DOF with its own gains, the law used while tilting with tilt_control).
    """
    phi = SWITCHING_FUNCTIONS[switching_function]
    s = sliding_surface(e, e_dot, gains["Lambda"])
    tau = gains["Kp"] * e + gains["Kd"] * e_dot + gains["P"] * phi(s, gains["a"])
    mask = ACTIVE_DOFS[config] if active is None else np.asarray(active, dtype=bool)
    return np.where(mask, tau, 0.0)


def allocate_thrust(eta, tau_eta, config):
    """Thruster command f = pinv(B(alpha_cfg)) J(eta)^T tau_eta (4,) in N.

    alpha_cfg is exactly 0 (horizontal) or pi/2 (vertical).  np.linalg.pinv's
    default cut-off drops the ~1e-16 singular values left by cos(pi/2) != 0.
    """
    B_pinv = np.linalg.pinv(thrust_matrix(ALPHA_OF_CONFIG[config]))
    return B_pinv @ (jacobian(eta).T @ tau_eta)


#: Relative cut-off of the exact-rank pseudo-inverse: only round-off singular values go.
PINV_ROUND_OFF = 1e-10
#: Relative cut-off between the configurations: B(alpha) has rank 4 there, but its weak
#: directions would ask for huge thrusts, so singular values <= 0.2 x the largest go.
PINV_WEAK = 0.2


def working_thrust_matrix(alpha, controller_failed=None):
    """B_w(alpha) (6x4): B(alpha) with the columns of the thrusters in the bool mask
    controller_failed (4,) set to zero (the allocator never commands them)."""
    B = thrust_matrix(alpha)
    if controller_failed is not None:
        B[:, np.asarray(controller_failed, dtype=bool)] = 0.0
    return B


def allocation_pinv(alpha, controller_failed=None):
    """The allocator's B_w(alpha)^+ (4x6) at the tilt angle alpha (rad).

    At alpha exactly 0 or pi/2 (the configurations) the exact-rank Moore-Penrose
    pseudo-inverse (singular values <= 1e-10 x the largest dropped); at any other
    angle the weak singular values (<= 0.2 x the largest) are dropped too.
    """
    exact = alpha == ALPHA_HORIZONTAL or alpha == ALPHA_VERTICAL
    rcond = PINV_ROUND_OFF if exact else PINV_WEAK
    return np.linalg.pinv(working_thrust_matrix(alpha, controller_failed), rcond=rcond)


def allocate_at(alpha, eta, tau_eta, controller_failed=None):
    """f = B_w(alpha)^+ J(eta)^T tau_eta (4,) in N, at any tilt angle alpha (rad)."""
    return allocation_pinv(alpha, controller_failed) @ (jacobian(eta).T @ tau_eta)


#: The four thrust patterns (columns): all alike, 1 and 3 against 2 and 4, 1 and 4 against
#: 2 and 3, 1 and 2 against 3 and 4; orthonormal.
THRUST_PATTERNS = 0.5 * np.array([[1, 1, 1, 1], [1, -1, 1, -1], [1, -1, -1, 1], [1, 1, -1, -1]], float).T


def allocate_unharmful(alpha, eta, tau_eta, controller_failed=None):
    """The unharmful allocation (4,) in N: each thrust pattern's least-squares amplitude,
    clipped to the interval where its wrench moves every DOF it reaches from 0 towards
    the demand w = J^T tau_eta without passing it; patterns of a singular value <= 0.2 x
    the largest left out. In the configurations, or with a controller-side failure,
    allocate_at."""
    exact = alpha == ALPHA_HORIZONTAL or alpha == ALPHA_VERTICAL
    if exact or (controller_failed is not None and np.any(controller_failed)):
        return allocate_at(alpha, eta, tau_eta, controller_failed)
    w = jacobian(eta).T @ tau_eta
    wrenches = thrust_matrix(alpha) @ THRUST_PATTERNS
    norms = np.linalg.norm(wrenches, axis=0)
    f = np.zeros(4)
    for j in np.flatnonzero(norms > PINV_WEAK * norms.max()):
        g = wrenches[:, j]
        reached = np.abs(g) > PINV_ROUND_OFF * norms[j]
        ends = np.stack([np.minimum(w, 0.0), np.maximum(w, 0.0)])[:, reached] / g[reached]
        lo, hi = ends.min(axis=0).max(), ends.max(axis=0).min()
        f += np.clip(g @ w / norms[j] ** 2, lo, hi) * THRUST_PATTERNS[:, j]
    return f


def saturate_thrust(f, f_max=None):
    """Scale the whole command f (4,) by f_max / max|f_i| if max|f_i| > f_max (N)."""
    f = np.asarray(f, dtype=float)
    if f_max is None:
        return f
    peak = np.max(np.abs(f))
    if peak > f_max:
        return f * (f_max / peak)
    return f


def stability_condition(gains=None):
    """Paper eq. (18) per DOF (eta order), worst case D = 0: (6,) bool.

    Kd_i - Lambda_i M_i > 0 and Lambda_i Kp_i > 0.
    """
    g = resolve_gains(gains)
    return (g["Kd"] - g["Lambda"] * MASS > 0) & (g["Lambda"] * g["Kp"] > 0)


def resolve_gains(gains=None, controller="pdsmc"):
    """Gains dict in eta order: TABLE1 overridden by `gains`; P = 0 for 'pd'."""
    g = {k: v.copy() for k, v in TABLE1.items()}
    if gains is not None:
        for k, v in gains.items():
            if k not in g:
                raise KeyError(f"unknown gain {k!r}")
            g[k] = np.broadcast_to(np.asarray(v, dtype=float), (6,)).copy()
    if controller == "pd":
        g["P"] = np.zeros(6)
    elif controller != "pdsmc":
        raise ValueError(f"unknown controller {controller!r}")
    return g


# --------------------------------------------------------------------------
# Integration
# --------------------------------------------------------------------------

def rk4_step(f, x, t, h):
    """One classical RK4 step of x_dot = f(t, x); stage times t, t+h/2, t+h/2, t+h."""
    k1 = f(t, x)
    k2 = f(t + h / 2, x + h / 2 * k1)
    k3 = f(t + h / 2, x + h / 2 * k2)
    k4 = f(t + h, x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def plant_derivative(x, f_cmd, alpha, *, tau_thr=0.0, failed=None, r_g=None,
                     tau_dist=None, v_c=None, deadband=0.0):
    """Time derivative of the plant state x = [eta(6), nu(6), (f_act(4) if tau_thr > 0)].

    f_cmd: (4,) held thruster command (N); alpha: servo angle (rad) at this
    stage time.  Failed thrusters (bool mask) produce zero actual thrust; with
    a lag their actual-thrust state is driven towards 0.  A command below `deadband`
    (N) in magnitude gives no thrust.
    """
    eta, nu = x[:6], x[6:12]
    healthy = np.ones(4) if failed is None else (~np.asarray(failed, bool)).astype(float)
    target = np.where(np.abs(f_cmd) < deadband, 0.0, f_cmd) * healthy
    if tau_thr > 0.0:
        f_act = x[12:16]
        f_act_dot = (target - f_act) / tau_thr
    else:
        f_act = target
        f_act_dot = np.zeros(0)
    tau_body = thrust_matrix(alpha) @ f_act
    eta_dot = jacobian(eta) @ nu
    return np.concatenate([eta_dot,
                           nu_dot(eta, nu, tau_body, r_g, tau_dist, v_c),
                           f_act_dot])


def _whole_ratio(a, b, what):
    """round(a / b), checking that it is a whole number (tolerance 1e-9)."""
    ratio = a / b
    n = int(round(ratio))
    if abs(ratio - n) > 1e-9 or n < 1:
        raise ValueError(f"{what} must be a positive whole multiple ({a} / {b} = {ratio})")
    return n


def simulate_reference(eta0, eta_d, *, controller="pdsmc", tilt_duration=0.6,
                       t_end=60.0, control_period=0.01, step=0.001,
                       switching_function="sigmoid", f_max=None, tau_thr=0.0, thrust_deadband=0.0,
                       failed=None, r_g=None, tau_dist=None, v_c=None, gains=None,
                       policy="paper", gate=0.1, deadband=0.25, tilt_control=False,
                       controller_failed=None, max_tilt_error=np.deg2rad(5.0),
                       servo_tilt_duration=None, integral_rate=0.0, integral_limits=(20.0, 5.0),
                       restoring_ff=False, observer_bandwidth=0.0, model_r_g=None, continuous_tilt=False,
                       tilt_allocation="least-squares"):
    """Closed-loop simulation of the switching PD / PD-SMC, starting at rest.

    eta0, eta_d: (6,) initial and desired pose (m, rad).  controller: 'pdsmc' or
    'pd'.  tilt_duration T_tilt (s), t_end (s), control_period dt_c (s), RK4
    step h (s).  f_max (N): the controller's output limit (direction-keeping
    scaling, saturate_thrust).  failed: (4,) bools, thrusters the PLANT loses.

    Switching and output stage:
      policy 'paper' or 'rate-gate' (options gate, deadband; see policy_switches).
      tilt_control: while tilting, the law on all six DOFs allocated through
        B_w(alpha)^+ at the measured servo angle (weak singular values dropped);
        False: thrust off while tilting (the paper).
      tilt_allocation: 'least-squares' (allocate_at) or 'unharmful' (allocate_unharmful),
        while the servo moves with tilt_control.
      controller_failed: (4,) bools, thrusters the controller's allocator leaves
        out (zero columns of B_w); separate from the plant's `failed`.
      max_tilt_error (rad): the tilt gate: outside a tilt, thrust is zero while
        |alpha_meas - alpha_cfg| > max_tilt_error.
      servo_tilt_duration (s): the plant servo's time for a 90 deg move if it
        differs from the controller's T_tilt (None: the same).  A command while
        the servo still moves starts from the present angle, the move lasting
        servo_tilt_duration x |delta| / 90 deg.

    Disturbance rejection (docs/real-water.md), on the DOFs the law acts on:
      integral_rate (1/s): I_i += dt * integral_rate * Kp_i * e_i on the active
        configuration's DOFs while not tilting, clamped at integral_limits
        (N for x, y, z; N m for the angles), added to tau_eta; frozen otherwise.
      restoring_ff: add J^-T g(eta) of the controller's model (CG model_r_g).
      observer_bandwidth K (rad/s): generalised-momentum observer, p = M nu;
        z_0 = p_0, then z += dt (M nu_dot_model + d_hat) with the last tick's
        thrust at the last tick's measured angle, d_hat = K (p - z); the law adds
        J^-T (g(eta) - d_hat) (g of model_r_g).

    continuous_tilt: no configurations, no policy. The law (and terms; the integral only while the servo rests) on
      all six DOFs through B_w(alpha)^+ at the measured angle; whenever the servo is
      within 0.5 deg of its target, the grid angles k * 15 deg (k = 0..6) are scored by
      the residual |S (w - B_w P w)|, w = J^T tau_eta, S = 1 / (Kp ref) with roll and
      pitch x 5, each DOF x (1 + 2 max(0, d_i - 0.3)) (d: its dimensionless error); if
      the best scores below 0.8 x the target's, the target moves one step towards it
      (a partial move of T x 15 / 90). Thrust off while the servo is away from its
      target unless tilt_control; configuration reported: target >= 45 deg.

    Returns a dict of arrays, one row per control tick
    k = 0..N-1, N = round(t_end / dt_c):
        t (N,) s, eta (N,6), nu (N,6)  state at the tick before integrating it,
        alpha (N,) servo angle at the tick (rad), thrust (N,4) command over the
        tick after saturation (N), configuration (N,) int 0/1 (during a tilt
        the target one), tilting (N,) bool, dimless (N,6), tilt_mismatch (N,)
        bool (the tilt gate held the thrust at zero); and switches (int).
    """
    eta0 = np.asarray(eta0, dtype=float)
    eta_d = np.asarray(eta_d, dtype=float)
    g = resolve_gains(gains, controller)
    if switching_function not in SWITCHING_FUNCTIONS:
        raise ValueError(f"unknown switching function {switching_function!r}")
    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r}; choose one of {POLICIES}")
    dt_c, h = float(control_period), float(step)
    steps_per_tick = _whole_ratio(dt_c, h, "control_period / step")
    n_ticks = int(round(t_end / dt_c))
    T_tilt = float(tilt_duration)
    T_servo = T_tilt if servo_tilt_duration is None else float(servo_tilt_duration)
    tilt_ticks = math.ceil(T_tilt / dt_c - 1e-9) if T_tilt > 0 else 0
    lag = tau_thr is not None and tau_thr > 0.0
    plant_kw = dict(tau_thr=tau_thr if lag else 0.0, failed=failed, r_g=r_g,
                    tau_dist=tau_dist, v_c=v_c, deadband=thrust_deadband)
    all_dofs = np.ones(6, dtype=bool)
    # The allocator's exact-rank pseudo-inverses of the two configurations.
    config_pinv = [allocation_pinv(a, controller_failed) for a in ALPHA_OF_CONFIG]
    moving_allocation = {"least-squares": allocate_at, "unharmful": allocate_unharmful}[tilt_allocation]

    x = np.concatenate([eta0, np.zeros(6), np.zeros(4 if lag else 0)])
    terms = dict(integral_rate=integral_rate, integral_limits=integral_limits, restoring_ff=restoring_ff,
                 observer_bandwidth=observer_bandwidth, model_r_g=model_r_g)
    law_state = {"I": np.zeros(6), "z": np.zeros(6), "d_hat": np.zeros(6), "f": np.zeros(4), "alpha": 0.0,
                 "started": False}
    config = HORIZONTAL
    tilting = False
    resume_tick = 0
    switches = 0
    # Servo: last move's start tick, end points and duration; angle = tilt_angle(...).
    servo_k0, servo_a0, servo_a1, servo_T = 0, ALPHA_HORIZONTAL, ALPHA_HORIZONTAL, T_servo

    def servo_angle(k, offset):
        """Servo angle at time k*dt_c + offset (offset in s, within tick k)."""
        t_since = (k - servo_k0) * dt_c + offset
        if t_since >= servo_T:         # settled (same value tilt_angle returns)
            return servo_a1
        return tilt_angle(t_since, servo_T, servo_a0, servo_a1)

    out = {
        "t": np.arange(n_ticks) * dt_c,
        "eta": np.zeros((n_ticks, 6)),
        "nu": np.zeros((n_ticks, 6)),
        "alpha": np.zeros(n_ticks),
        "thrust": np.zeros((n_ticks, 4)),
        "configuration": np.zeros(n_ticks, dtype=int),
        "tilting": np.zeros(n_ticks, dtype=bool),
        "dimless": np.zeros((n_ticks, 6)),
        "tilt_mismatch": np.zeros(n_ticks, dtype=bool),
    }

    for k in range(n_ticks):
        eta, nu = x[:6].copy(), x[6:12].copy()
        e = tracking_error(eta, eta_d)
        e_dot = tracking_error_rate(eta, nu)
        d = dimensionless_error(e)
        if observer_bandwidth > 0.0:
            _observe(eta, nu, dt_c, law_state, observer_bandwidth, model_r_g)

        if continuous_tilt:
            alpha_meas = servo_angle(k, 0.0)
            tau_eta = control_law(e, e_dot, config, g, switching_function, active=all_dofs)
            grid_step = (np.pi / 2) / 6
            target = servo_a1
            resting = abs(alpha_meas - target) <= np.deg2rad(0.5)
            # the integral on all six DOFs while the servo rests, or (servos faster than
            # 2.5 s) while every error is below 0.3
            integrating = resting or (T_tilt < 2.5 and d.max() < 0.3)
            tau_eta = tau_eta + _terms_force(eta, e, all_dofs, all_dofs & integrating, dt_c, g, law_state, **terms)
            if resting:
                angle = lambda i: np.pi / 2 if i == 6 else i * grid_step  # noqa: E731
                here = int(round(target / grid_step))
                w = jacobian(eta).T @ tau_eta
                urgency = 1.0 + 2.0 * np.maximum(d - 0.3, 0.0)  # the further off, the heavier
                scale = g["Kp"] * DIMLESS_REF / (np.array([1, 1, 1, 5.0, 5.0, 1]) * urgency)
                score = [np.linalg.norm((w - working_thrust_matrix(angle(i), controller_failed)
                                         @ (allocation_pinv(angle(i), controller_failed) @ w)) / scale)
                         for i in range(7)]
                best = min(range(7), key=lambda i: (score[i], i != here))
                if best != here and score[best] < 0.8 * score[here]:
                    new = angle(here + (1 if best > here else -1))
                    servo_a0, servo_a1, servo_k0 = alpha_meas, new, k
                    servo_T = T_servo * abs(new - alpha_meas) / (np.pi / 2)
                    switches += 1
            tilting = abs(alpha_meas - servo_a1) > np.deg2rad(0.5)
            config = VERTICAL if int(round(servo_a1 / grid_step)) * 2 >= 6 else HORIZONTAL
            f_cmd = np.zeros(4) if tilting and not tilt_control else saturate_thrust(
                (moving_allocation if tilting else allocate_at)(alpha_meas, eta, tau_eta, controller_failed), f_max)
            law_state["f"], law_state["alpha"] = f_cmd, alpha_meas
            out["eta"][k], out["nu"][k], out["alpha"][k], out["thrust"][k] = eta, nu, alpha_meas, f_cmd
            out["configuration"][k], out["tilting"][k], out["dimless"][k] = config, tilting, d

            def rhs_c(offset, xs, k=k, f_cmd=f_cmd):
                return plant_derivative(xs, f_cmd, servo_angle(k, offset), **plant_kw)

            for j in range(steps_per_tick):
                x = rk4_step(rhs_c, x, j * h, h)
            continue

        # Switching logic.
        if tilting and k >= resume_tick:
            tilting = False                      # tilt over, config already the new one
        if not tilting and policy_switches(policy, config, d, e_dot, T_tilt, gate, deadband):
            wanted = 1 - config
            # The servo is commanded at this tick, from where it is now.
            present = servo_angle(k, 0.0)
            settled = (k - servo_k0) * dt_c >= servo_T
            servo_a0, servo_a1 = present, ALPHA_OF_CONFIG[wanted]
            servo_T = T_servo if settled else T_servo * abs(servo_a1 - present) / (np.pi / 2)
            servo_k0 = k
            config = wanted
            switches += 1
            if tilt_ticks > 0:
                tilting = True
                resume_tick = k + tilt_ticks

        # The measured (true) servo angle at the tick.  For a servo that needs time
        # to move, a command at this tick leaves it where it was; an instantaneous
        # servo (T_servo = 0) is already at its target.
        alpha_meas = servo_angle(k, 0.0)
        alpha_cfg = ALPHA_OF_CONFIG[config]

        # Control law and allocation.
        if not tilting:
            tau_eta = control_law(e, e_dot, config, g, switching_function)
            active = ACTIVE_DOFS[config]
            tau_eta = tau_eta + _terms_force(eta, e, active, active, dt_c, g, law_state, **terms)
            f_cmd = config_pinv[config] @ (jacobian(eta).T @ tau_eta)
        elif tilt_control:
            tau_eta = control_law(e, e_dot, config, g, switching_function, active=all_dofs)
            tau_eta = tau_eta + _terms_force(eta, e, all_dofs, ~all_dofs, dt_c, g, law_state, **terms)
            f_cmd = moving_allocation(alpha_meas, eta, tau_eta, controller_failed)
        else:
            f_cmd = np.zeros(4)
        # Output stage: the thrust limit, then the tilt gate.
        f_cmd = saturate_thrust(f_cmd, f_max)
        mismatch = not tilting and not abs(alpha_meas - alpha_cfg) <= max_tilt_error
        if mismatch:
            f_cmd = np.zeros(4)

        law_state["f"], law_state["alpha"] = f_cmd, alpha_meas  # what the observer sees next tick
        out["eta"][k] = eta
        out["nu"][k] = nu
        out["alpha"][k] = alpha_meas
        out["thrust"][k] = f_cmd
        out["configuration"][k] = config
        out["tilting"][k] = tilting
        out["dimless"][k] = d
        out["tilt_mismatch"][k] = mismatch

        # Plant integration over the tick, command held (zero-order hold).
        # The RK4 "time" is the offset within tick k (j*h + stage offset), so the
        # servo sees k*dt_c + j*h + {0, h/2, h/2, h} without summing floats.
        def rhs(offset, xs, k=k, f_cmd=f_cmd):
            return plant_derivative(xs, f_cmd, servo_angle(k, offset), **plant_kw)

        for j in range(steps_per_tick):
            x = rk4_step(rhs, x, j * h, h)

    out["switches"] = switches
    return out


def _terms_force(eta, e, active, integrating, dt_c, g, state, *, integral_rate, integral_limits, restoring_ff,
                 observer_bandwidth, model_r_g):
    """The disturbance-rejection terms' tau_eta (6,) on `active` DOFs; updates state["I"] on `integrating`."""
    tau = np.zeros(6)
    if integral_rate > 0.0:
        limits = np.array([integral_limits[0]] * 3 + [integral_limits[1]] * 3)
        i = np.asarray(integrating, dtype=bool)
        state["I"][i] = np.clip(state["I"][i] + dt_c * integral_rate * g["Kp"][i] * e[i], -limits[i], limits[i])
        tau[active] += state["I"][active]
    if restoring_ff or observer_bandwidth > 0.0:
        w = restoring(eta, model_r_g)
        if observer_bandwidth > 0.0:
            w = w - state["d_hat"]
        tau[active] += np.linalg.solve(jacobian(eta).T, w)[active]
    return tau


def _observe(eta, nu, dt_c, state, observer_bandwidth, model_r_g):
    """One observer update from the last tick's thrust (state["f"]) at its angle (state["alpha"])."""
    p = MASS * nu
    if not state["started"]:
        state["z"], state["started"] = p.copy(), True
        return
    modelled = MASS * nu_dot(eta, nu, thrust_matrix(state["alpha"]) @ state["f"], r_g=model_r_g)
    state["z"] = state["z"] + dt_c * (modelled + state["d_hat"])
    state["d_hat"] = observer_bandwidth * (p - state["z"])
