// tturt._node: thin pybind11 bindings of the daemons' logic (ControllerNode, SimNode,
// config, translators), so tests drive them in-process with raw LCM packets and
// explicit monotonic times: no sockets (the live bus is tturt._bus), no sleeping.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "bind_util.hpp"
#include "validate.hpp"
#include "tturt/node/config.hpp"
#include "tturt/node/controller_node.hpp"
#include "tturt/node/digest.hpp"
#include "tturt/node/signing.hpp"
#include "tturt/node/sim_node.hpp"
#include "tturt/node/translators.hpp"
#include "tturt/policy.hpp"

namespace py = pybind11;
using namespace tturt;
using namespace tturt::node;

namespace {

template <typename Msg>
py::bytes ToBytes(const Msg& msg) {
  const std::vector<std::uint8_t> buffer = Encode(msg);
  return py::bytes(reinterpret_cast<const char*>(buffer.data()), buffer.size());
}

template <typename Msg>
Msg FromBytes(const py::bytes& data, const char* type) {
  const std::string s = data;
  Msg msg;
  if (!Decode(s.data(), s.size(), msg)) throw py::value_error(std::string("not a valid ") + type);
  return msg;
}

// A policy given by its registry name (None: no override); ConfigError for a bad name.
std::optional<SwitchingPolicy> PolicyOverride(const std::optional<std::string>& name) {
  if (!name) return std::nullopt;
  try {
    return PolicyByName(*name);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}

// The shipped vehicles' and presets' folders, in the package above this module's tturt/_ext
// (as tturt.simulation.SEARCH_DIRS has them): no Python module of the package is imported.
std::vector<std::string> ShippedDirs() {
  const std::filesystem::path here = std::filesystem::path(
      py::module_::import("tturt._ext._node").attr("__file__").cast<std::string>()).parent_path().parent_path();
  return {(here / "vehicles").string(), (here / "presets").string()};
}

}  // namespace

PYBIND11_MODULE(_node, m) {
  m.doc() = "The daemons' logic, driven with raw LCM packets and explicit monotonic times";
  // ConfigError is tturt._core.ParamError (the same C++ type): _core registers it.
  m.attr("ConfigError") = py::module_::import("tturt._ext._core").attr("ParamError");

  // --- config ---------------------------------------------------------------
  // Registered before the functions that take or return it, so their signatures name it.
  py::class_<ControllerNodeConfig>(m, "ControllerNodeConfig",
                                   "tturt-controller's configuration (docs/parameters.md): the YAML file's content, "
                                   "validated. Make one with parse_controller_config or load_controller_config.")
      .def_readwrite("rate", &ControllerNodeConfig::rate, "Hz")
      .def_readwrite("controller", &ControllerNodeConfig::controller, "the controller (control_period: 1 / rate)")
      .def_readwrite("model", &ControllerNodeConfig::model, "the controller's vehicle model (the file's `vehicle`)")
      .def_readwrite("spread_ticks_from_rate", &ControllerNodeConfig::spread_ticks_from_rate,
                     "true while controller.policy.spread_ticks follows the rate")
      .def("validate", &ControllerNodeConfig::Validate, "Checks every field; sets control_period = 1 / rate.")
      .def_property("setpoint_rate_limit",
                    [](const ControllerNodeConfig& c) {
                      return std::isfinite(c.limits.setpoint_speed) || std::isfinite(c.limits.setpoint_turn_rate);
                    },
                    [](ControllerNodeConfig& c, bool on) {
                      const Limits defaults;
                      c.limits.setpoint_speed = on ? defaults.setpoint_speed : INFINITY;
                      c.limits.setpoint_turn_rate = on ? defaults.setpoint_turn_rate : INFINITY;
                    },
                    "limits.setpoint_speed / setpoint_turn_rate in force (False: .inf, the set point at once)")
      .def_readwrite("status_rate", &ControllerNodeConfig::status_rate, "Hz")
      .def_readwrite("realtime", &ControllerNodeConfig::realtime, "loop.realtime: try SCHED_FIFO and mlockall")
      .def_readwrite("priority", &ControllerNodeConfig::priority, "loop.priority: SCHED_FIFO priority, 1 to 99")
      .def_readwrite("lcm_url", &ControllerNodeConfig::lcm_url, "lcm.url")
      .def_property_readonly("tilt_duration", [](const ControllerNodeConfig& c) { return c.controller.tilt_duration; },
                             "controller.tilt_duration, s")
      .def_property_readonly("law", [](const ControllerNodeConfig& c) { return c.controller.law; },
                             "controller.law")
      .def_property_readonly("kp", [](const ControllerNodeConfig& c) { return c.controller.gains.kp; },
                             "controller.gains.kp, eta order")
      .def_property_readonly("max_thrust", [](const ControllerNodeConfig& c) { return c.controller.max_thrust; },
                             "controller.max_thrust, N")
      .def_property_readonly("state_timeout", [](const ControllerNodeConfig& c) { return c.limits.state_timeout; },
                             "limits.state_timeout, s")
      .def_property_readonly("switching_policy", [](const ControllerNodeConfig& c) {
        return std::string(PolicyInfoOf(c.controller.policy.kind).name);
      }, "the registry name of the switching policy")
      .def_property_readonly("policy_options", [](const ControllerNodeConfig& c) {
        py::dict options;  // the chosen policy's options, in registry order
        for (const PolicyOption& o : PolicyInfoOf(c.controller.policy.kind).options)
          options[o.name] = c.controller.policy.*o.field;
        return options;
      }, "{option: value} of the chosen policy (spread_ticks as resolved for the rate)")
      .def_property_readonly("tilt_control", [](const ControllerNodeConfig& c) { return c.controller.tilt_control; },
                             "controller.tilt_control: control while tilting")
      .def_property_readonly("failed_thrusters", [](const ControllerNodeConfig& c) {
        std::vector<int> failed;
        for (int k = 0; k < 4; ++k)
          if (c.controller.failed_thrusters[static_cast<size_t>(k)]) failed.push_back(k);
        return failed;
      }, "indices 0..3 the allocator leaves out")
      .def_property_readonly("channels", [](const ControllerNodeConfig& c) {
        return py::dict(py::arg("state") = c.channels.state, py::arg("setpoint") = c.channels.setpoint,
                        py::arg("thrust") = c.channels.thrust, py::arg("status") = c.channels.status,
                        py::arg("rollouts") = c.channels.rollouts);
      }, "{state, setpoint, thrust, status, rollouts}: the LCM channel names")
      .def_property_readonly("publish_rollouts", [](const ControllerNodeConfig& c) { return c.publish_rollouts; },
                             "debug.publish_rollouts: the predictive evaluations' rollouts on channels.rollouts")
      .def_property_readonly("tick_on_state", [](const ControllerNodeConfig& c) { return c.tick_on_state; },
                             "loop.tick_on_state: a tick per new state")
      .def_property_readonly("signing", [](const ControllerNodeConfig& c) {
        return py::dict(py::arg("key_file") = c.signing.key_file, py::arg("link_id") = c.signing.link_id,
                        py::arg("max_age") = c.signing.max_age);
      }, "{key_file, link_id, max_age}: signed messages (key_file empty: off)")
      .def("to_yaml", &FormatControllerConfig, "The configuration as YAML (format_controller_config).")
      .def("__eq__", [](const ControllerNodeConfig& a, const py::object& other) {
        return py::isinstance<ControllerNodeConfig>(other) &&
               FormatControllerConfig(a) == FormatControllerConfig(other.cast<const ControllerNodeConfig&>());
      }, py::arg("other"), py::is_operator())
      .def("__repr__", [](const ControllerNodeConfig& c) {
        return "ControllerNodeConfig(rate=" + detail::Num(c.rate) + ", law=" +
               LawInfoOf(c.controller.law).name + ", switching_policy=" +
               PolicyInfoOf(c.controller.policy.kind).name + ", tilt_duration=" +
               detail::Num(c.controller.tilt_duration) + ", lcm_url='" + c.lcm_url + "', signed=" +
               (c.signing.enabled() ? "True" : "False") + ")";
      })
      // Pickled as its YAML text, read back through the same parser (validated again).
      .def(py::pickle([](const ControllerNodeConfig& c) { return FormatControllerConfig(c); },
                      [](const std::string& text) { return ParseControllerConfig(text, "<pickle>"); }));


  m.def("parse_controller_config", [](const std::string& text, const std::string& source,
                                      const std::optional<std::string>& switching_policy, const std::string& base_dir) {
    return ParseControllerConfig(text, source, PolicyOverride(switching_policy), base_dir, {ShippedDirs()});
  }, py::arg("text"), py::arg("source") = "<config>", py::arg("switching_policy") = py::none(),
        py::arg("base_dir") = ".",
        "Parses YAML text over the defaults and validates it; raises ConfigError (a ValueError). "
        "switching_policy: a registry name overriding controller.policy.name, as "
        "tturt-controller --switching-policy does; base_dir: where relative file names in it are.");
  m.def("load_controller_config", [](const std::string& path, const std::optional<std::string>& switching_policy) {
    return LoadControllerConfig(path, PolicyOverride(switching_policy), {ShippedDirs()});
  }, py::arg("path"), py::arg("switching_policy") = py::none(),
        "Reads and validates a configuration file (as tturt-controller --config); raises ConfigError.");
  m.def("format_controller_config", &FormatControllerConfig, py::arg("config"),
        "The configuration as YAML, every key with its unit and meaning (parses back to an equal one).");
  m.def("describe_controller_config", [] {
    ControllerNodeConfig config;
    config.Validate();
    return bind::FieldDocRows(yaml_io::Describe([&](Archive* a) { config.Serialize(a); }));
  }, "The reference of every key of the daemon's configuration: [{path, kind, default, unit, doc}].");
  m.def("default_controller_config", [] {
    ControllerNodeConfig c;
    c.Validate();
    return c;
  }, "The built-in defaults (what config/controller.yaml writes out), validated.");
  // --- translators (bytes <-> plain values), for round-trip tests ------------
  m.def("encode_vehicle_state", [](std::int64_t utime, const Vector6& eta, const Vector6& nu, double alpha,
                                   std::int64_t source, std::int64_t vehicle_digest, std::int64_t servo_digest) {
    return ToBytes(ToMessage(VehicleState{utime, eta, nu, alpha, source, vehicle_digest, servo_digest}));
  }, py::arg("utime"), py::arg("eta"), py::arg("nu"), py::arg("alpha"), py::arg("source") = 0,
        py::arg("vehicle_digest") = 0, py::arg("servo_digest") = 0,
        "An encoded vehicle_state_t (source and digests 0: not stated).");
  // --- parameter digests (digest.hpp) ------------------------------------------
  m.def("vehicle_digest", &VehicleDigest, py::arg("vehicle"),
        "The digest of a vehicle that vehicle_state_t.vehicle_digest states (63 bits, never 0).");
  m.def("servo_digest", &ServoDigest, py::arg("tilt_duration"), "The digest of a tilt duration, s.");
  m.def("controller_digest", &ControllerDigest, py::arg("params"), "The digest of a ControllerParams.");
  m.def("decode_vehicle_state", [](const py::bytes& data) {
    const VehicleState s = FromMessage(FromBytes<msgs::vehicle_state_t>(data, "vehicle_state_t"));
    return py::make_tuple(s.utime, s.eta, s.nu, s.alpha);
  }, py::arg("data"), "(utime, eta, nu, alpha) of an encoded vehicle_state_t; ValueError if it is not one.");
  m.def("encode_setpoint", [](std::int64_t utime, const Vector6& eta_d) {
    return ToBytes(ToMessage(Setpoint{utime, eta_d}));
  }, py::arg("utime"), py::arg("eta_d"), "An encoded setpoint_t.");
  m.def("decode_setpoint", [](const py::bytes& data) {
    const Setpoint s = FromMessage(FromBytes<msgs::setpoint_t>(data, "setpoint_t"));
    return py::make_tuple(s.utime, s.eta_d);
  }, py::arg("data"), "(utime, eta_d) of an encoded setpoint_t; ValueError if it is not one.");
  m.def("encode_thrust_command", [](std::int64_t utime, std::int64_t state_utime, const Vector4& thrust,
                                    double alpha_command, Configuration configuration, bool tilting,
                                    std::int32_t valid_us, std::int64_t source) {
    return ToBytes(ToMessage(
        ThrustCommand{utime, state_utime, thrust, alpha_command, configuration, tilting, valid_us, source}));
  }, py::arg("utime"), py::arg("state_utime"), py::arg("thrust"), py::arg("alpha_command"), py::arg("configuration"),
        py::arg("tilting"), py::arg("valid_us") = 0, py::arg("source") = 0, "An encoded thrust_command_t.");
  m.def("decode_thrust_command", [](const py::bytes& data) {
    const ThrustCommand c = FromMessage(FromBytes<msgs::thrust_command_t>(data, "thrust_command_t"));
    return py::make_tuple(c.utime, c.state_utime, c.thrust, c.alpha_command, c.configuration, c.tilting);
  }, py::arg("data"), "(utime, state_utime, thrust, alpha_command, configuration, tilting) of an encoded "
                      "thrust_command_t; ValueError if it is not one.");

  // --- controller node -----------------------------------------------------
  py::class_<ControllerNode>(m, "ControllerNode", "tturt-controller's logic: packets in, packets out.")
      .def(py::init<ControllerNodeConfig, std::int64_t>(), py::arg("config"), py::arg("source_id") = 1)
      .def("on_thrust_packet", [](ControllerNode& n, const py::bytes& data, std::int64_t now_us) {
        const std::string s = data;
        n.OnThrustPacket(s.data(), s.size(), now_us);
      }, py::arg("data"), py::arg("now_us"), "A packet heard on the thrust channel: another controller's is a fault.")
      .def("on_state_packet", [](ControllerNode& n, const py::bytes& data, std::int64_t now_us) {
        const std::string s = data;
        n.OnStatePacket(s.data(), s.size(), now_us);
      }, py::arg("data"), py::arg("now_us"), "A packet from the state channel at monotonic time now_us (us).")
      .def("on_setpoint_packet", [](ControllerNode& n, const py::bytes& data, std::int64_t now_us) {
        const std::string s = data;
        n.OnSetpointPacket(s.data(), s.size(), now_us);
      }, py::arg("data"), py::arg("now_us"), "A packet from the set point channel at monotonic time now_us (us).")
      .def("authenticate", [](ControllerNode& n, const std::string& channel, const py::bytes& data,
                              std::int64_t wall_us) -> std::optional<py::bytes> {
        const std::string s = data;
        std::size_t size = 0;
        if (!n.Authenticate(channel, s.data(), s.size(), wall_us, &size)) return std::nullopt;
        return py::bytes(s.data(), size);
      }, py::arg("channel"), py::arg("data"), py::arg("wall_us"),
           "With signing configured: the message without its signature, or None when refused (counted). "
           "Without: the packet unchanged.")
      .def("pair_with_plant", &ControllerNode::PairWithPlant, py::arg("source"),
           "Take states only from the plant of this vehicle_state_t.source (0: any).")
      .def("check_digests", &ControllerNode::CheckDigests, py::arg("on"),
           "Off: states of other vehicle or servo digests are taken (a controller that misjudges its servo).")
      .def_property_readonly("foreign_states", &ControllerNode::foreign_states, "states of another plant, refused")
      .def_property_readonly("mismatched_states", &ControllerNode::mismatched_states,
                             "states refused: their vehicle or servo digest is not this controller's")
      .def_property_readonly("mismatch", &ControllerNode::mismatch, "the last mismatch in words ('' before any)")
      .def_property_readonly("vehicle_digest", &ControllerNode::vehicle_digest, "of its vehicle model")
      .def_property_readonly("servo_digest", &ControllerNode::servo_digest, "of its tilt duration")
      .def_property_readonly("controller_digest", &ControllerNode::controller_digest, "of its controller section")
      .def("tick", [](ControllerNode& n, std::int64_t now_us) { return ToBytes(n.Tick(now_us)); }, py::arg("now_us"),
           "One control tick; returns the encoded thrust_command_t.")
      .def("record_timing", &ControllerNode::RecordTiming, py::arg("period_error_us"), py::arg("compute_us"),
           py::arg("missed_deadlines"), "The shell's timing of the tick just run (for the status statistics).")
      .def("status_due", &ControllerNode::StatusDue, "True when a status message should follow the tick just run.")
      .def("status", [](ControllerNode& n, std::int64_t now_us) { return ToBytes(n.Status(now_us)); },
           py::arg("now_us"), "Encoded controller_status_t.")
      .def("finished_rollouts", [](const ControllerNode& n) -> py::object {
        const msgs::rollouts_t* r = n.FinishedRollouts();
        return r == nullptr ? py::object(py::none()) : py::object(ToBytes(*r));
      }, "The encoded rollouts_t of the evaluation the tick just run finished (debug.publish_rollouts), or None.")
      .def("stop_command", [](ControllerNode& n, std::int64_t now_us) { return ToBytes(n.StopCommand(now_us)); },
           py::arg("now_us"), "The all-zero thrust_command_t sent before exiting (encoded); the node stops.");

  // --- signed messages -----------------------------------------------------
  m.attr("SIGNING_AVAILABLE") = SigningAvailable();
  m.attr("SIGNATURE_BYTES") = kSignatureBytes;
  m.attr("SIGNATURE_MAGIC") = py::bytes(kSignatureMagic, sizeof kSignatureMagic);
  py::class_<SignedLink>(m, "SignedLink",
                         "One end of the signed links (HMAC-SHA256 trailer, after MAVLink 2): seals what it sends, "
                         "opens what it receives; the daemons' own implementation.")
      .def(py::init([](const std::string& key_file, int link_id, double max_age) {
             return SignedLink(SigningConfig{key_file, link_id, max_age});
           }),
           py::arg("key_file"), py::arg("link_id") = 0, py::arg("max_age") = 0.5,
           "key_file: 64 hex digits, mode 600 (empty: off). ValueError for a bad key file.")
      .def_property_readonly("enabled", &SignedLink::enabled, "a key is configured")
      .def("seal", [](SignedLink& l, const std::string& channel, const py::bytes& payload, std::int64_t wall_us) {
        const std::string s = payload;
        const std::vector<std::uint8_t>& out = l.Seal(channel, s.data(), s.size(), wall_us);
        return py::bytes(reinterpret_cast<const char*>(out.data()), out.size());
      }, py::arg("channel"), py::arg("payload"), py::arg("wall_us"),
           "The encoded message as sent on `channel` at wall-clock time wall_us (us): signed when enabled.")
      .def("open", [](SignedLink& l, const std::string& channel, const py::bytes& data, std::int64_t wall_us) {
        const std::string s = data;
        std::size_t size = 0;
        const SignatureVerdict v = l.Open(channel, s.data(), s.size(), wall_us, &size);
        return py::make_tuple(ToString(v), v == SignatureVerdict::kAccepted ? py::object(py::bytes(s.data(), size))
                                                                           : py::object(py::none()));
      }, py::arg("channel"), py::arg("data"), py::arg("wall_us"),
           "(verdict, message): 'accepted' and the message without its signature, or 'unsigned', "
           "'bad_signature', 'replayed', 'old' and None.")
      .def_property_readonly("counts", [](const SignedLink& l) {
        const SignatureCounts& c = l.counts();
        py::dict d;
        d["accepted"] = c.accepted;
        d["unsigned"] = c.unsigned_messages;
        d["bad_signature"] = c.bad_signature;
        d["replayed"] = c.replayed;
        d["old"] = c.old;
        return d;
      }, "messages opened, by verdict");

  // --- sim node ------------------------------------------------------------
  // Registered before the function returning it, so that its signature names the class.
  py::class_<SimNodeConfig>(m, "SimNodeConfig", "tturt-sim's configuration (make it with make_sim_config).");
  m.def("make_sim_config", [](const PlantParams& plant, const Vector6& eta0, double step, double sensor_rate,
                              double sensor_delay, const Vector6& eta_std, const Vector6& nu_std, std::uint64_t seed,
                              double command_timeout, double loss, double burst, std::int64_t burst_length,
                              double duplicate, double reorder, std::uint64_t fault_seed) {
    SimNodeConfig c;
    c.faults = {loss, burst, burst_length, duplicate, reorder, fault_seed};
    c.plant = plant;
    c.eta0 = eta0;
    c.step = step;
    c.sensor_rate = sensor_rate;
    c.sensor_delay = sensor_delay;
    c.noise.eta_std = eta_std;
    c.noise.nu_std = nu_std;
    c.noise.seed = seed;
    c.command_timeout = command_timeout;
    c.Validate();
    return c;
  }, py::arg("plant"), py::arg("eta0"), py::arg("step") = 0.001, py::arg("sensor_rate") = 100.0,
        py::arg("sensor_delay") = 0.0, py::arg("eta_std") = Vector6::Zero(), py::arg("nu_std") = Vector6::Zero(),
        py::arg("seed") = 0, py::arg("command_timeout") = 0.5, py::arg("loss") = 0.0, py::arg("burst") = 0.0,
        py::arg("burst_length") = 10, py::arg("duplicate") = 0.0, py::arg("reorder") = 0.0,
        py::arg("fault_seed") = 0,
        "tturt-sim's configuration (its command-line options), validated: ValueError naming the field.");
  py::class_<SimNode>(m, "SimNode", "tturt-sim's logic: thrust packets in, state packets out.")
      .def(py::init<const SimNodeConfig&, std::int64_t>(), py::arg("config"), py::arg("source_id") = 1)
      .def("on_thrust_packet", [](SimNode& n, const py::bytes& data) {
        const std::string s = data;
        n.OnThrustPacket(s.data(), s.size());
      }, py::arg("data"), "An encoded thrust_command_t; undecodable or non-finite ones are counted and ignored.")
      .def("sample", [](SimNode& n, std::int64_t now_us) {
        py::list out;
        for (const auto& msg : n.Sample(now_us)) out.append(ToBytes(msg));
        return out;
      }, py::arg("now_us"), "Encoded states due now (a new sample when one is due at this step).")
      .def("advance", &SimNode::Advance, "One physics step with the last commanded thrust.")
      .def_property_readonly("time", &SimNode::time, "simulated time, s")
      .def_property_readonly("eta", [](const SimNode& n) { return Vector6(n.state().eta); }, "true pose, m and rad")
      .def_property_readonly("nu", [](const SimNode& n) { return Vector6(n.state().nu); }, "true body velocity")
      .def_property_readonly("applied_thrust", [](const SimNode& n) { return Vector4(n.applied_thrust()); },
                             "the thrust the plant gets now, N (zero once the last command expired)")
      .def_property_readonly("commands_received", &SimNode::commands_received, "thrust commands accepted")
      .def_property_readonly("lost", &SimNode::lost, "states lost by the injected link faults")
      .def_property_readonly("duplicated", &SimNode::duplicated, "states sent twice by the injected faults")
      .def_property_readonly("reordered", &SimNode::reordered, "states overtaken by the next by the injected faults")
      .def_property_readonly("rejected_packets", &SimNode::rejected_packets, "thrust packets refused");
}
