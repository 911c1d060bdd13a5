// The strict reader's values (yaml_reader.cpp): one YAML node to one C++ value, checked,
// with file:line and the field's path in every refusal. No state: where the node is
// (its file and path) comes in an At.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "yaml_common.hpp"

namespace tturt::yaml_detail {

/// Where a node is: its file and the field's path, for messages.
struct At {
  std::string source;  // a copy: a frame of the reader may move while an At is alive
  std::string path;
  /// Throws ParamError "source:line: path: why".
  [[noreturn]] void Fail(const YAML::Node& node, const std::string& why) const;
  At Sub(const std::string& suffix) const { return {source, path + suffix}; }
};

/// The node as written, for messages: a scalar's text (a quoted one in quotes), else its kind.
std::string Shown(const YAML::Node& node);
/// Levenshtein distance, for "did you mean": keys are short.
std::size_t EditDistance(const std::string& a, const std::string& b);

/// A number: "inf" and "-inf" (quoted too: JSON has no infinity), never a digit
/// separator; `unit` "rad": no more than a full turn (degrees written as radians).
double ReadNumber(const At& at, const YAML::Node& node, const char* unit);
bool ReadBool(const At& at, const YAML::Node& node);
std::string ReadString(const At& at, const YAML::Node& node);
/// A whole number of type I (int, std::int64_t, std::uint64_t).
template <class I>
I ReadInteger(const At& at, const YAML::Node& node);
/// Thruster indices 0..3, each once (ThrusterIndexProblem's rule), as four flags.
std::array<bool, 4> ReadThrusterList(const At& at, const YAML::Node& node);
/// A switching policy's name, of the core's registry.
SwitchingPolicy ReadPolicyName(const At& at, const YAML::Node& node);
/// One of `names`' values.
int ReadEnum(const At& at, const YAML::Node& node, const std::vector<EnumName>& names);
/// Keys are plain names, each once (yaml-cpp keeps the last of a duplicate).
void CheckKeys(const At& at, const YAML::Node& map);
/// The file a struct's value names: a bare name is a shipped file of `search_dirs`
/// (NAME.yaml), anything else a path relative to `dir`; it must exist.
std::string ResolveFile(const At& at, const YAML::Node& node, const std::vector<std::string>& search_dirs,
                        const std::string& dir);

}  // namespace tturt::yaml_detail
