// tturt._core: scenarios and parameter files (the structs' files, pickling).
#include "core_util.hpp"

namespace py = pybind11;
using namespace tturt;
using namespace tturt::bind;

void ExposeParams(py::module_& m) {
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
    auto rating = py::class_<ThrusterRating>(m.attr("ThrusterRating"));
    AddFiles(rating, true);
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
  m.attr("MAX_PARAMETER_FILE_BYTES") = yaml_io::kMaxFileBytes;
  m.def("read_yaml_file", &yaml_io::ReadText, py::arg("path"),
        "The text of a parameter file (at most 1 MiB, a regular file); ValueError otherwise.");
  m.def(
      "read_regular_file",
      [](const std::string& path, std::size_t limit, const std::string& what) {
        return py::bytes(yaml_io::ReadRegularFile(path, limit, what));
      },
      py::arg("path"), py::arg("limit"), py::arg("what"),
      "The bytes of a regular file of at most `limit` bytes, read without blocking and never "
      "beyond limit + 1; ValueError naming the file for a folder, device, FIFO, socket or a "
      "larger file.");
}
