// Small helpers both binding modules share (header-only: _core and _node are separate
// extension modules).
#pragma once

#include <pybind11/pybind11.h>

#include <vector>

#include "tturt/yaml_io.hpp"

namespace tturt::bind {

/// The reference rows of a description as Python dicts: [{path, kind, default, unit, doc}].
inline pybind11::list FieldDocRows(const std::vector<FieldDoc>& docs) {
  namespace py = pybind11;
  py::list rows;
  for (const FieldDoc& d : docs)
    rows.append(py::dict(py::arg("path") = d.path, py::arg("kind") = d.kind, py::arg("default") = d.value,
                         py::arg("unit") = d.unit, py::arg("doc") = d.doc));
  return rows;
}

}  // namespace tturt::bind
