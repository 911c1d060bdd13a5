# TTURT, the vehicle of the paper (docs/model.md): the default of every tool.
# Read with `vehicle: tturt` in a scenario or a configuration, or --vehicle tturt.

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
# Its thrusters' rating: what `water: realistic` and `real-thrusters` and the daemons'
# limit take. A simulation's plant stays ideal unless told (the paper's scenarios are
# ideal thrusters). 60 N is TTURT's thrusters' limit; the 0.15 s lag is an assumed
# first-order lag, not a measured one.
thrusters:
  # N: per-thruster limit, commands scaled keeping direction (.inf: ideal)
  max_thrust: 60
  # s: first-order thrust lag (0: none)
  time_constant: 0.15
  # N: a command below this in magnitude gives no thrust (0: none)
  deadband: 0
