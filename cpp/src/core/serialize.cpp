// The one description of every parameter struct: key, unit and meaning of each field.
// Files are read and written from these visits, and docs/parameters.md is generated
// from them (`tturt config reference`). Units are SI, angles in radians.
#include "tturt/serialize.hpp"

#include <cctype>
#include <stdexcept>

#include "tturt/controller.hpp"
#include "tturt/law.hpp"
#include "tturt/names.hpp"
#include "tturt/plant.hpp"
#include "tturt/policy.hpp"
#include "tturt/scenario.hpp"
#include "tturt/simulator.hpp"
#include "tturt/thrusters.hpp"
#include "tturt/tilt_servo.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {

namespace names {

const std::vector<EnumName>& ControlLaws() {
  static const std::vector<EnumName> kNames = [] {
    std::vector<EnumName> out;
    for (const LawInfo& info : Laws()) out.push_back({info.name, static_cast<int>(info.kind)});
    return out;
  }();
  return kNames;
}

const std::vector<EnumName>& SwitchingFunctions() {
  static const std::vector<EnumName> kNames = {{"sigmoid", static_cast<int>(SwitchingFunction::kSigmoid)},
                                               {"sign", static_cast<int>(SwitchingFunction::kSign)},
                                               {"saturation", static_cast<int>(SwitchingFunction::kSaturation)}};
  return kNames;
}

const std::vector<EnumName>& TiltAllocations() {
  static const std::vector<EnumName> kNames = {{"least-squares", static_cast<int>(TiltAllocation::kLeastSquares)},
                                               {"unharmful", static_cast<int>(TiltAllocation::kUnharmful)}};
  return kNames;
}

const std::vector<EnumName>& SwitchingPolicyNames() {
  static const std::vector<EnumName> kNames = [] {
    std::vector<EnumName> out;
    for (const PolicyInfo& info : SwitchingPolicies()) out.push_back({info.name, static_cast<int>(info.kind)});
    return out;
  }();
  return kNames;
}

void CheckChannel(const std::string& field, const std::string& name) {
  const auto fail = [&](const std::string& why) {
    std::string shown;
    for (const char c : name) {  // printable, whatever it holds (a NUL, a newline)
      const auto u = static_cast<unsigned char>(c);
      if (u >= 0x20 && u < 0x7f) {
        shown += c;
      } else {
        static const char* kHex = "0123456789abcdef";
        shown += std::string("\\x") + kHex[u >> 4] + kHex[u & 15];
      }
    }
    throw std::invalid_argument(field + ": " + why + ", got \"" + shown + "\"");
  };
  if (name.empty()) fail("a channel name must not be empty");
  if (name.size() > kMaxChannelLength)
    fail("a channel name is at most " + std::to_string(kMaxChannelLength) + " characters (LCM's limit), this one " +
         std::to_string(name.size()));
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (!(std::isalnum(u) || c == '_' || c == '-' || c == '/'))
      fail(std::string("a channel name holds only ") + kChannelCharacters +
           " (LCM subscribes by regular expression)");
  }
}

}  // namespace names

void VehicleParams::Serialize(Archive* a) {
  a->Visit({"mass", "kg, kg, kg, kg m^2, kg m^2, kg m^2", "diagonal of M = M_RB + M_A, rigid body plus added mass"},
           &mass);
  a->Visit({"quadratic_damping", "kg/m, kg/m, kg/m, kg m^2, kg m^2, kg m^2",
            "D(nu) = diag(d_i |nu_i|): quadratic damping coefficients"},
           &quadratic_damping);
  a->Visit({"width", "m", "W, distance between the thruster rows across the body (B(alpha))"}, &width);
  a->Visit({"length", "m", "L, distance between the thruster rows along the body (B(alpha))"}, &length);
  a->Visit({"dry_mass", "kg", "dry mass m: its weight m g equals the buoyancy (neutrally buoyant)"}, &dry_mass);
  a->Visit({"gravity", "m/s^2", "g"}, &gravity);
  a->Visit({"cg_offset", "m, m, m",
            "r_g, centre of gravity below/beside the centre of buoyancy (body frame); 0: g(eta) = 0"},
           &cg_offset);
  a->Visit({"thrusters", "",
            "its thrusters' rating: what water \"realistic\" and \"real-thrusters\" and the daemon's limit take "
            "(a simulation's plant is ideal unless told)"},
           &thrusters);
}

void Disturbance::Serialize(Archive* a) {
  a->Visit({"body_wrench", "N, N, N, N m, N m, N m", "constant body-frame force and moment added to the thrust"},
           &body_wrench);
  a->Visit({"current_ned", "m/s, m/s, m/s", "irrotational ocean current, earth frame (NED): its mean with a variation"},
           &current_ned);
  a->Visit({"variation", "", "Gauss-Markov variation of the current's horizontal speed and direction (none: constant)"},
           &variation);
}

void CurrentVariation::Serialize(Archive* a) {
  a->Visit({"speed_std", "m/s", "stationary standard deviation of the speed about its mean"}, &speed_std);
  a->Visit({"speed_time_constant", "s", "correlation time of the speed"}, &speed_time_constant);
  a->Visit({"direction_std", "rad", "stationary standard deviation of the heading about its mean"}, &direction_std);
  a->Visit({"direction_time_constant", "s", "correlation time of the heading"}, &direction_time_constant);
  a->Visit({"seed", "", "seed of the variation's draws"}, &seed);
}

void ThrusterRating::Serialize(Archive* a) {
  a->Visit({"max_thrust", "N", "per-thruster limit, commands scaled keeping direction (.inf: ideal)"}, &max_thrust);
  a->Visit({"time_constant", "s", "first-order thrust lag (0: none)"}, &time_constant);
  a->Visit({"deadband", "N", "a command below this in magnitude gives no thrust (0: none)"}, &deadband);
}

void ThrusterParams::Serialize(Archive* a) {
  ThrusterRating::Serialize(a);
  a->Visit({"failed", "", "thrusters giving no thrust: indices 0..3, [] for none"}, &failed);
}

void TiltServoParams::Serialize(Archive* a) {
  a->Visit({"tilt_duration", "s", "T_tilt of the servo, a full 90 deg move (0: instant)"}, &tilt_duration);
  a->Visit({"accel_fraction", "", "share of a move spent accelerating (and decelerating), in (0, 0.5]"},
           &accel_fraction);
}

void PlantParams::Serialize(Archive* a) {
  a->Visit({"thrusters", "", "the thrusters"}, &thrusters);
  a->Visit({"servo", "", "the tilt servo turning all four thrusters"}, &servo);
  a->Visit({"disturbance", "", "what pushes the vehicle besides its thrusters"}, &disturbance);
  a->Visit({"restrict_xy_in_vertical", "",
            "the paper's simplification: x, y frozen while the thrusters are commanded vertical"},
           &restrict_xy_in_vertical);
}

void Gains::Serialize(Archive* a) {
  a->Visit({"kp", "N/m, N/m, N/m, N m/rad, N m/rad, N m/rad", "Kp, proportional"}, &kp);
  a->Visit({"kd", "N s/m, N s/m, N s/m, N m s/rad, N m s/rad, N m s/rad",
            "Kd, derivative; kd - lambda M > 0 per DOF (eq. 18)"},
           &kd);
  a->Visit({"p", "N, N, N, N m, N m, N m", "P, amplitude of the sliding term"}, &p);
  a->Visit({"lambda", "1/s", "Lambda, sliding surface s = e_dot + Lambda e"}, &lambda);
  a->Visit({"a", "s/m, s/m, s/m, s/rad, s/rad, s/rad", "slope of the switching function"}, &this->a);
}

void LawTerms::Serialize(Archive* a) {
  a->Visit({"integral_rate", "1/s", "integral action: Ki = integral_rate * Kp per DOF, only on the actuated DOFs "
                                    "outside tilts (0: none)"},
           &integral_rate);
  a->Visit({"integral_force_limit", "N", "anti-windup clamp of the x, y, z integrals"}, &integral_force_limit);
  a->Visit({"integral_moment_limit", "N m", "anti-windup clamp of the roll, pitch, yaw integrals"},
           &integral_moment_limit);
  a->Visit({"restoring", "", "feed forward the restoring force g(eta) of the controller's model (its cg_offset)"},
           &restoring);
  a->Visit({"observer_bandwidth", "rad/s",
            "disturbance observer: estimate the body-frame disturbance wrench and feed it forward on the actuated "
            "DOFs, g(eta) with it (0: off)"},
           &observer_bandwidth);
}

void ControllerParams::Serialize(Archive* a) {
  a->VisitEnum({"law", "", "control law"}, &law, names::ControlLaws());
  a->VisitEnum({"switching_function", "", "phi(s) of the sliding term (sigmoid: the paper's eq. 15)"},
               &switching_function, names::SwitchingFunctions());
  a->Visit({"tilt_duration", "s", "T_tilt the controller waits for at each tilt (thrust off)"}, &tilt_duration);
  a->Visit({"position_reference", "m", "position error of dimensionless error 1"}, &position_reference);
  a->Visit({"angle_reference", "rad", "angle error of dimensionless error 1"}, &angle_reference);
  a->Visit({"policy", "", "when to change configuration: `name` and that policy's options"}, &policy);
  a->Visit({"tilt_control", "",
            "control while tilting through B(alpha)^+ at the measured angle (thrusters that may thrust while "
            "rotating); false: thrust off while tilting (the paper)"},
           &tilt_control);
  a->VisitEnum({"tilt_allocation", "",
                "with tilt_control, the allocation while the servo moves: least-squares (B(alpha)^+) or unharmful "
                "(each thrust pattern limited so that it pushes no DOF against the law's demand or past it)"},
               &tilt_allocation, names::TiltAllocations());
  a->Visit({"continuous_tilt", "",
            "no configurations, no policy: whenever the servo rests it steps 15 deg towards the angle that best "
            "makes the six-DOF wrench; the law acts through B(alpha)^+ at the measured angle (thrust off while "
            "it moves unless tilt_control)"},
           &continuous_tilt);
  a->Visit({"failed_thrusters", "", "thrusters the allocator leaves out: indices 0..3; at least two must work"},
           &failed_thrusters);
  a->Visit({"max_thrust", "N", "output stage: per-thruster limit, larger commands scaled keeping direction"},
           &max_thrust);
  a->Visit({"max_tilt_error", "rad",
            "output stage, tilt gate: thrust only while the measured tilt is this close to the configuration's"},
           &max_tilt_error);
  a->Visit({"gains", "", "per-DOF gains, eta order [x, y, z, roll, pitch, yaw]"}, &gains);
  a->Visit({"law_terms", "", "the law's disturbance rejection: integral, restoring force, observer (all off: the "
                             "paper's law)"},
           &law_terms);
}

void SensorNoise::Serialize(Archive* a) {
  a->Visit({"eta_std", "m, m, m, rad, rad, rad", "standard deviation of the Gaussian noise on the measured pose"},
           &eta_std);
  a->Visit({"nu_std", "m/s, m/s, m/s, rad/s, rad/s, rad/s", "standard deviation of the noise on the velocity"},
           &nu_std);
  a->Visit({"seed", "", "seed of the noise generator"}, &seed);
}

void SimulationParams::Serialize(Archive* a) {
  a->Visit({"t_end", "s", "length of the run, a whole number of control periods"}, &t_end);
  a->Visit({"step", "s", "RK4 step of the plant; divides the control period"}, &step);
  a->Visit({"noise", "", "measurement noise seen by the controller (not by the plant)"}, &noise);
  a->Visit({"convergence_window", "s", "converged: every dimensionless error below allowable_dimless over this"},
           &convergence_window);
  a->Visit({"allowable_dimless", "", "the dimensionless error a converged run stays below"}, &allowable_dimless);
  a->Visit({"record_every", "", "keep every Nth control tick's row (0: the metrics only)"}, &record_every);
}

void ModelError::Serialize(Archive* a) {
  a->Visit({"mass", "", "factors on the plant's M diagonal (the controller keeps the nominal)"}, &mass);
  a->Visit({"damping", "", "factors on the plant's quadratic damping"}, &damping);
}

void Scenario::Serialize(Archive* a) {
  a->Visit({"vehicle", "", "the vehicle: the controller's model, and the plant's before model_error"}, &vehicle);
  a->Visit({"model_error", "", "how the simulated vehicle differs from the controller's model"}, &model_error);
  a->Visit({"plant", "", "the simulated vehicle's thrusters, servo and disturbances"}, &plant);
  a->Visit({"controller", "", "the switching controller (or a preset's name; or preset: NAME and keys over it)"},
           &controller);
  a->Visit({"eta0", "m, m, m, rad, rad, rad", "start pose at rest [x, y, z, roll, pitch, yaw], earth frame (NED)"},
           &eta0);
  a->Visit({"eta_d", "m, m, m, rad, rad, rad", "set point"}, &eta_d);
  a->Visit({"control_period", "s", "control period (the daemons: 1 / loop.rate)"}, &controller.control_period);
  a->Visit({"simulation", "", "how the closed loop is simulated and judged"}, &simulation);
  a->Visit({"sensors", "", "tturt-sim's state messages (tturt simulate senses at every control tick)"}, &sensors);
}

void SensorParams::Serialize(Archive* a) {
  a->Visit({"rate", "Hz", "state messages per second; the RK4 step divides their period"}, &rate);
  a->Visit({"delay", "s", "transport delay of the state messages"}, &delay);
  a->Visit({"command_timeout", "s", "without a thrust command for this long the thrust falls to zero"},
           &command_timeout);
  a->Visit({"faults", "", "faults injected into the state messages (seeded), for tests of the link"}, &faults);
}

void LinkFaults::Serialize(Archive* a) {
  a->Visit({"loss", "", "probability that a state message is lost"}, &loss);
  a->Visit({"burst", "", "probability that a burst of burst_length lost messages starts"}, &burst);
  a->Visit({"burst_length", "", "messages lost in a burst"}, &burst_length);
  a->Visit({"duplicate", "", "probability that a message is sent twice"}, &duplicate);
  a->Visit({"reorder", "", "probability that a message is overtaken by the next one"}, &reorder);
  a->Visit({"seed", "", "seed of the fault generator"}, &seed);
}

}  // namespace tturt
