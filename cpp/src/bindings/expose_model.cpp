// tturt._core: the vehicle, the tilt servo and the thrusters.
#include "core_util.hpp"

namespace py = pybind11;
using namespace tturt;
using namespace tturt::bind;

void ExposeModel(py::module_& m) {
  // --- vehicle --------------------------------------------------------------
  py::class_<ThrusterRating>(m, "ThrusterRating", "What a thruster can do: limit, lag, deadband (ideal by default).")
      .def(py::init<>())
      .def(py::init<const ThrusterRating&>(), py::arg("other"), "A copy.")
      .def_readwrite("max_thrust", &ThrusterRating::max_thrust, "f_max per thruster, N (inf: none)")
      .def_readwrite("time_constant", &ThrusterRating::time_constant, "first-order lag, s (0: none)")
      .def_readwrite("deadband", &ThrusterRating::deadband, "N: a smaller |command| gives no thrust (0: none)")
      .def("validate", &ThrusterRating::Validate, "Raises ValueError naming the first bad field.");
  py::class_<VehicleParams>(m, "VehicleParams", "Vehicle parameters (docs/model.md defaults, SI units).")
      .def(py::init<>())
      .def_readwrite("mass", &VehicleParams::mass, "diag(M), kg and kg m^2 (A.2)")
      .def_readwrite("quadratic_damping", &VehicleParams::quadratic_damping, "D(nu) = diag(d_i |nu_i|) (A.4)")
      .def_readwrite("width", &VehicleParams::width, "W, m")
      .def_readwrite("length", &VehicleParams::length, "L, m")
      .def_readwrite("dry_mass", &VehicleParams::dry_mass, "kg")
      .def_readwrite("gravity", &VehicleParams::gravity, "m/s^2")
      .def_readwrite("cg_offset", &VehicleParams::cg_offset, "r_g, CG relative to CB, body frame, m")
      .def_readwrite("thrusters", &VehicleParams::thrusters,
                     "ThrusterRating of its thrusters (real water and the daemons take it; a simulation's plant is "
                     "ideal unless told)")
      .def("validate", &VehicleParams::Validate, "Raises ValueError naming the first bad field.");
  py::class_<CurrentVariation>(m, "CurrentVariation", "Gauss-Markov variation of the current's speed and heading.")
      .def(py::init<>())
      .def(py::init<const CurrentVariation&>(), py::arg("other"), "A copy.")
      .def_readwrite("speed_std", &CurrentVariation::speed_std, "m/s, stationary std of the speed")
      .def_readwrite("speed_time_constant", &CurrentVariation::speed_time_constant, "s")
      .def_readwrite("direction_std", &CurrentVariation::direction_std, "rad, stationary std of the heading")
      .def_readwrite("direction_time_constant", &CurrentVariation::direction_time_constant, "s")
      .def_readwrite("seed", &CurrentVariation::seed, "seed of the draws")
      .def("validate", &CurrentVariation::Validate, "Raises ValueError naming the first bad field.");
  py::class_<Disturbance>(m, "Disturbance", "Plant disturbance: body wrench and earth-frame current.")
      .def(py::init<>())
      .def_readwrite("body_wrench", &Disturbance::body_wrench, "N, N m, body frame")
      .def_readwrite("current_ned", &Disturbance::current_ned, "m/s, earth frame: the mean")
      .def_readwrite("variation", &Disturbance::variation, "CurrentVariation about current_ned")
      .def("validate", &Disturbance::Validate, "Raises ValueError naming the first bad field.");
  m.def("rotation", &Rotation, py::arg("eta"), "R_zyx(phi, theta, psi), body -> earth.");
  m.def("angular_transform", &AngularTransform, py::arg("eta"), "T(phi, theta): body rates -> Euler rates.");
  m.def("jacobian", &Jacobian, py::arg("eta"), "J(eta) = blockdiag(R, T).");
  m.def("eta_dot", py::overload_cast<const Vector6&, const Vector6&>(&EtaDot), py::arg("eta"), py::arg("nu"),
        "J(eta) nu.");
  m.def("thrust_matrix", &ThrustMatrix, py::arg("alpha"), py::arg("width") = 0.326, py::arg("length") = 0.755,
        "B(alpha), 6x4 (paper eq. 5).");
  m.def("coriolis_matrix", &CoriolisMatrix, py::arg("params"), py::arg("nu"), "C(nu) (A.3).");
  m.def("damping_matrix", &DampingMatrix, py::arg("params"), py::arg("nu"), "D(nu) (A.4).");
  m.def("restoring", &Restoring, py::arg("params"), py::arg("eta"), "g(eta) of the CG offset.");
  m.def("acceleration", &Acceleration, py::arg("params"), py::arg("disturbance"), py::arg("eta"), py::arg("nu"),
        py::arg("tau"), "nu_dot of the full 6-DOF model for body wrench tau.");
  m.def("kinetic_energy", &KineticEnergy, py::arg("params"), py::arg("nu"), "0.5 nu^T M nu, J.");

  // --- tilt servo -----------------------------------------------------------
  py::class_<TiltServoParams>(m, "TiltServoParams", "Trapezoidal tilt profile.")
      .def(py::init<>())
      .def_readwrite("tilt_duration", &TiltServoParams::tilt_duration, "T_tilt for 90 deg, s")
      .def_readwrite("accel_fraction", &TiltServoParams::accel_fraction, "accel (= decel) share of T_tilt")
      .def("validate", &TiltServoParams::Validate, "Raises ValueError naming the first bad field.");
  py::class_<TiltServoState>(m, "TiltServoState", "Where a tilt move started and where it goes.")
      .def(py::init<>())
      .def_readwrite("alpha_start", &TiltServoState::alpha_start, "rad, the angle the move starts from")
      .def_readwrite("alpha_end", &TiltServoState::alpha_end, "rad, the angle commanded")
      .def_readwrite("t_start", &TiltServoState::t_start, "s, when the move started");
  py::class_<TiltServo>(m, "TiltServo", "The servo's motion as a pure function of time.")
      .def(py::init<const TiltServoParams&>(), py::arg("params"))
      .def("command", &TiltServo::Command, py::arg("state"), py::arg("alpha_target"), py::arg("t"),
           "A new move from the angle at t to alpha_target; returns the new state.")
      .def("angle", &TiltServo::Angle, py::arg("state"), py::arg("t"), "rad at t")
      .def("rate", &TiltServo::Rate, py::arg("state"), py::arg("t"), "rad/s at t")
      .def("progress", &TiltServo::Progress, py::arg("state"), py::arg("t"), "0 to 1 over the move")
      .def("moving", &TiltServo::Moving, py::arg("state"), py::arg("t"), "True until the move ends")
      .def("move_duration", &TiltServo::MoveDuration, py::arg("delta"), "s for a move of delta rad")
      .def("peak_rate", &TiltServo::PeakRate, "rad/s at the middle of a 90 deg move")
      .def_property_readonly("params", &TiltServo::params, "its TiltServoParams");

  // --- thrusters ------------------------------------------------------------
  py::class_<ThrusterParams, ThrusterRating>(m, "ThrusterParams", "The plant's thrusters: a rating and failures.")
      .def(py::init<>())
      .def_readwrite("failed", &ThrusterParams::failed, "4 bools: failed thrusters give no thrust")
      .def("validate", &ThrusterParams::Validate, "Raises ValueError naming the first bad field.");
  m.def("saturate_thrust", &SaturateThrust, py::arg("f"), py::arg("max_thrust"),
        "Scales f so max|f_i| <= max_thrust, keeping its direction.");
  m.def("apply_deadband", &ApplyDeadband, py::arg("f"), py::arg("deadband"),
        "f with every |f_i| < deadband (N) set to zero.");
  m.def("apply_failures", &ApplyFailures, py::arg("params"), py::arg("thrust"), "thrust with the failed thrusters' forces zero.");
  m.def("thruster_flags", &ThrusterFlags, py::arg("name"), py::arg("indices"),
        "Thruster indices as four flags: whole numbers 0..3, each once (the one rule of files and Python);\n"
        "ValueError naming `name` otherwise.");
}
