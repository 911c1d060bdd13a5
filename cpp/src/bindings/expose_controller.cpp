// tturt._core: the controller's parts: laws, policies, the allocator, the switching controller.
#include "core_util.hpp"

namespace py = pybind11;
using namespace tturt;
using namespace tturt::bind;

void ExposeController(py::module_& m) {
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
      .def("allocate_unharmful", &Allocator::AllocateUnharmful, py::arg("alpha"), py::arg("eta"), py::arg("tau_eta"),
           "f, N, per thrust pattern limited to push no DOF against J^T tau_eta or past it (Allocate in the "
           "configurations or with a failed thruster)")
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
      .def_readwrite("tilt_allocation", &ControllerParams::tilt_allocation,
                     "with tilt_control: the allocation while the servo moves")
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
      .def(py::init<const ControllerState&>(), py::arg("other"), "A copy.")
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
                             "a predictive evaluation is under way")
      .def_property_readonly("rollout_ticks", [](const ControllerState& s) { return s.prediction.rollout_ticks; },
                             "rollout ticks run so far (one RK4 step each), every evaluation");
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
      .def(
          "rollouts",
          [](const SwitchingController& c, const ControllerState& before, std::int64_t tick, const Vector6& eta,
             const Vector6& nu, const Vector6& eta_d) {
            const auto r = c.Rollouts(before, tick, eta, nu, eta_d);
            py::dict out;
            out["switch_now"] = r.switch_now;
            out["stay"] = r.stay;
            out["switch_now_cost"] = r.switch_now_cost;
            out["stay_cost"] = r.stay_cost;
            return out;
          },
          py::arg("before"), py::arg("tick"), py::arg("eta"), py::arg("nu"), py::arg("eta_d"),
          "The predictive policy's two rollouts as the evaluation starting at `tick` from `before` (the state "
          "before that tick's step) rolls them: {switch_now, stay: (K, 6) poses per rollout tick, "
          "switch_now_cost, stay_cost}; ValueError unless the policy is predictive.")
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
}
