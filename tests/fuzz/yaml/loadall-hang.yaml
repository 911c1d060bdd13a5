, 0, 0.3, 0, 0, 0]
plant:
  se0, 0, 0,0, 0, 0]
eta_d: [0, 0, 0.3, 0, 0, 0]
plant:
  se0, 0, 0, 0ilt_duraon: 0ilt_duraon: 0.6
