# tturt-long: an example of a second vehicle, a stretched TTURT (not a real one): hull
# 0.9 m x 0.36 m between the thruster rows, rigid-body and added mass 15 % (translation)
# and 20 % (rotation) above TTURT's, damping 20 % above. Table 1's gains satisfy eq. 18
# for it. Run it with --vehicle tturt-long, or `vehicle: tturt-long` in a scenario.

# kg, kg, kg, kg m^2, kg m^2, kg m^2: diagonal of M = M_RB + M_A, rigid body plus added mass
mass: [110.7, 153, 193.9, 5.36, 11.1, 9.72]
# kg/m, kg/m, kg/m, kg m^2, kg m^2, kg m^2: D(nu) = diag(d_i |nu_i|): quadratic damping coefficients
quadratic_damping: [41.5, 125.3, 175.8, 0.82, 6.41, 3.68]
# m: W, distance between the thruster rows across the body (B(alpha))
width: 0.36
# m: L, distance between the thruster rows along the body (B(alpha))
length: 0.9
# kg: dry mass m: its weight m g equals the buoyancy (neutrally buoyant)
dry_mass: 65.7
# m/s^2: g
gravity: 9.81
# m, m, m: r_g, centre of gravity below/beside the centre of buoyancy (body frame); 0: g(eta) = 0
cg_offset: [0, 0, 0]
# Its thrusters' rating (assumed: TTURT's thrusters, with a small deadband).
thrusters:
  # N: per-thruster limit, commands scaled keeping direction (.inf: ideal)
  max_thrust: 60
  # s: first-order thrust lag (0: none)
  time_constant: 0.15
  # N: a command below this in magnitude gives no thrust (0: none)
  deadband: 0.5
