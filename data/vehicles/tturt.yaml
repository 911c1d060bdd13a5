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
