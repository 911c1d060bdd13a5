# tturt-controller configuration (YAML, tturt-controller --config FILE). Every
# key is optional: a missing one keeps the built-in default. Units are SI, angles
# in radians. docs/parameters.md describes every key.

# the controller's model of the vehicle: a mapping, or a file (vehicles/tturt.yaml)
vehicle:
  # kg, kg, kg, kg m^2, kg m^2, kg m^2: diagonal of M = M_RB + M_A, rigid body plus added mass
  mass: [96.3, 133.04, 168.57, 4.47, 9.26, 8.1]
  # kg/m, kg/m, kg/m, kg m^2, kg m^2, kg m^2: D(nu) = diag(d_i |nu_i|): quadratic damping coefficients
  quadratic_damping: [34.55, 104.4, 146.5, 0.68, 5.34, 3.07]
  # m: W, distance between the thruster rows across the body (B(alpha))
  width: 0.326
  # m: L, distance between the thruster rows along the body (B(alpha))
  length: 0.755
  # kg: dry mass m: its weight m g equals the buoyancy (neutrally buoyant)
  dry_mass: 57.1
  # m/s^2: g
  gravity: 9.81
  # m, m, m: r_g, centre of gravity below/beside the centre of buoyancy (body frame); 0: g(eta) = 0
  cg_offset: [0, 0, 0]
  # its thrusters' rating: what water "realistic" and "real-thrusters" and the daemon's limit take (a simulation's plant is ideal unless told)
  thrusters:
    # N: per-thruster limit, commands scaled keeping direction (.inf: ideal)
    max_thrust: 60
    # s: first-order thrust lag (0: none)
    time_constant: 0.15
    # N: a command below this in magnitude gives no thrust (0: none)
    deadband: 0

# the switching controller (or a preset's name; or preset: NAME and keys over it)
controller:
  # control law (pd, pdsmc)
  law: pdsmc
  # phi(s) of the sliding term (sigmoid: the paper's eq. 15) (sigmoid, sign, saturation)
  switching_function: sigmoid
  # s: T_tilt the controller waits for at each tilt (thrust off)
  tilt_duration: 0.6
  # m: position error of dimensionless error 1
  position_reference: 0.1
  # rad: angle error of dimensionless error 1 (here 10 deg)
  angle_reference: 0.17453292519943295
  # when to change configuration: `name` and that policy's options
  policy:
    # one of paper, hysteresis, dwell, rate-gate, predictive: when the rate gate would leave, roll the controller's model forward along 'switch now' and 'stay, then the rate gate', and leave only if switching now is better (with continuous tilt on tilts of 2.5 s and longer: the servo planner, which uses horizon, period and rollout_step, not deadband, gate, stay, spread_ticks or danger)
    name: predictive
    # references: stay while the other half's largest dimensionless error is below this
    deadband: 0.4
    # references: do not leave while a DOF of this half would coast more than this during one tilt
    gate: 0.1
    # s: rollout length after one tilt (T_tilt + horizon)
    horizon: 3
    # s: time between evaluations
    period: 0.1
    # s: how long the 'stay' branch holds before the rate gate decides
    stay: 0.5
    # s: control period and RK4 step inside the rollouts
    rollout_step: 0.01
    # ticks: control ticks one evaluation is spread over (1: all in one tick)
    # (follows loop.rate while not set) spread_ticks: 1
    # references: leave horizontal, whatever else says, when a growing roll or pitch error projected over one tilt exceeds this (0: off)
    danger: 0
  # control while tilting through B(alpha)^+ at the measured angle (thrusters that may thrust while rotating); false: thrust off while tilting (the paper)
  tilt_control: false
  # with tilt_control, the allocation while the servo moves: least-squares (B(alpha)^+) or unharmful (each thrust pattern limited so that it pushes no DOF against the law's demand or past it) (least-squares, unharmful)
  tilt_allocation: least-squares
  # no configurations, no policy: whenever the servo rests it steps 15 deg towards the angle that best makes the six-DOF wrench; the law acts through B(alpha)^+ at the measured angle (thrust off while it moves unless tilt_control)
  continuous_tilt: false
  # thrusters the allocator leaves out: indices 0..3; at least two must work
  failed_thrusters: []
  # N: output stage: per-thruster limit, larger commands scaled keeping direction
  max_thrust: 60
  # rad: output stage, tilt gate: thrust only while the measured tilt is this close to the configuration's (here 5 deg)
  max_tilt_error: 0.08726646259971647
  # per-DOF gains, eta order [x, y, z, roll, pitch, yaw]
  gains:
    # N/m, N/m, N/m, N m/rad, N m/rad, N m/rad: Kp, proportional
    kp: [44.46, 150.35, 40.39, 5.16, 43.43, 11.4]
    # N s/m, N s/m, N s/m, N m s/rad, N m s/rad, N m s/rad: Kd, derivative; kd - lambda M > 0 per DOF (eq. 18)
    kd: [439.86, 996.01, 103.06, 3.14, 41.11, 60.85]
    # N, N, N, N m, N m, N m: P, amplitude of the sliding term
    p: [41.63, 40.94, 58.45, 2.78, 3.62, 7.91]
    # 1/s: Lambda, sliding surface s = e_dot + Lambda e
    lambda: [0.95, 0.95, 0.44, 0.47, 0.3, 0.94]
    # s/m, s/m, s/m, s/rad, s/rad, s/rad: slope of the switching function
    a: [15.49, 13.28, 1.87, 5.49, 3.04, 1.95]
  # the law's disturbance rejection: integral, restoring force, observer (all off: the paper's law)
  law_terms:
    # 1/s: integral action: Ki = integral_rate * Kp per DOF, only on the actuated DOFs outside tilts (0: none)
    integral_rate: 0
    # N: anti-windup clamp of the x, y, z integrals
    integral_force_limit: 20
    # N m: anti-windup clamp of the roll, pitch, yaw integrals
    integral_moment_limit: 5
    # feed forward the restoring force g(eta) of the controller's model (its cg_offset)
    restoring: false
    # rad/s: disturbance observer: estimate the body-frame disturbance wrench and feed it forward on the actuated DOFs, g(eta) with it (0: off)
    observer_bandwidth: 0

# the fixed-rate control loop
loop:
  # Hz: control loop rate, 1 to 2000; the control period is 1 / rate
  rate: 100
  # Hz: status messages, <= rate; 0: 10 Hz or the rate if lower
  status_rate: 0
  # try SCHED_FIFO scheduling at `priority` and mlockall
  realtime: true
  # SCHED_FIFO priority, 1 to 99
  priority: 50
  # us: sleep until this long before each deadline, then spin to it: less wake-up jitter for a core's time (0: sleep to the deadline); with tick_on_state, spin from this long before the next state is due
  spin_us: 0
  # tick as soon as each new state is accepted (latency: the compute time), not at the clock's deadlines; the clock ticks when no state has come for 1.5 periods. The states must come at the loop rate
  tick_on_state: false
  # pin the loop's thread to this core (-1: no pinning; LCM's thread is never pinned)
  cpu: -1

# LCM transport
lcm:
  # LCM provider URL (udpm://group:port?ttl=N; ttl=0 stays on this host)
  url: udpm://239.255.76.67:7667?ttl=0

# LCM channel names (non-empty, no whitespace)
channels:
  # vehicle state in (vehicle_state_t)
  state: TTURT_STATE
  # set point in (setpoint_t)
  setpoint: TTURT_SETPOINT
  # thrust commands out (thrust_command_t)
  thrust: TTURT_THRUST
  # controller status out (controller_status_t)
  status: TTURT_STATUS
  # the predictive policy's rollouts out (rollouts_t), with debug.publish_rollouts
  rollouts: TTURT_ROLLOUTS

# what the controller accepts
limits:
  # s: an older state means zero thrust from the next tick (at most 2)
  state_timeout: 0.1
  # the state's utime is this computer's monotonic clock: the measurement's age decides staleness (FAULT_STATE_DELAYED), states stamped ahead of now are refused; false: the arrival time decides
  state_clock_shared: true
  # s: with a shared clock: a state stamped further ahead of now is refused
  max_state_lead: 0.05
  # m: a state further from the fresh state in force than twice its speed over the time between them, plus this, is refused
  jump_position: 0.05
  # rad: the same for the angles (twice the body rate, plus this) (here 5 deg)
  jump_angle: 0.08726646259971647
  # m, m, m: set points outside the box [x, y, z] (earth frame, NED) are rejected
  workspace_min: [-10, -10, 0]
  # m, m, m: upper corner of the box, each > workspace_min
  workspace_max: [10, 10, 50]
  # rad: largest |roll|, |pitch| of a set point, in (0, 85 deg] (here 60 deg)
  max_setpoint_tilt: 1.0471975511965976
  # m: largest |x|, |y|, |z| of an accepted state
  max_state_distance: 1000
  # rad: largest |pitch| the switching controller takes, 10 to 85 deg (the Euler singularity is at 90); beyond, up to 90 deg, pitch alone is controlled back to 5 deg inside it; any roll and yaw (here 85 deg)
  max_state_tilt: 1.4835298641951802
  # m/s: largest |u|, |v|, |w| of an accepted state
  max_state_speed: 10
  # rad/s: largest |p|, |q|, |r| of an accepted state
  max_state_rate: 10
  # control ticks each thrust command is valid for: the thrusters stop this soon after the last one
  command_validity_ticks: 3
  # s: after a thrust command from another controller on the thrust channel, no thrust for this long
  second_controller_hold: 1
  # m/s: how fast the tracked set point may move towards the one received (at most 2; .inf: at once)
  setpoint_speed: 0.5
  # rad/s: the same for each angle (at most pi; .inf: at once)
  setpoint_turn_rate: 0.5235987755982988

# signed messages (HMAC-SHA256, after MAVLink 2): off without a key file
signing:
  # the shared secret key (64 hex digits, mode 600; `openssl rand -hex 32`), relative to this file; empty: messages are neither signed nor checked
  key_file: ""
  # 0 to 255: this sender's link; signatures are checked per (channel, link id)
  link_id: 0
  # s: a signed message whose timestamp is further than this from this host's wall clock is refused (the hosts' clocks must agree well within it)
  max_age: 0.5

# what the controller publishes for a viewer (tturt view --live)
debug:
  # publish each predictive evaluation's two rollouts and their costs on channels.rollouts (the predictive policy only); off, none are recorded
  publish_rollouts: false
