// tturt._core: thin pybind11 bindings of the C++ core, one file per area (expose_*.cpp).
// Names and arguments are the C++ ones in snake_case; std::invalid_argument -> ValueError.
// Beyond wrapping, only loops of core functions over arrays (dimensionless_errors,
// tracking_errors) and pickling.
#include "core_util.hpp"

namespace py = pybind11;
using namespace tturt;
using namespace tturt::bind;

// In this order: a class is registered before the functions whose signatures name it.
void ExposeModel(py::module_& m);
void ExposeController(py::module_& m);
void ExposeSimulation(py::module_& m);
void ExposeParams(py::module_& m);
void ExposeRegistry(py::module_& m);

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
  {  // The values from the registry's table (names::TiltAllocations).
    py::enum_<TiltAllocation> allocations(m, "TiltAllocation", "The allocation while the servo moves (tilt control).");
    for (const EnumName& n : names::TiltAllocations())
      allocations.value(EnumValueName(n.name).c_str(), static_cast<TiltAllocation>(n.value));
  }
  m.def("configuration_angle", &ConfigurationAngle, py::arg("configuration"), "Tilt angle of a configuration, rad.");

  ExposeModel(m);
  ExposeController(m);
  ExposeSimulation(m);
  ExposeParams(m);
  ExposeRegistry(m);
}
