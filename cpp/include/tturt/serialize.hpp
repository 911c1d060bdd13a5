// One description of every parameter struct (in the manner of Drake's Serialize): each
// struct's Serialize(Archive*) visits its fields with a name, a unit and a meaning, and
// that one visit drives reading a file, writing one, and the parameter reference
// (docs/parameters.md). The archives (yaml_io.hpp) are the only parts that know a file
// format; this header and the descriptions (serialize.cpp) are pure: no I/O.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tturt/types.hpp"

namespace tturt {

struct PolicyParams;

/// What a field is, for every archive: its key, its unit(s) and what it means.
/// `unit` lists one unit per element for vectors ("m, m, m, rad, rad, rad") or one for
/// all; a unit of "rad" lets a reader refuse degrees given by mistake.
struct FieldInfo {
  const char* name;
  const char* unit;
  const char* doc;
};

/// A name of an enumerator, as every file and command line spells it.
struct EnumName {
  const char* name;
  int value;
};

/// The visitor every description is written against. Readers change the fields they
/// find, writers and the documenter read them.
class Archive {
 public:
  virtual ~Archive() = default;

  virtual void Visit(const FieldInfo& field, double* value) = 0;
  virtual void Visit(const FieldInfo& field, std::int64_t* value) = 0;
  virtual void Visit(const FieldInfo& field, std::uint64_t* value) = 0;
  virtual void Visit(const FieldInfo& field, int* value) = 0;
  virtual void Visit(const FieldInfo& field, bool* value) = 0;
  virtual void Visit(const FieldInfo& field, std::string* value) = 0;
  virtual void Visit(const FieldInfo& field, Vector3* value) = 0;
  virtual void Visit(const FieldInfo& field, Vector6* value) = 0;
  /// Thrusters as a list of indices 0..3 ([] for none).
  virtual void Visit(const FieldInfo& field, std::array<bool, 4>* value) = 0;
  /// A switching policy: `name` (the registry's) and that policy's own options.
  virtual void Visit(const FieldInfo& field, PolicyParams* value) = 0;
  /// An enumeration by name: `names` lists every accepted spelling.
  virtual void VisitEnum(const FieldInfo& field, int* value, const std::vector<EnumName>& names) = 0;

  /// A nested struct, as a mapping of its own fields (or, in files, the name of a file
  /// holding that mapping). A reader may visit it in layers (a base file, then the
  /// mapping's own keys over it: NextLayer).
  template <class T>
  void Visit(const FieldInfo& field, T* value) {
    if (BeginStruct(field)) {
      do value->Serialize(this);
      while (NextLayer());
      EndStruct();
    }
  }

  /// A group of fields that are not a struct of their own in C++ (a section of a file).
  template <class Body>
  void Group(const FieldInfo& field, Body&& body) {
    if (BeginStruct(field)) {
      do body();
      while (NextLayer());
      EndStruct();
    }
  }

  /// An enum class with a names table from the registry (names.hpp).
  template <class E>
  void VisitEnum(const FieldInfo& field, E* value, const std::vector<EnumName>& names) {
    int v = static_cast<int>(*value);
    VisitEnum(field, &v, names);
    *value = static_cast<E>(v);
  }

 protected:
  /// False when the struct is absent (a reader keeps its defaults).
  virtual bool BeginStruct(const FieldInfo& field) = 0;
  /// True to visit the struct begun once more, over what the last visit set.
  virtual bool NextLayer() { return false; }
  virtual void EndStruct() = 0;
};

}  // namespace tturt
