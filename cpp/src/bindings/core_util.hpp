// Helpers shared by the _core binding files (files, pickling, state methods, enum names).
#pragma once

#include <cctype>
#include <type_traits>
#include <utility>
#include <cmath>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "tturt/allocator.hpp"
#include "tturt/batch.hpp"
#include "tturt/names.hpp"
#include "tturt/scenario.hpp"
#include "tturt/yaml_io.hpp"
#include "bare_rk4.hpp"
#include "bind_util.hpp"
#include "validate.hpp"
#include "tturt/controller.hpp"
#include "tturt/policy.hpp"
#include "tturt/plant.hpp"
#include "tturt/simulator.hpp"
#include "tturt/thrusters.hpp"
#include "tturt/tilt_servo.hpp"
#include "tturt/vehicle.hpp"

namespace tturt::bind {

namespace py = pybind11;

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
inline std::string Shortest(const py::handle& value) {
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
/// True for a struct with a Validate() of no arguments (Gains and ControllerParams have none).
template <class T, class = void>
struct HasValidate : std::false_type {};
template <class T>
struct HasValidate<T, std::void_t<decltype(std::declval<const T&>().Validate())>> : std::true_type {};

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
                  [](const std::string& path, const std::vector<std::string>& dirs, bool validate) {
                    T value{};
                    const ReadReport report = yaml_io::ReadFile(path, [&](Archive* a) { value.Serialize(a); }, {dirs});
                    if (validate) {
                      try {
                        if constexpr (HasValidate<T>::value)
                          value.Validate();
                        else
                          throw std::invalid_argument("validate: this struct is checked with what it belongs to");
                      } catch (const std::invalid_argument& e) {
                        throw yaml_io::Located(e, report, path);  // the bad field's file:line
                      }
                    }
                    return value;
                  },
                  py::arg("path"), py::arg("search_dirs") = std::vector<std::string>{}, py::arg("validate") = false,
                  "Reads the file over the defaults (validated if `validate`: ValueError with the bad field's "
                  "file:line); ValueError naming file, line and field.")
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

// A registry name as a Python enum value's: "rate-gate" -> "RATE_GATE".
inline std::string EnumValueName(const char* name) {
  std::string out(name);
  for (char& c : out) c = c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace tturt::bind
