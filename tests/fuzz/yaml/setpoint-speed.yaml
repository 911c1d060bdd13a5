limits:
  setpoint_speed: 500
