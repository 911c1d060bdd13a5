// tturt._core: the registry of names (NAMES).
#include "core_util.hpp"

namespace py = pybind11;
using namespace tturt;
using namespace tturt::bind;

void ExposeRegistry(py::module_& m) {
  // --- the registry of names -------------------------------------------------
  auto enum_names = [](const std::vector<EnumName>& names) {  // name -> the enumerator's value, in order
    py::dict out;
    for (const EnumName& n : names) out[n.name] = n.value;
    return out;
  };
  py::dict registry;
  registry["control_laws"] = enum_names(names::ControlLaws());
  registry["switching_functions"] = enum_names(names::SwitchingFunctions());
  registry["tilt_allocations"] = enum_names(names::TiltAllocations());
  registry["switching_policies"] = enum_names(names::SwitchingPolicyNames());
  registry["vehicle_url"] = names::kVehicleUrl;
  registry["simulator_url"] = names::kSimulatorUrl;
  registry["sil_ports"] = py::make_tuple(names::kSilFirstPort, names::kSilLastPort);
  py::dict channels;
  channels["state"] = names::kStateChannel;
  channels["setpoint"] = names::kSetpointChannel;
  channels["thrust"] = names::kThrustChannel;
  channels["status"] = names::kStatusChannel;
  channels["rollouts"] = names::kRolloutsChannel;
  registry["channels"] = channels;
  m.attr("NAMES") = registry;
  m.def("check_channel", &names::CheckChannel, py::arg("field"), py::arg("name"),
        "ValueError naming `field` unless `name` is an LCM channel name tturt takes: 1 to 63 characters of "
        "A-Z a-z 0-9 _ - / (no regular-expression metacharacter).");
}
