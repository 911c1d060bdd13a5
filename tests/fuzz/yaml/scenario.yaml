eta0: [0, 0, 0, 0, 0, 0]
eta_d: [0, 0, 0.3, 0, 0, 0]
plant:
  servo:
    tilt_duration: 0.6
