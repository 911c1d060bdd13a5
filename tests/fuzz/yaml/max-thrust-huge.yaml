controller:
  max_thrust: 1e308
