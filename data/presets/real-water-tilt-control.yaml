# Controller preset for real water on thrusters that may thrust while they rotate:
# `preset: real-water-tilt-control`. Continuous tilt: no configurations, the servo angle is
# a slow actuator stepped towards the angle whose B(alpha) best makes the six-DOF wrench
# (on slow servos towards the best of the angles rolled out), the law acting on all six
# DOFs through B(alpha)^+; the observer holds the current and the restoring moments.
# docs/real-water.md has what it achieves.
law: pdsmc
switching_function: sigmoid
policy:
  # with continuous tilt: the servo planner, on tilts of 2.5 s and longer. While the servo
  # rests its grid angles are rolled out over T_tilt + 3 s every 0.2 s and the best is
  # stepped to; on faster servos the greedy rule alone (measured: 6 -> 28 of 30
  # still-water random starts converge at 4 s tilts, docs/real-water.md)
  name: predictive
  rollout_step: 0.02
  period: 0.2
tilt_control: true
continuous_tilt: true
law_terms:
  observer_bandwidth: 1
  # 1/s, Ki = 0.5 Kp on all six DOFs while the servo rests (and, on servos faster than
  # 2.5 s, while it moves with every error below 0.3 references): the observer's first-order
  # estimate lags a varying trim, and leaves 1.3-1.8 cm and 1.5-1.6 deg of steady offset
  # alone; with the integral 0.3-0.4 cm and 0.1-0.2 deg (0.6 s tilts, docs/real-water.md)
  integral_rate: 0.5
# Bandwidth gains for 60 N thrusters with a 0.15 s lag: Kp = M w^2 and Kd = 2 zeta M w per
# DOF (M the model's diagonal), w = 1 rad/s on x, y, z and 2 rad/s on roll, pitch, yaw,
# zeta = 0.9; the sliding term is Table 1's. Table 1's roll (5.2 N m/rad, zeta 0.33) and
# yaw (Kd / Kp = 5.3 s) are too slow to hold a hull against a current.
gains:
  kp: [96.3, 133.04, 168.57, 17.88, 37.04, 32.4]
  kd: [173.34, 239.472, 303.426, 16.092, 33.336, 29.16]
  p: [41.63, 40.94, 58.45, 2.78, 3.62, 7.91]
  lambda: [0.95, 0.95, 0.44, 0.47, 0.3, 0.94]
  a: [15.49, 13.28, 1.87, 5.49, 3.04, 1.95]
