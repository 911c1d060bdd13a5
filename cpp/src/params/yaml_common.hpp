// What the YAML archives (yaml_reader.cpp, yaml_writer.cpp, yaml_documenter.cpp) share:
// unit lists, name lists, the strict parser, scalar and comment text.
#pragma once

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "tturt/policy.hpp"
#include "tturt/yaml_io.hpp"
#include "validate.hpp"

namespace tturt::yaml_detail {

namespace fs = std::filesystem;
using detail::Num;
using yaml_io::Visitor;

inline std::vector<std::string> SplitUnits(const char* unit, std::size_t count) {
  std::vector<std::string> out;
  std::string u = unit ? unit : "";
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = u.find(", ", start);
    out.push_back(u.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 2;
  }
  if (out.size() != count) out.assign(count, out.size() == 1 ? out[0] : std::string());
  return out;
}

inline std::string Join(const std::vector<std::string>& items, const char* separator = ", ") {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

inline std::vector<std::string> AllNames(const std::vector<EnumName>& names) {
  std::vector<std::string> out;
  for (const EnumName& n : names) out.push_back(n.name);
  return out;
}

inline std::string NameOf(const std::vector<EnumName>& names, int value) {
  for (const EnumName& n : names)
    if (n.value == value) return n.name;
  return "?";
}

inline std::string Quoted(const std::vector<EnumName>& names) {
  std::vector<std::string> out;
  for (const EnumName& n : names) out.push_back(std::string("\"") + n.name + '"');
  return Join(out);
}


inline YAML::Node Parse(const std::string& text, const std::string& source) {
  if (yaml_io::LooksLikeToml(text))
    throw ParamError(source + ": a TOML file; parameter files are YAML (tturt config migrate converts a "
                              "tturt-controller configuration of tturt 0.1)");
  if (text.size() > yaml_io::kMaxFileBytes)
    throw ParamError(source + ": " + std::to_string(text.size()) + " bytes; a parameter file is at most " +
                     std::to_string(yaml_io::kMaxFileBytes) + " bytes");
  // Not YAML::LoadAll: on some malformed input (a stray ',') its loop never ends and
  // fills memory with null documents (yaml-cpp issue 1040, fixed after 0.8.0; a 125-byte
  // file found by fuzz_yaml hung `tturt config check`). The documents are counted with
  // two parser steps at most, and the first one read by YAML::Load.
  struct DocumentCounter final : YAML::EventHandler {
    int documents = 0;
    YAML::Mark first, second;
    void OnDocumentStart(const YAML::Mark& mark) override {
      (++documents == 1 ? first : second) = mark;
    }
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
    void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
    void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
    void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
    void OnSequenceEnd() override {}
    void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
    void OnMapEnd() override {}
  };
  YAML::Node document;
  try {
    std::istringstream stream(text);
    YAML::Parser parser(stream);
    DocumentCounter counter;
    for (int step = 0; step < 2 && parser.HandleNextDocument(counter); ++step) {
    }
    if (counter.documents > 1 && counter.second.pos <= counter.first.pos)  // the parser stalled
      throw ParamError(source + ":" + std::to_string(counter.second.line + 1) +
                       ": not valid YAML: the parser cannot read on from line " +
                       std::to_string(counter.second.line + 1) + " (a stray ',' or a broken flow collection?)");
    if (counter.documents > 1)  // a second document would be dropped silently
      throw ParamError(source + ":" + std::to_string(counter.second.line + 1) +
                       ": a second YAML document (after ---); a parameter file holds one");
    if (counter.documents == 1) document = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {  // its own message is "bad file"
    throw ParamError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: nested deeper than the reader's " +
                     std::to_string(e.depth()) + " levels (a parameter file needs 4)");
  } catch (const YAML::Exception& e) {
    throw ParamError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  return document;
}

inline const char* KindOf(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Null: return "nothing";
    default: return node.Tag() == "!" ? "a string" : "a scalar";
  }
}

inline std::string Number(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  if (std::isnan(v)) return ".nan";
  return Num(v);
}

inline std::string Comment(const FieldInfo& f, double angle = std::numeric_limits<double>::quiet_NaN()) {
  std::string text;
  if (f.unit && *f.unit) text += f.unit;
  if (f.doc && *f.doc) text += (text.empty() ? "" : ": ") + std::string(f.doc);
  if (!std::isnan(angle)) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, angle / kDegree, std::chars_format::general, 6);
    text += " (here " + std::string(buf, r.ptr) + " deg)";
  }
  return text;
}

inline std::string ScalarText(const std::string& s) {
  YAML::Emitter out;
  out << s;
  return out.c_str();
}

}  // namespace tturt::yaml_detail
