#include "yaml_values.hpp"

#include <cstdint>
#include <map>

#include "tturt/thrusters.hpp"

namespace tturt::yaml_detail {

void At::Fail(const YAML::Node& node, const std::string& why) const {
  throw ParamError(source + ":" + std::to_string(node.Mark().line + 1) + ": " + path + ": " + why);
}

std::string Shown(const YAML::Node& n) {
  if (!n.IsScalar()) return KindOf(n);
  return n.Tag() == "!" ? "\"" + n.Scalar() + "\"" : n.Scalar();
}

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

double ReadNumber(const At& at, const YAML::Node& n, const char* unit) {
  if (!n.IsScalar()) at.Fail(n, std::string("expected a number, got ") + Shown(n));
  const std::string& s = n.Scalar();
  // JSON has no infinity: tturt's JSON files write "inf" (quoted); no other quoted number.
  if (n.Tag() == "!" && s != "inf" && s != "-inf") at.Fail(n, "expected a number, got " + Shown(n));
  double v;
  if (s == "inf" || s == "+inf") {
    v = std::numeric_limits<double>::infinity();
  } else if (s == "-inf") {
    v = -std::numeric_limits<double>::infinity();
  } else {
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      at.Fail(n, "expected a number, got " + Shown(n));
    }
    // yaml-cpp reads "1_000" as 1; YAML 1.2 has no digit separators.
    if (s.find('_') != std::string::npos) at.Fail(n, "expected a number, got " + s);
  }
  if (unit && std::string(unit) == "rad" && std::isfinite(v) && std::abs(v) > 2.0 * kPi + 1e-9)
    at.Fail(n, Num(v) + " rad is more than a full turn: angles in files are in radians (" + Num(v) + " deg is " +
                   Num(v * kDegree) + " rad)");
  return v;
}

bool ReadBool(const At& at, const YAML::Node& n) {
  const std::string s = n.IsScalar() && n.Tag() != "!" ? n.Scalar() : "";
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  at.Fail(n, "expected true or false, got " + Shown(n));
}

std::string ReadString(const At& at, const YAML::Node& n) {
  if (!n.IsScalar()) at.Fail(n, std::string("expected a string, got ") + KindOf(n));
  return n.Scalar();
}

template <class I>
I ReadInteger(const At& at, const YAML::Node& n) {
  if (!n.IsScalar() || n.Tag() == "!") at.Fail(n, "expected a whole number, got " + Shown(n));
  try {
    return n.as<I>();
  } catch (const YAML::Exception&) {
    at.Fail(n, "expected a whole number, got " + Shown(n));
  }
}
template int ReadInteger<int>(const At&, const YAML::Node&);
template std::int64_t ReadInteger<std::int64_t>(const At&, const YAML::Node&);
template std::uint64_t ReadInteger<std::uint64_t>(const At&, const YAML::Node&);

std::array<bool, 4> ReadThrusterList(const At& at, const YAML::Node& n) {
  if (!n.IsSequence()) at.Fail(n, std::string("expected a list of thruster indices 0..3, got ") + KindOf(n));
  std::array<bool, 4> flags{};
  for (const YAML::Node& item : n) {
    double index = std::numeric_limits<double>::quiet_NaN();
    if (item.IsScalar() && item.Tag() != "!") {
      try {
        index = item.as<double>();
      } catch (const YAML::Exception&) {
      }
    }
    const std::string problem = ThrusterIndexProblem(index, flags, Shown(item));
    if (!problem.empty()) at.Fail(item, problem);
    flags[static_cast<std::size_t>(index)] = true;
  }
  return flags;
}

SwitchingPolicy ReadPolicyName(const At& at, const YAML::Node& n) {
  const std::string s = n.IsScalar() ? n.Scalar() : "";
  for (const PolicyInfo& info : SwitchingPolicies())
    if (s == info.name) return info.kind;
  std::vector<std::string> names;
  for (const PolicyInfo& info : SwitchingPolicies()) names.push_back(std::string("\"") + info.name + '"');
  at.Fail(n, "must be one of " + Join(names) + ", got " + Shown(n));
}

int ReadEnum(const At& at, const YAML::Node& n, const std::vector<EnumName>& names) {
  const std::string s = n.IsScalar() ? n.Scalar() : "";
  for (const EnumName& e : names)
    if (s == e.name) return e.value;
  at.Fail(n, "must be one of " + Quoted(names) + ", got " + Shown(n));
}

void CheckKeys(const At& at, const YAML::Node& map) {
  std::map<std::string, int> first;
  for (const auto& item : map) {
    if (!item.first.IsScalar()) At{at.source, at.path.empty() ? "(top)" : at.path}.Fail(item.first, "keys must be plain names");
    const std::string key = item.first.Scalar();
    const auto [it, inserted] = first.emplace(key, item.first.Mark().line + 1);
    if (!inserted)
      At{at.source, at.path.empty() ? key : at.path + "." + key}.Fail(
          item.first, "duplicate key (first at line " + std::to_string(it->second) + ")");
  }
}

std::string ResolveFile(const At& at, const YAML::Node& n, const std::vector<std::string>& search_dirs,
                        const std::string& dir) {
  const std::string name = n.Scalar();
  const bool bare = name.find('/') == std::string::npos && fs::path(name).extension().empty();
  if (bare) {
    for (const std::string& d : search_dirs) {
      const fs::path candidate = fs::path(d) / (name + ".yaml");
      std::error_code ec;
      if (fs::is_regular_file(candidate, ec)) return candidate.string();
    }
    std::vector<std::string> shipped;
    for (const std::string& d : search_dirs) {
      std::error_code ec;
      for (const auto& entry : fs::directory_iterator(d, ec))
        if (entry.path().extension() == ".yaml") shipped.push_back(entry.path().stem().string());
    }
    std::sort(shipped.begin(), shipped.end());
    at.Fail(n, "expected a mapping of its keys, or a file holding one: '" + name +
                   "' is neither a file name ending in .yaml nor a shipped file" +
                   (shipped.empty() ? "" : " (shipped: " + Join(shipped) + ")"));
  }
  const fs::path p = fs::path(name).is_absolute() ? fs::path(name) : fs::path(dir) / name;
  std::error_code ec;
  if (!fs::exists(p, ec)) at.Fail(n, "file " + p.string() + " does not exist");
  return p.string();
}

}  // namespace tturt::yaml_detail
