// tturt._core: thin pybind11 bindings of the C++ core. Names and arguments are the C++
// ones in snake_case; std::invalid_argument -> ValueError. Beyond wrapping, only loops of
// core functions over arrays (dimensionless_errors, tracking_errors) and pickling.
#include <cctype>
#include <cmath>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "tturt/allocator.hpp"
#include "tturt/names.hpp"
#include "tturt/scenario.hpp"
#include "tturt/yaml_io.hpp"
#include "bench/bare_rk4.hpp"
#include "bind_util.hpp"
#include "validate.hpp"
#include "tturt/controller.hpp"
#include "tturt/policy.hpp"
#include "tturt/plant.hpp"
#include "tturt/simulator.hpp"
#include "tturt/thrusters.hpp"
#include "tturt/tilt_servo.hpp"
#include "tturt/vehicle.hpp"

namespace py = pybind11;
using namespace tturt;

namespace {

// A struct as nested Python values (dicts, lists, numbers, strings): the same keys and
// values as its YAML (to_yaml), for JSON records and comparisons. Read back with
// from_yaml(json.dumps(...)): JSON is YAML.
class DictWriter final : public Archive {
 public:
  DictWriter() { stack_.push_back(py::dict()); }
  py::dict result() const { return stack_.front(); }

  void Visit(const FieldInfo& f, double* v) override { Set(f, py::float_(*v)); }
  void Visit(const FieldInfo& f, std::int64_t* v) override { Set(f, py::int_(*v)); }
  void Visit(const FieldInfo& f, std::uint64_t* v) override { Set(f, py::int_(*v)); }
  void Visit(const FieldInfo& f, int* v) override { Set(f, py::int_(*v)); }
  void Visit(const FieldInfo& f, bool* v) override { Set(f, py::bool_(*v)); }
  void Visit(const FieldInfo& f, std::string* v) override { Set(f, py::str(*v)); }
  void Visit(const FieldInfo& f, Vector3* v) override { Set(f, List(v->data(), 3)); }
  void Visit(const FieldInfo& f, Vector6* v) override { Set(f, List(v->data(), 6)); }
  void Visit(const FieldInfo& f, std::array<bool, 4>* v) override {
    py::list out;
    for (int i = 0; i < 4; ++i)
      if ((*v)[i]) out.append(i);
    Set(f, out);
  }
  void Visit(const FieldInfo& f, PolicyParams* v) override {
    py::dict out;
    const PolicyInfo& info = PolicyInfoOf(v->kind);
    out["name"] = info.name;
    for (const PolicyOption& o : info.options) out[o.name] = v->*(o.field);
    Set(f, out);
  }
  void VisitEnum(const FieldInfo& f, int* v, const std::vector<EnumName>& names) override {
    for (const EnumName& e : names)
      if (e.value == *v) Set(f, py::str(e.name));
  }

 protected:
  bool BeginStruct(const FieldInfo& f) override {
    py::dict child;
    Set(f, child);
    stack_.push_back(child);
    return true;
  }
  void EndStruct() override { stack_.pop_back(); }

 private:
  void Set(const FieldInfo& f, py::object value) { stack_.back()[f.name] = std::move(value); }
  static py::list List(const double* data, int size) {
    py::list out;
    for (int i = 0; i < size; ++i) out.append(data[i]);
    return out;
  }
  std::vector<py::dict> stack_;
};

// Python values in their shortest form for reprs: 5000 not 5000.0, 0.1, inf, [1, 2], {k: v}.
std::string Shortest(const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "True" : "False";
  if (py::isinstance<py::float_>(value)) {
    const double v = value.cast<double>();
    return std::isinf(v) ? (v > 0 ? "inf" : "-inf") : std::isnan(v) ? "nan" : detail::Num(v);
  }
  if (py::isinstance<py::list>(value)) {
    std::string out = "[";
    for (const py::handle item : value) out += (out.size() > 1 ? ", " : "") + Shortest(item);
    return out + "]";
  }
  if (py::isinstance<py::dict>(value)) {
    std::string out = "{";
    for (const auto& [k, v] : value.cast<py::dict>())
      out += (out.size() > 1 ? ", " : "") + k.cast<std::string>() + ": " + Shortest(v);
    return out + "}";
  }
  if (py::isinstance<py::str>(value)) return "'" + value.cast<std::string>() + "'";
  return py::str(value).cast<std::string>();
}

// The parameter file methods of a struct with Serialize: to_yaml, from_yaml, from_file,
// describe; with `complete` (Serialize covers every field) also ==, copy and pickle.
template <class T, class... Extra>
void AddFiles(py::class_<T, Extra...>& cls, bool complete) {
  cls.def("to_yaml", [](const T& v, const std::string& header) { return DumpYaml(v, header); },
          py::arg("header") = "", "Every field as YAML, with units and meanings as comments.")
      .def("to_dict", [](const T& v) {
        T copy = v;
        DictWriter writer;
        copy.Serialize(&writer);
        return writer.result();
      }, "Every field as nested dicts and lists, the keys of the YAML file.")
      .def("__repr__", [](py::object self) {
        std::string out = py::str(py::type::of(self).attr("__name__")).template cast<std::string>() + "(";
        bool first = true;
        for (const auto& [k, v] : self.attr("to_dict")().template cast<py::dict>()) {
          out += (first ? "" : ", ") + k.template cast<std::string>() + "=" + Shortest(v);
          first = false;
        }
        return out + ")";
      })
      .def_static("from_yaml",
                  [](const std::string& text, const std::string& source, const std::vector<std::string>& dirs,
                     const std::string& base_dir) {
                    T value{};
                    yaml_io::Read(text, source, [&](Archive* a) { value.Serialize(a); }, {dirs}, base_dir);
                    return value;
                  },
                  py::arg("text"), py::arg("source") = "<yaml>", py::arg("search_dirs") = std::vector<std::string>{},
                  py::arg("base_dir") = ".",
                  "Reads YAML over the defaults (not validated); ValueError naming source, line and field.")
      .def_static("from_file",
                  [](const std::string& path, const std::vector<std::string>& dirs) {
                    T value{};
                    yaml_io::ReadFile(path, [&](Archive* a) { value.Serialize(a); }, {dirs});
                    return value;
                  },
                  py::arg("path"), py::arg("search_dirs") = std::vector<std::string>{})
      .def_static("describe", [] {
        T value{};
        return bind::FieldDocRows(yaml_io::Describe([&](Archive* a) { value.Serialize(a); }));
      }, "The reference of every field: [{path, kind, default, unit, doc}].");
  if (!complete) return;
  cls.def("__eq__", [](const T& a, const py::object& other) {
        return py::isinstance<T>(other) && DumpYaml(a) == DumpYaml(other.cast<const T&>());
      }, py::arg("other"), py::is_operator())
      .def("__copy__", [](const T& v) { return T(v); })
      .def("__deepcopy__", [](const T& v, py::dict) { return T(v); }, py::arg("memo"))
      .def(py::pickle([](const T& v) { return DumpYaml(v); },
                      [](const std::string& text) {
                        T value{};
                        yaml_io::Read(text, "<pickle>", [&](Archive* a) { value.Serialize(a); });
                        return value;
                      }));
}

// Reads a pickled YAML text into `value` (its file's description).
template <class T>
void ReadPickled(const std::string& text, T& value) {
  yaml_io::Read(text, "<pickle>", [&](Archive* a) { value.Serialize(a); });
}

// ==, copy and pickle through one state function (a tuple of plain values).
template <class T, class... Extra, class Get, class Set>
void AddStateMethods(py::class_<T, Extra...>& cls, Get get, Set set) {
  cls.def("__eq__", [get](const T& a, const py::object& other) {
        return py::isinstance<T>(other) && get(a).equal(get(other.cast<const T&>()));
      }, py::arg("other"), py::is_operator())
      .def("__copy__", [](const T& v) { return T(v); })
      .def("__deepcopy__", [](const T& v, py::dict) { return T(v); }, py::arg("memo"))
      .def(py::pickle(get, set));
}

}  // namespace

namespace {

// A registry name as a Python enum value's: "rate-gate" -> "RATE_GATE".
std::string EnumValueName(const char* name) {
  std::string out(name);
  for (char& c : out) c = c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "TTURT C++ core: dynamics, tilt servo, thrusters, switching PD / PD-SMC, simulator";

  py::enum_<Configuration>(m, "Configuration", "Thruster configuration (alpha = 0 or 90 deg).")
      .value("HORIZONTAL", Configuration::kHorizontal)
      .value("VERTICAL", Configuration::kVertical);
  {  // The values from the registry (law.cpp): a law is added there, not here.
    py::enum_<ControlLaw> laws(m, "ControlLaw");
    for (const LawInfo& info : Laws()) laws.value(EnumValueName(info.name).c_str(), info.kind);
  }
  py::enum_<SwitchingFunction>(m, "SwitchingFunction", "Replaces sign(s) in the sliding term.")
      .value("SIGMOID", SwitchingFunction::kSigmoid)
      .value("SIGN", SwitchingFunction::kSign)
      .value("SATURATION", SwitchingFunction::kSaturation);
  m.def("configuration_angle", &ConfigurationAngle, py::arg("configuration"), "Tilt angle of a configuration, rad.");

  // --- vehicle --------------------------------------------------------------
  py::class_<VehicleParams>(m, "VehicleParams", "Vehicle parameters (docs/model.md defaults, SI units).")
      .def(py::init<>())
      .def_readwrite("mass", &VehicleParams::mass, "diag(M), kg and kg m^2 (A.2)")
      .def_readwrite("quadratic_damping", &VehicleParams::quadratic_damping, "D(nu) = diag(d_i |nu_i|) (A.4)")
      .def_readwrite("width", &VehicleParams::width, "W, m")
      .def_readwrite("length", &VehicleParams::length, "L, m")
      .def_readwrite("dry_mass", &VehicleParams::dry_mass, "kg")
      .def_readwrite("gravity", &VehicleParams::gravity, "m/s^2")
      .def_readwrite("cg_offset", &VehicleParams::cg_offset, "r_g, CG relative to CB, body frame, m")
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
  m.def("eta_dot", &EtaDot, py::arg("eta"), py::arg("nu"), "J(eta) nu.");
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
  py::class_<ThrusterParams>(m, "ThrusterParams", "Thruster limits, lag and failures.")
      .def(py::init<>())
      .def_readwrite("max_thrust", &ThrusterParams::max_thrust, "f_max per thruster, N (inf: none)")
      .def_readwrite("time_constant", &ThrusterParams::time_constant, "first-order lag, s (0: none)")
      .def_readwrite("failed", &ThrusterParams::failed, "4 bools: failed thrusters give no thrust")
      .def("validate", &ThrusterParams::Validate, "Raises ValueError naming the first bad field.");
  m.def("saturate_thrust", &SaturateThrust, py::arg("f"), py::arg("max_thrust"),
        "Scales f so max|f_i| <= max_thrust, keeping its direction.");
  m.def("apply_failures", &ApplyFailures, py::arg("params"), py::arg("thrust"), "thrust with the failed thrusters' forces zero.");

  // --- controller -----------------------------------------------------------
  py::class_<Gains>(m, "Gains", "Per-DOF gains in eta order [x, y, z, roll, pitch, yaw].")
      .def(py::init(&Gains::Table1), "Table 1 of the paper.")
      .def(py::init<const Gains&>(), py::arg("other"), "A copy.")
      .def_static("table1", &Gains::Table1)
      .def_readwrite("kp", &Gains::kp, "K_p per DOF, eta order")
      .def_readwrite("kd", &Gains::kd, "K_d per DOF, eta order")
      .def_readwrite("p", &Gains::p, "P, the sliding term's gain per DOF")
      .def_readwrite("lambda_", &Gains::lambda, "Lambda, the sliding surface's slope per DOF")
      .def_readwrite("a", &Gains::a, "a, the switching function's width per DOF");
  m.def("law_force",
        [](ControlLaw law, SwitchingFunction switching_function, const Gains& gains, const DofMask& active,
           const Vector6& e, const Vector6& e_dot) {
          LawParams params;
          params.law = law;
          params.switching_function = switching_function;
          params.gains = gains;
          return ControlForce(params, active, e, e_dot);
        },
        py::arg("law"), py::arg("switching_function"), py::arg("gains"), py::arg("active"), py::arg("e"),
        py::arg("e_dot"),
        "tau_eta of the PD / PD-SMC law (no terms) on the DOFs where `active` is nonzero, zero elsewhere: the\n"
        "controller's own law, for any gains (eq. 18 not checked: tuning explores beyond it).");
  py::class_<LawTerms>(m, "LawTerms", "The disturbance-rejection terms of a law (law.hpp); all off by default.")
      .def(py::init<>())
      .def(py::init<const LawTerms&>(), py::arg("other"), "A copy.")
      .def_readwrite("integral_rate", &LawTerms::integral_rate, "1/s: Ki = integral_rate * Kp (0: no integral)")
      .def_readwrite("integral_force_limit", &LawTerms::integral_force_limit, "N: clamp of the x, y, z integrals")
      .def_readwrite("integral_moment_limit", &LawTerms::integral_moment_limit, "N m: clamp of the angle integrals")
      .def_readwrite("restoring", &LawTerms::restoring, "feed forward g(eta) of the controller's model")
      .def_readwrite("observer_bandwidth", &LawTerms::observer_bandwidth, "rad/s: the disturbance observer's (0: off)")
      .def("validate", &LawTerms::Validate, "Raises ValueError naming the first bad field.");
  py::class_<LawState>(m, "LawState", "The law's memory: its integral and the disturbance observer.")
      .def(py::init<>())
      .def_readwrite("integral", &LawState::integral, "I, earth frame, N and N m")
      .def_readwrite("momentum", &LawState::momentum, "the observer's integral, body frame, N s and N m s")
      .def_readwrite("disturbance", &LawState::disturbance, "d_hat, the estimated body-frame disturbance wrench, N and N m")
      .def_readwrite("thrust", &LawState::thrust, "the last tick's command, N")
      .def_readwrite("alpha", &LawState::alpha, "rad, the tilt angle it acted at")
      .def_readwrite("started", &LawState::started, "the observer has a first measurement");
  m.def("laws", [] {
    py::list out;
    for (const LawInfo& info : Laws()) {
      py::list terms;
      for (const char* t : info.terms) terms.append(t);
      out.append(py::dict(py::arg("name") = info.name, py::arg("kind") = info.kind, py::arg("display") = info.display,
                          py::arg("doc") = info.doc, py::arg("sliding") = info.sliding, py::arg("terms") = terms));
    }
    return out;
  }, "The registry of control laws: [{name, kind, display, doc, sliding, terms}].");
  {  // The values from the registry (policy.cpp): a policy is added there, not here.
    py::enum_<SwitchingPolicy> policies(m, "SwitchingPolicy", "When to leave a configuration (policy.hpp).");
    for (const PolicyInfo& info : SwitchingPolicies()) policies.value(EnumValueName(info.name).c_str(), info.kind);
  }
  py::class_<PolicyParams>(m, "PolicyParams", "A switching policy and its options (set them with set_option).")
      .def(py::init<>())
      .def(py::init<const PolicyParams&>(), py::arg("other"), "A copy.")
      .def_readwrite("kind", &PolicyParams::kind, "the SwitchingPolicy (its options: option(), set_option())")
      .def("set_option", &SetPolicyOption, py::arg("key"), py::arg("value"),
           "Sets an option of the chosen policy; ValueError if it is not one of its options or out of range.")
      .def("option", [](const PolicyParams& p, const std::string& key) {
        for (const PolicyOption& o : PolicyInfoOf(p.kind).options)
          if (key == o.name) return p.*o.field;
        throw std::invalid_argument("policy_options." + key + ": not an option of this policy");
      }, py::arg("key"), "The value of an option of the chosen policy; ValueError if it has none of that name.")
      .def("validate", &PolicyParams::Validate, "Raises ValueError naming the first bad field.");
  m.def("switching_policies", [] {
    // The registry as plain data: name, doc and each option's name, unit, doc and default.
    py::list out;
    const PolicyParams defaults;
    for (const PolicyInfo& info : SwitchingPolicies()) {
      py::list options;
      for (const PolicyOption& o : info.options)
        options.append(py::dict(py::arg("name") = o.name, py::arg("unit") = o.unit, py::arg("doc") = o.doc,
                                py::arg("default") = defaults.*o.field,
                                py::arg("whole") = o.bound == PolicyOption::kWhole));
      out.append(py::dict(py::arg("name") = info.name, py::arg("kind") = info.kind, py::arg("doc") = info.doc,
                          py::arg("options") = options));
    }
    return out;
  }, "The registry of switching policies: [{name, kind, doc, options: [{name, unit, doc, default, whole}]}].");
  m.def("policy_by_name", &PolicyByName, py::arg("name"), "The SwitchingPolicy of a registry name; ValueError listing the names.");
  m.def("paper_rule", &PaperRule, py::arg("dimless"), "Horizontal if max(d_x, d_y, d_psi) >= max(d_z, d_phi, d_theta).");
  py::class_<Allocator>(m, "Allocator",
                       "B_w(alpha)^+ J^T of the working thrusters. weak_singular_value: between the configurations, "
                       "singular values below this fraction of the largest are dropped.")
      .def(py::init<double, double, const ThrusterSet&>(), py::arg("width") = 0.326, py::arg("length") = 0.755,
           py::arg("failed") = ThrusterSet{})
      .def("allocate", &Allocator::Allocate, py::arg("alpha"), py::arg("eta"), py::arg("tau_eta"),
           "f = B_w(alpha)^+ J(eta)^T tau_eta, N")
      .def("pseudo_inverse", py::overload_cast<double>(&Allocator::PseudoInverse, py::const_), py::arg("alpha"),
           "B_w(alpha)^+, 4x6 (a failed thruster's row is zero)")
      .def_property_readonly("failed", &Allocator::failed, "4 bools: the thrusters left out");
  m.attr("Allocator").attr("weak_singular_value") = Allocator::kWeakSingularValue;
  py::class_<CurrentProcess>(m, "CurrentProcess", "The current met at each control tick (a varying one drawn from its seed).")
      .def(py::init<const Disturbance&>(), py::arg("disturbance"))
      .def_property_readonly("varying", &CurrentProcess::varying, "a variation is set")
      .def("next", &CurrentProcess::Next, py::arg("dt"), "the current over the next dt s, m/s NED");
  py::class_<ControllerParams>(m, "ControllerParams", "The switching controller: law, gains, policy, output stage (a scenario's controller section).")
      .def(py::init<>())
      .def_readwrite("law", &ControllerParams::law, "ControlLaw: PD or PD-SMC")
      .def_readwrite("switching_function", &ControllerParams::switching_function, "replaces sign(s) in PD-SMC's sliding term")
      .def_readwrite("gains", &ControllerParams::gains, "the law's Gains, eta order")
      .def_readwrite("law_terms", &ControllerParams::law_terms, "LawTerms: integral, restoring, observer")
      .def_readwrite("policy", &ControllerParams::policy, "PolicyParams: when to switch configuration")
      .def_readwrite("tilt_control", &ControllerParams::tilt_control, "control through B(alpha)^+ while tilting")
      .def_readwrite("continuous_tilt", &ControllerParams::continuous_tilt,
                     "the servo as a slow actuator: no configurations, no policy")
      .def_readwrite("failed_thrusters", &ControllerParams::failed_thrusters, "4 bools: not allocated")
      .def_readwrite("tilt_duration", &ControllerParams::tilt_duration, "s")
      .def_readwrite("control_period", &ControllerParams::control_period, "s")
      .def_readwrite("position_reference", &ControllerParams::position_reference, "m")
      .def_readwrite("angle_reference", &ControllerParams::angle_reference, "rad")
      .def_readwrite("max_thrust", &ControllerParams::max_thrust, "output stage, N per thruster (inf: none)")
      .def_readwrite("max_tilt_error", &ControllerParams::max_tilt_error, "output stage tilt gate, rad")
      .def("validate", &ControllerParams::Validate, py::arg("model"),
           "Raises ValueError naming the first bad field (gains against eq. 18 with the model's mass).");
  py::class_<ControllerState>(m, "ControllerState", "The controller's mutable state, owned by the caller (step() updates it).")
      .def(py::init<>())
      .def_readwrite("configuration", &ControllerState::configuration, "the configuration in force, or being tilted to")
      .def_readwrite("tilting", &ControllerState::tilting, "a tilt is under way (thrust off)")
      .def_readwrite("tilt_end_tick", &ControllerState::tilt_end_tick, "first tick at which control resumes")
      .def_readwrite("switches", &ControllerState::switches, "tilts started")
      .def_readwrite("arrival_tick", &ControllerState::arrival_tick, "tick the last tilt ended (0 at the start)")
      .def_readwrite("hold_until_tick", &ControllerState::hold_until_tick, "the policy is not asked before this tick")
      .def_readwrite("law", &ControllerState::law, "LawState: the law's integral and observer")
      .def_readwrite("alpha_target", &ControllerState::alpha_target, "continuous tilt: the servo's target, rad")
      .def_property_readonly("evaluations", [](const ControllerState& s) { return s.prediction.evaluations; },
                             "predictive evaluations completed")
      .def_property_readonly("evaluating", [](const ControllerState& s) { return s.prediction.running; },
                             "a predictive evaluation is under way");
  py::class_<ControllerOutput>(m, "ControllerOutput", "What one control tick computed.")
      .def_readonly("thrust", &ControllerOutput::thrust, "f, N, thrusters 1..4, after the output stage")
      .def_readonly("configuration", &ControllerOutput::configuration, "the configuration in force, or being tilted to")
      .def_readonly("tilting", &ControllerOutput::tilting, "a tilt is under way (thrust zero)")
      .def_readonly("tilt_mismatch", &ControllerOutput::tilt_mismatch, "the tilt gate held the thrust at zero")
      .def_readonly("alpha_command", &ControllerOutput::alpha_command, "rad, the tilt angle to command to the servo")
      .def_readonly("error", &ControllerOutput::error, "e = eta_d - eta, angles wrapped to (-pi, pi]")
      .def_readonly("dimless", &ControllerOutput::dimless, "|e_i| / ref_i")
      .def_readonly("tau_eta", &ControllerOutput::tau_eta, "the law's earth-frame generalised force (N, N m)");
  py::class_<SwitchingController>(m, "SwitchingController", "Switching PD / PD-SMC (validated at construction).")
      .def(py::init<const ControllerParams&, const VehicleParams&>(), py::arg("params"), py::arg("model"))
      .def("step", &SwitchingController::Step, py::arg("state"), py::arg("tick"), py::arg("eta"), py::arg("nu"),
           py::arg("eta_d"), py::arg("alpha"), "One control tick at the measured tilt angle alpha; updates state.")
      .def_property_readonly("tilt_ticks", &SwitchingController::tilt_ticks, "ticks a tilt keeps the thrust off")
      .def_property_readonly("params", &SwitchingController::params, "its ControllerParams")
      .def_static("error", &SwitchingController::Error, py::arg("eta"), py::arg("eta_d"), "eta_d - eta, angles wrapped")
      .def("dimensionless", &SwitchingController::Dimensionless, py::arg("error"), "|e_i| / ref_i")
      .def_static("wanted_configuration", &SwitchingController::WantedConfiguration, py::arg("dimless"),
                  "the paper's rule")
      .def("control_force", &SwitchingController::ControlForce, py::arg("configuration"), py::arg("e"),
           py::arg("e_dot"), "tau_eta of the law on the configuration's DOFs, zero on the others")
      .def("allocate", &SwitchingController::Allocate, py::arg("configuration"), py::arg("eta"), py::arg("tau_eta"),
           "f = B_w(alpha_cfg)^+ J(eta)^T tau_eta, before the output stage");
  m.def("switching_function_value", &SwitchingFunctionValue, py::arg("kind"), py::arg("s"), py::arg("a"),
        "phi(s, a): what replaces sign(s)");
  m.def("wrap_angle", &WrapAngle, py::arg("angle"), "Wraps to (-pi, pi].");

  // --- plant and simulator --------------------------------------------------
  py::class_<PlantParams>(m, "PlantParams", "The simulated vehicle: dynamics, thrusters, tilt servo, disturbance.")
      .def(py::init<>())
      .def_readwrite("vehicle", &PlantParams::vehicle, "VehicleParams of the simulated vehicle")
      .def_readwrite("thrusters", &PlantParams::thrusters, "ThrusterParams: limit, lag, failures")
      .def_readwrite("servo", &PlantParams::servo, "TiltServoParams: the tilt profile")
      .def_readwrite("disturbance", &PlantParams::disturbance, "Disturbance: body wrench and current")
      .def_readwrite("restrict_xy_in_vertical", &PlantParams::restrict_xy_in_vertical,
                     "the paper's simplification: u = v = 0, x, y held while commanded vertical")
      .def("validate", &PlantParams::Validate, "Raises ValueError naming the first bad field.");
  py::class_<PlantState>(m, "PlantState", "The plant's state: pose, velocity, thrust, servo.")
      .def(py::init<>())
      .def_readwrite("eta", &PlantState::eta, "pose, m and rad (NED, ZYX Euler)")
      .def_readwrite("nu", &PlantState::nu, "body velocity, m/s and rad/s")
      .def_readwrite("thrust", &PlantState::thrust, "N, the thrusters' actual forces (after lag and limit)")
      .def_readwrite("servo", &PlantState::servo, "TiltServoState of the tilt");
  py::class_<Plant>(m, "Plant", "Dynamics + servo + thrusters, fixed-step RK4.")
      .def(py::init<const PlantParams&>(), py::arg("params"))
      .def("command_tilt", &Plant::CommandTilt, py::arg("state"), py::arg("alpha"), py::arg("t"), "starts a tilt move to alpha at t")
      .def("step", py::overload_cast<PlantState&, const Vector4&, double, double>(&Plant::Step, py::const_), py::arg("state"), py::arg("f_cmd"), py::arg("t"), py::arg("h"), "one RK4 step of h from t with f_cmd")
      .def("step", py::overload_cast<PlantState&, const Vector4&, double, double, const Vector6&>(&Plant::Step, py::const_),
           py::arg("state"), py::arg("f_cmd"), py::arg("t"), py::arg("h"), py::arg("body_wrench"),
           "the same step with body_wrench (N, N m) in place of the disturbance's (the predictive rollouts')")
      .def("advance_in_current", &Plant::AdvanceInCurrent, py::arg("state"), py::arg("f_cmd"), py::arg("first_step"),
           py::arg("steps"), py::arg("h"), py::arg("current_ned"), "advance() in this current (m/s, NED)")
      .def("advance", &Plant::Advance, py::arg("state"), py::arg("f_cmd"), py::arg("first_step"), py::arg("steps"),
           py::arg("h"), "`steps` steps with f_cmd held, step j from t = (first_step + j) h; = as many step() calls")
      .def("tilt_angle", &Plant::TiltAngle, py::arg("state"), py::arg("t"), "the servo's angle at t, rad")
      .def_static("healthy", &Plant::Healthy, py::arg("state"), "finite and within the model's domain (|pitch| < 85 deg)");
  py::class_<SensorNoise>(m, "SensorNoise", "Gaussian noise on the state the controller sees.")
      .def(py::init<>())
      .def_readwrite("eta_std", &SensorNoise::eta_std, "std of the Gaussian noise on eta, m and rad")
      .def_readwrite("nu_std", &SensorNoise::nu_std, "std of the noise on nu, m/s and rad/s")
      .def_readwrite("seed", &SensorNoise::seed, "seed of the noise's generator");
  py::class_<SimulationParams>(m, "SimulationParams", "A closed-loop run's length, step, noise and convergence test.")
      .def(py::init<>())
      .def_readwrite("t_end", &SimulationParams::t_end, "s")
      .def_readwrite("step", &SimulationParams::step, "RK4 step, s")
      .def_readwrite("noise", &SimulationParams::noise, "SensorNoise on what the controller sees (the record keeps the true state)")
      .def_readwrite("convergence_window", &SimulationParams::convergence_window,
                     "s: converged looks at the ticks with t >= t_last - window + 1e-12")
      .def_readwrite("allowable_dimless", &SimulationParams::allowable_dimless,
                     "converged: every dimensionless error below this over the window")
      .def_readwrite("record_every", &SimulationParams::record_every,
                     "record every Nth control tick (0: none, metrics only)")
      .def("validate", &SimulationParams::Validate, "Raises ValueError naming the first bad field.");
  py::class_<SimulationMetrics>(m, "SimulationMetrics", "Run metrics of every control tick, computed in the run.")
      .def(py::init<>())
      .def_readonly("converged", &SimulationMetrics::converged, "every dimensionless error below allowable_dimless over the convergence window")
      .def_readonly("final_max_dimless", &SimulationMetrics::final_max_dimless, "inf after a divergence")
      .def_readonly("mean_error_norm", &SimulationMetrics::mean_error_norm, "inf after a divergence")
      .def_readonly("switches", &SimulationMetrics::switches, "configuration changes (tilts started)")
      .def_readonly("diverged_tick", &SimulationMetrics::diverged_tick, "first tick not simulated, or -1")
      .def_readonly("steady_offset", &SimulationMetrics::steady_offset,
                    "|mean e_i| over the convergence window, m and rad (NaN: diverged, or no signed errors)")
      .def(py::pickle(  // results carrying their metrics go to worker processes
          [](const SimulationMetrics& m) {
            return py::make_tuple(m.converged, m.final_max_dimless, m.mean_error_norm, m.switches, m.diverged_tick,
                                  m.steady_offset);
          },
          [](const py::tuple& state) {
            if (state.size() != 6) throw std::invalid_argument("SimulationMetrics: bad pickle state");
            SimulationMetrics m;
            m.converged = state[0].cast<bool>();
            m.final_max_dimless = state[1].cast<double>();
            m.mean_error_norm = state[2].cast<double>();
            m.switches = state[3].cast<std::int64_t>();
            m.diverged_tick = state[4].cast<std::int64_t>();
            m.steady_offset = state[5].cast<Vector6>();
            return m;
          }))
      .def("__repr__", [](const SimulationMetrics& m) {
        return "SimulationMetrics(converged=" + std::string(m.converged ? "True" : "False") +
               ", final_max_dimless=" + std::to_string(m.final_max_dimless) +
               ", mean_error_norm=" + std::to_string(m.mean_error_norm) + ", switches=" + std::to_string(m.switches) +
               ", diverged_tick=" + std::to_string(m.diverged_tick) + ")";
      });
  py::class_<SimulationLog>(m, "SimulationLog",
                            "One row per recorded control tick (every record_every-th; docs/model.md, Timing).")
      .def_readonly("t", &SimulationLog::t, "s, (N,)")
      .def_readonly("eta", &SimulationLog::eta, "(N, 6) pose, m and rad")
      .def_readonly("nu", &SimulationLog::nu, "(N, 6) body velocity")
      .def_readonly("alpha", &SimulationLog::alpha, "(N,) measured tilt angle, rad")
      .def_readonly("thrust", &SimulationLog::thrust, "(N, 4) thrust commanded, N")
      .def_readonly("configuration", &SimulationLog::configuration, "(N,) 0 horizontal, 1 vertical")
      .def_readonly("tilting", &SimulationLog::tilting, "(N,) a tilt under way")
      .def_readonly("dimless", &SimulationLog::dimless, "(N, 6) |e_i| / ref_i")
      .def_readonly("switches", &SimulationLog::switches, "tilts started in the run")
      .def_readonly("diverged_tick", &SimulationLog::diverged_tick, "first tick not simulated (the model's domain left), or -1")
      .def_readonly("rk4_steps", &SimulationLog::rk4_steps, "RK4 steps integrated")
      // A copy: a reference would keep the whole log (its arrays) alive as long as the metrics.
      .def_property_readonly("metrics", [](const SimulationLog& log) { return log.metrics; },
                             "SimulationMetrics of every tick, recorded or not");
  m.def("bare_rk4", [](std::int64_t steps, const Vector6& eta0, const Vector6& nu0, const Vector6& tau, double h,
                       std::int64_t repeats) {
    if (steps < 0) throw std::invalid_argument("steps: must be >= 0, got " + std::to_string(steps));
    if (repeats < 1) throw std::invalid_argument("repeats: must be >= 1, got " + std::to_string(repeats));
    BareState end;
    for (std::int64_t r = 0; r < repeats; ++r) end = BareRk4(BareState{eta0, nu0}, tau, h, steps);
    return std::make_pair(end.eta, end.nu);
  }, py::arg("steps"), py::arg("eta0") = Vector6::Zero(), py::arg("nu0") = Vector6::Zero(),
        py::arg("tau") = Vector6::Zero(), py::arg("h") = 0.001, py::arg("repeats") = 1,
        py::call_guard<py::gil_scoped_release>(),
        "The benchmark's scalar limit: `steps` bare RK4 steps of the default vehicle from (eta0, nu0) under the\n"
        "constant body force/moment tau (no servo, thrusters, controller or record), `repeats` times over from\n"
        "the same start; returns the final (eta, nu).");
  m.def("dimensionless_errors",
        [](const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>& eta,
           const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>& eta_d, const SwitchingController& c) {
          if (eta.rows() != eta_d.rows())
            throw std::invalid_argument("eta_d: " + std::to_string(eta_d.rows()) + " rows for " +
                                        std::to_string(eta.rows()) + " poses");
          Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> out(eta.rows(), 6);
          for (Eigen::Index k = 0; k < eta.rows(); ++k)  // the controller's own definition, row by row
            out.row(k) = c.Dimensionless(SwitchingController::Error(eta.row(k).transpose(), eta_d.row(k).transpose()))
                             .transpose();
          return out;
        },
        py::arg("eta"), py::arg("eta_d"), py::arg("controller"),
        "(N, 6) |e_i| / ref_i of poses eta (N, 6) against set points eta_d (N, 6), by the controller's\n"
        "Dimensionless(Error(...)), in one call.");
  m.def("run_metrics", &RunMetrics, py::arg("t"), py::arg("dimless"), py::arg("switches") = 0,
        py::arg("diverged_tick") = -1, py::arg("convergence_window") = 10.0, py::arg("allowable_dimless") = 1.0,
        py::arg("errors") = RowMatrix<6>(0, 6),
        "The metrics of recorded ticks t (N,) and their dimensionless errors (N, 6): what simulate computes\n"
        "on the fly, for states recorded elsewhere (diverged_tick >= 0: a divergence). With the signed\n"
        "errors (N, 6; m, rad), the steady offset too.");
  m.def("tracking_errors",
        [](const RowMatrix<6>& eta, const RowMatrix<6>& eta_d) {
          if (eta.rows() != eta_d.rows())
            throw std::invalid_argument("eta_d: " + std::to_string(eta_d.rows()) + " rows for " +
                                        std::to_string(eta.rows()) + " poses");
          RowMatrix<6> out(eta.rows(), 6);
          for (Eigen::Index k = 0; k < eta.rows(); ++k)
            out.row(k) = SwitchingController::Error(eta.row(k).transpose(), eta_d.row(k).transpose()).transpose();
          return out;
        },
        py::arg("eta"), py::arg("eta_d"),
        "(N, 6) e = eta_d - eta of poses eta (N, 6) against set points eta_d (N, 6), angles wrapped: the\n"
        "controller's Error, row by row.");
  m.attr("RECORD_BYTES_PER_TICK") = kRecordBytesPerTick;
  m.attr("MAX_RECORD_BYTES") = kMaxRecordBytes;
  m.def("simulate",
        [](const PlantParams& plant, const SwitchingController& controller, const Vector6& eta0, const Vector6& eta_d,
           const SimulationParams& sim, py::object progress) {
          SimulationProgress callback;
          if (!progress.is_none())  // with the GIL for the call only; False or an exception stops the run
            callback = [&progress](std::int64_t done, std::int64_t total) {
              py::gil_scoped_acquire gil;
              try {
                const py::object go_on = progress(done, total);
                return go_on.is_none() || go_on.cast<bool>();
              } catch (py::error_already_set& e) {
                e.restore();  // re-raised below, once the run has stopped
                return false;
              }
            };
          SimulationLog log;
          {
            py::gil_scoped_release release;
            try {
              log = Simulate(plant, controller, eta0, eta_d, sim, callback);
            } catch (const SimulationCancelled&) {
              py::gil_scoped_acquire gil;
              if (PyErr_Occurred()) throw py::error_already_set();
              throw std::runtime_error("simulation stopped by its progress callback");
            }
          }
          return log;
        },
        py::arg("plant"), py::arg("controller"), py::arg("eta0"), py::arg("eta_d"), py::arg("sim"),
        py::arg("progress") = py::none(),
        "Closed loop from rest at eta0 to eta_d; the whole run in one call, GIL released. progress(done,\n"
        "total) is called every PROGRESS_TICKS ticks (with the GIL) and stops the run by returning False\n"
        "(RuntimeError) or raising (that exception, e.g. KeyboardInterrupt).");
  m.attr("PROGRESS_TICKS") = kProgressTicks;
  m.attr("MAX_TILT_DURATION") = kMaxTiltDuration;  // s, the longest T_tilt any part takes
  m.attr("MAX_TYPED_POSITION") = kMaxTypedPosition;  // m, on a command line
  m.attr("MAX_TYPED_ANGLE_DEG") = kMaxTypedAngleDeg;  // deg, on a command line
  m.def("check_typed_pose", &CheckTypedPose, py::arg("option"), py::arg("typed"),
        "A pose typed on a command line [x, y, z m, roll, pitch, yaw deg]: ValueError naming `option` for a\n"
        "value that is not finite, a position over MAX_TYPED_POSITION or an angle over MAX_TYPED_ANGLE_DEG.");

  // --- scenarios and parameter files -------------------------------------------
  py::register_exception<ParamError>(m, "ParamError", PyExc_ValueError);
  py::class_<ModelError>(m, "ModelError", "Factors on the simulated vehicle's M and D diagonals.")
      .def(py::init<>())
      .def_readwrite("mass", &ModelError::mass, "factors on the simulated M diagonal (the controller keeps the nominal)")
      .def_readwrite("damping", &ModelError::damping, "factors on the simulated D diagonal")
      .def("validate", &ModelError::Validate, "Raises ValueError naming the first bad field.");
  py::class_<SensorParams>(m, "SensorParams", "tturt-sim's state messages.")
      .def(py::init<>())
      .def_readwrite("rate", &SensorParams::rate, "Hz")
      .def_readwrite("delay", &SensorParams::delay, "s")
      .def_readwrite("command_timeout", &SensorParams::command_timeout, "s")
      .def("validate", &SensorParams::Validate, "Raises ValueError naming the first bad field.");
  py::class_<Scenario> scenario(m, "Scenario", "A whole closed-loop run: vehicle, plant, controller, start, set point.");
  scenario.def(py::init<>())
      .def(py::init<const Scenario&>(), py::arg("other"), "A copy.")
      .def_readwrite("vehicle", &Scenario::vehicle, "the nominal vehicle (the controller's model)")
      .def_readwrite("model_error", &Scenario::model_error, "ModelError of the simulated vehicle")
      .def_readwrite("plant", &Scenario::plant, "PlantParams: thrusters, servo, disturbance")
      .def_readwrite("controller", &Scenario::controller, "ControllerParams")
      .def_readwrite("eta0", &Scenario::eta0, "start pose at rest, m and rad")
      .def_readwrite("eta_d", &Scenario::eta_d, "set point, m and rad")
      .def_readwrite("simulation", &Scenario::simulation, "SimulationParams: duration, step, noise, convergence")
      .def_readwrite("sensors", &Scenario::sensors, "SensorParams: tturt-sim's messages")
      .def("plant_params", &Scenario::Plant, "The simulated vehicle's PlantParams (model_error applied).")
      .def("validate", &Scenario::Validate, "Raises ValueError naming the first bad field.");
  m.def("load_scenario",
        [](const std::string& text, const std::string& source, const std::vector<std::string>& dirs,
           const std::string& base_dir) {
          Scenario value;
          const ReadReport report =
              yaml_io::Read(text, source, [&](Archive* a) { value.Serialize(a); }, {dirs}, base_dir);
          try {
            value.Validate();
          } catch (const std::invalid_argument& e) {
            throw yaml_io::Located(e, report, source);
          }
          return value;
        },
        py::arg("text"), py::arg("source") = "<scenario>", py::arg("search_dirs") = std::vector<std::string>{},
        py::arg("base_dir") = ".",
        "A scenario from YAML over the defaults, validated; ValueError naming source, line and field.");
  AddFiles(scenario, true);
  {
    auto vehicle = py::class_<VehicleParams>(m.attr("VehicleParams"));
    AddFiles(vehicle, true);
    auto disturbance = py::class_<Disturbance>(m.attr("Disturbance"));
    AddFiles(disturbance, true);
    auto variation = py::class_<CurrentVariation>(m.attr("CurrentVariation"));
    AddFiles(variation, true);
    auto servo = py::class_<TiltServoParams>(m.attr("TiltServoParams"));
    AddFiles(servo, true);
    auto thrusters = py::class_<ThrusterParams>(m.attr("ThrusterParams"));
    AddFiles(thrusters, true);
    auto gains = py::class_<Gains>(m.attr("Gains"));
    AddFiles(gains, true);
    auto law_terms = py::class_<LawTerms>(m.attr("LawTerms"));
    AddFiles(law_terms, true);
    auto noise = py::class_<SensorNoise>(m.attr("SensorNoise"));
    AddFiles(noise, true);
    auto sim = py::class_<SimulationParams>(m.attr("SimulationParams"));
    AddFiles(sim, true);
    auto model_error = py::class_<ModelError>(m.attr("ModelError"));
    AddFiles(model_error, true);
    auto sensors = py::class_<SensorParams>(m.attr("SensorParams"));
    AddFiles(sensors, true);
    auto plant = py::class_<PlantParams>(m.attr("PlantParams"));
    AddFiles(plant, false);  // its vehicle is described by the file around it
    auto controller = py::class_<ControllerParams>(m.attr("ControllerParams"));
    AddFiles(controller, false);  // control_period is the loop's
    // Their files leave a part out (the vehicle, the loop's period): pickled with it.
    AddStateMethods(plant, [](const PlantParams& v) { return py::make_tuple(DumpYaml(v.vehicle), DumpYaml(v)); },
                    [](const py::tuple& s) {
                      PlantParams v;
                      ReadPickled(s[0].cast<std::string>(), v.vehicle);
                      ReadPickled(s[1].cast<std::string>(), v);
                      return v;
                    });
    AddStateMethods(controller, [](const ControllerParams& v) { return py::make_tuple(DumpYaml(v), v.control_period); },
                    [](const py::tuple& s) {
                      ControllerParams v;
                      ReadPickled(s[0].cast<std::string>(), v);
                      v.control_period = s[1].cast<double>();
                      return v;
                    });
    auto policy = py::class_<PolicyParams>(m.attr("PolicyParams"));
    AddStateMethods(policy, [](const PolicyParams& v) {
                      py::dict options;  // every registry option: the other policies' too
                      for (const PolicyInfo& info : SwitchingPolicies())
                        for (const PolicyOption& o : info.options) options[o.name] = v.*o.field;
                      return py::make_tuple(static_cast<int>(v.kind), options);
                    },
                    [](const py::tuple& s) {
                      PolicyParams v;
                      v.kind = static_cast<SwitchingPolicy>(s[0].cast<int>());
                      const py::dict options = s[1].cast<py::dict>();
                      for (const PolicyInfo& info : SwitchingPolicies())
                        for (const PolicyOption& o : info.options)
                          if (options.contains(o.name)) v.*o.field = options[py::str(o.name)].cast<double>();
                      return v;
                    });
    policy.def("__repr__", [](const PolicyParams& v) {
      std::string out = std::string("PolicyParams(") + PolicyInfoOf(v.kind).name;
      for (const PolicyOption& o : PolicyInfoOf(v.kind).options) out += std::string(", ") + o.name + "=" + detail::Num(v.*o.field);
      return out + ")";
    });
  }
  m.def("read_yaml_file", &yaml_io::ReadText, py::arg("path"),
        "The text of a parameter file (at most 1 MiB, not a folder); ValueError otherwise.");

  // --- the registry of names -------------------------------------------------
  auto enum_names = [](const std::vector<EnumName>& names) {  // name -> the enumerator's value, in order
    py::dict out;
    for (const EnumName& n : names) out[n.name] = n.value;
    return out;
  };
  py::dict registry;
  registry["control_laws"] = enum_names(names::ControlLaws());
  registry["switching_functions"] = enum_names(names::SwitchingFunctions());
  registry["switching_policies"] = enum_names(names::SwitchingPolicyNames());
  registry["vehicle_url"] = names::kVehicleUrl;
  registry["simulator_url"] = names::kSimulatorUrl;
  registry["sil_ports"] = py::make_tuple(names::kSilFirstPort, names::kSilLastPort);
  py::dict channels;
  channels["state"] = names::kStateChannel;
  channels["setpoint"] = names::kSetpointChannel;
  channels["thrust"] = names::kThrustChannel;
  channels["status"] = names::kStatusChannel;
  registry["channels"] = channels;
  m.attr("NAMES") = registry;
}
