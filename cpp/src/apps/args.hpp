// A small command-line reader for the daemons: `--name value...` and `--flag`.
#pragma once

#include <filesystem>
#include <system_error>
#include <vector>

#include <cmath>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <set>
#include <string>
#include <vector>

namespace tturt::apps {

/// Where the shipped vehicle files are (`vehicle: tturt-long` in a file, --vehicle
/// tturt-long): <site-packages>/tturt/vehicles, beside the daemons' folder tturt/bin
/// (pip install .), then <prefix>/share/tturt/vehicles for daemons in <prefix>/bin (the
/// build without Python, cmake --install).
inline std::vector<std::string> ShippedDirs(const char* what = "vehicles") {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const std::filesystem::path root = exe.parent_path().parent_path();
  return {(root / what).string(), (root / "share" / "tturt" / what).string()};
}

/// Where bare names in parameter files are looked up: the shipped vehicles (`vehicle:
/// tturt-long`), then the controller presets (`controller: real-water`).
inline std::vector<std::string> SearchDirs() {
  std::vector<std::string> dirs = ShippedDirs("vehicles");
  for (std::string& dir : ShippedDirs("presets")) dirs.push_back(std::move(dir));
  return dirs;
}

/// A shipped vehicle's file for a bare name (no '/', no extension), else `name` itself.
inline std::string ShippedOrPath(const std::string& name) {
  const std::filesystem::path path(name);
  if (name.find('/') != std::string::npos || !path.extension().empty()) return name;
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) return name;  // a file of that name here
  std::set<std::string> shipped;
  for (const std::string& dir : ShippedDirs()) {
    const std::filesystem::path candidate = std::filesystem::path(dir) / (name + ".yaml");
    if (std::filesystem::is_regular_file(candidate, ec)) return candidate.string();
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec))
      if (entry.path().extension() == ".yaml") shipped.insert(entry.path().stem().string());
  }
  std::string names;
  for (const std::string& s : shipped) names += (names.empty() ? "" : ", ") + s;
  throw std::invalid_argument("--vehicle: no shipped vehicle '" + name + "'; choose one of " +
                              (names.empty() ? std::string("(none found)") : names) + " or give a YAML file");
}


class Args {
 public:
  /// `spec`: option name -> number of values (0 for a flag, -1 for one or more up to the
  /// next `--option`). Throws std::invalid_argument.
  Args(int argc, char** argv, const std::map<std::string, int>& spec) {
    for (int i = 1; i < argc; ++i) {
      std::string name = argv[i];
      if (name.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument '" + name + "'");
      name = name.substr(2);
      const auto it = spec.find(name);
      if (it == spec.end()) throw std::invalid_argument("unknown option '--" + name + "'");
      std::vector<std::string> values;
      if (it->second < 0) {
        while (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) values.emplace_back(argv[++i]);
        if (values.empty()) throw std::invalid_argument("--" + name + " needs at least one value");
      }
      for (int k = 0; k < it->second; ++k) {
        if (++i >= argc) throw std::invalid_argument("--" + name + " needs " + std::to_string(it->second) + " value(s)");
        values.emplace_back(argv[i]);
      }
      values_[name] = values;
    }
  }

  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::string str(const std::string& name, std::size_t i = 0) const { return values_.at(name).at(i); }
  const std::vector<std::string>& all(const std::string& name) const { return values_.at(name); }

  double number(const std::string& name, std::size_t i = 0) const {
    const std::string text = str(name, i);
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !std::isfinite(value))
      throw std::invalid_argument("--" + name + ": expected a finite number, got '" + text + "'");
    return value;
  }

  template <typename Vector>
  Vector vector(const std::string& name) const {
    Vector v;
    for (int i = 0; i < v.size(); ++i) v(i) = number(name, static_cast<std::size_t>(i));
    return v;
  }

 private:
  std::map<std::string, std::vector<std::string>> values_;
};

}  // namespace tturt::apps
