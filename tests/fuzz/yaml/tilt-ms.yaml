controller:
  tilt_duration: 0.0006
