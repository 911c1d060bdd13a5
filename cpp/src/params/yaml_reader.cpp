// The strict YAML reader of serialize.hpp's descriptions: every key known, every value
// checked, file:line in every message; files naming files (a struct's value may be a
// file's name); `controller: {preset: ...}` read in layers.
#include "tturt/thrusters.hpp"
#include "yaml_common.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace tturt {

using namespace yaml_detail;

std::string yaml_io::ReadText(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw ParamError(path + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParamError(path + ": cannot read: " + std::strerror(errno));
  const auto size = fs::file_size(path, ec);
  if (!ec && size > yaml_io::kMaxFileBytes)
    throw ParamError(path + ": " + std::to_string(size) + " bytes; a parameter file is at most " +
                     std::to_string(yaml_io::kMaxFileBytes) + " bytes");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ParamError(path + ": read error");
  return text.str();
}

bool yaml_io::LooksLikeToml(const std::string& text) {
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    line.erase(0, line.find_first_not_of(" \t\r\xef\xbb\xbf"));
    line.erase(line.find_last_not_of(" \t\r") + 1);
    if (line.empty() || line[0] == '#') continue;
    if (line.size() < 3 || line.front() != '[' || line.back() != ']') return false;
    const std::string name = line.substr(1, line.size() - 2);
    return std::all_of(name.begin(), name.end(),
                       [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-' || c == '.' || c == '['; });
  }
  return false;
}

namespace {

using yaml_io::ReadText;

class Reader final : public Archive {
 public:
  Reader(const ReadOptions& options, ReadReport* report) : options_(options), report_(report) {}

  void Root(const YAML::Node& node, const std::string& source, const std::string& dir, const Visitor& visit) {
    if (node.IsNull()) {  // an empty file: every default
      frames_.push_back({YAML::Node(YAML::NodeType::Map), "", source, dir, {}, {}});
    } else {
      if (!node.IsMap())
        throw ParamError(source + ":" + std::to_string(node.Mark().line + 1) +
                         ": expected a mapping of keys to values at the top, got " + KindOf(node));
      Push(node, "", source, dir);
    }
    visit(this);
    Pop();
  }

  void Visit(const FieldInfo& f, double* value) override {
    if (const YAML::Node n = Child(f)) *value = Number(f, n, Path(f), f.unit);
  }
  void Visit(const FieldInfo& f, std::int64_t* value) override {
    if (const YAML::Node n = Child(f)) *value = Integer<std::int64_t>(f, n);
  }
  void Visit(const FieldInfo& f, std::uint64_t* value) override {
    if (const YAML::Node n = Child(f)) *value = Integer<std::uint64_t>(f, n);
  }
  void Visit(const FieldInfo& f, int* value) override {
    if (const YAML::Node n = Child(f)) *value = Integer<int>(f, n);
  }
  void Visit(const FieldInfo& f, bool* value) override {
    const YAML::Node n = Child(f);
    if (!n) return;
    const std::string s = n.IsScalar() && n.Tag() != "!" ? n.Scalar() : "";
    if (s == "true" || s == "True" || s == "TRUE") {
      *value = true;
    } else if (s == "false" || s == "False" || s == "FALSE") {
      *value = false;
    } else {
      Fail(n, Path(f), "expected true or false, got " + Shown(n));
    }
  }
  void Visit(const FieldInfo& f, std::string* value) override {
    const YAML::Node n = Child(f);
    if (!n) return;
    if (!n.IsScalar()) Fail(n, Path(f), std::string("expected a string, got ") + KindOf(n));
    *value = n.Scalar();
  }
  void Visit(const FieldInfo& f, Vector3* value) override { Vector(f, value->data(), 3); }
  void Visit(const FieldInfo& f, Vector6* value) override { Vector(f, value->data(), 6); }

  void Visit(const FieldInfo& f, std::array<bool, 4>* value) override {
    const YAML::Node n = Child(f);
    if (!n) return;
    const std::string path = Path(f);
    if (!n.IsSequence()) Fail(n, path, std::string("expected a list of thruster indices 0..3, got ") + KindOf(n));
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
      if (!problem.empty()) Fail(item, path, problem);
      flags[static_cast<std::size_t>(index)] = true;
    }
    *value = flags;
  }

  void Visit(const FieldInfo& f, PolicyParams* value) override {
    const YAML::Node n = Child(f);
    if (!n) return;
    const std::string path = Path(f);
    if (n.IsScalar()) {  // `policy: predictive`: the policy with its default options
      value->kind = PolicyByNameAt(n, path + ".name");
      return;
    }
    if (!n.IsMap()) Fail(n, path, std::string("expected a policy name or a mapping with `name`, got ") + KindOf(n));
    CheckDuplicates(n, path);
    if (const YAML::Node name = n["name"]) value->kind = PolicyByNameAt(name, path + ".name");
    Note(path + ".name", n["name"] ? n["name"] : n);
    const PolicyInfo& info = PolicyInfoOf(value->kind);
    for (const auto& item : n) {
      const std::string key = item.first.Scalar();
      if (key == "name") continue;
      const std::string option_path = path + "." + key;
      const PolicyOption* option = nullptr;
      for (const PolicyOption& o : info.options)
        if (key == o.name) option = &o;
      if (option == nullptr) {
        std::vector<std::string> names;
        for (const PolicyOption& o : info.options) names.push_back(o.name);
        Fail(item.first, option_path,
             std::string("is not an option of policy '") + info.name + "'" +
                 (names.empty() ? " (it has none)" : "; its options: " + Join(names)));
      }
      const double v = Number({option->name, option->unit, option->doc}, item.second, option_path, option->unit);
      Note(option_path, item.first);
      try {
        SetPolicyOption(*value, key, v);
      } catch (const std::invalid_argument& e) {
        std::string why = e.what();
        why = why.substr(why.find(": ") == std::string::npos ? 0 : why.find(": ") + 2);
        Fail(item.second, option_path, why);
      }
    }
  }

  void VisitEnum(const FieldInfo& f, int* value, const std::vector<EnumName>& names) override {
    const YAML::Node n = Child(f);
    if (!n) return;
    const std::string s = n.IsScalar() ? n.Scalar() : "";
    for (const EnumName& e : names)
      if (s == e.name) {
        *value = e.value;
        return;
      }
    Fail(n, Path(f), "must be one of " + Quoted(names) + ", got " + Shown(n));
  }

 protected:
  bool BeginStruct(const FieldInfo& f) override {
    const YAML::Node n = Child(f);
    if (!n) return false;
    const std::string path = Path(f);
    if (n.IsMap() && std::string(f.name) == "controller" && n[kPresetKey]) {
      // `controller: {preset: NAME, KEY: VALUE...}`: the preset's file first, then the
      // mapping's own keys over it (nested mappings merge key by key).
      const YAML::Node name = n[kPresetKey];
      if (!name.IsScalar() || name.Scalar().empty())
        Fail(name, path + "." + kPresetKey,
             std::string("expected the name of a preset or its file, got ") + KindOf(name));
      pending_.push_back({n, path, frames_.back().source, frames_.back().dir, {kPresetKey}, {}});
      PushFile(name, path, path + "." + kPresetKey);
      return true;
    }
    if (n.IsMap()) {
      Push(n, path, frames_.back().source, frames_.back().dir);
      return true;
    }
    if (n.IsScalar() && !n.Scalar().empty()) {  // the name of a file holding this struct
      PushFile(n, path);
      return true;
    }
    Fail(n, path, std::string("expected a mapping or the name of a file, got ") + KindOf(n));
  }
  bool NextLayer() override {
    if (pending_.empty() || pending_.back().path != frames_.back().path) return false;
    Pop();  // the preset's layer: every key of its file known
    frames_.push_back(std::move(pending_.back()));
    pending_.pop_back();
    CheckDuplicates(frames_.back().node, frames_.back().path);
    return true;
  }
  void EndStruct() override { Pop(); }

 private:
  struct Frame {
    YAML::Node node;
    std::string path, source, dir;
    std::set<std::string> seen;
    std::vector<std::string> order;  // the keys in the description's order
  };

  std::string Path(const FieldInfo& f) const {
    return frames_.back().path.empty() ? f.name : frames_.back().path + "." + f.name;
  }

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& path, const std::string& why) const {
    throw ParamError(frames_.back().source + ":" + std::to_string(at.Mark().line + 1) + ": " + path + ": " + why);
  }

  void Note(const std::string& path, const YAML::Node& at) {
    if (report_) report_->where[path] = frames_.back().source + ":" + std::to_string(at.Mark().line + 1);
  }

  // Levenshtein distance, for "did you mean": keys are short.
  static std::size_t Distance(const std::string& a, const std::string& b) {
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

  static std::string Shown(const YAML::Node& n) {
    if (!n.IsScalar()) return KindOf(n);
    return n.Tag() == "!" ? "\"" + n.Scalar() + "\"" : n.Scalar();
  }

  void CheckDuplicates(const YAML::Node& map, const std::string& path) const {
    std::map<std::string, int> first;
    for (const auto& item : map) {
      if (!item.first.IsScalar())
        Fail(item.first, path.empty() ? "(top)" : path, "keys must be plain names");
      const std::string key = item.first.Scalar();
      const auto [it, inserted] = first.emplace(key, item.first.Mark().line + 1);
      if (!inserted)
        Fail(item.first, path.empty() ? key : path + "." + key,
             "duplicate key (first at line " + std::to_string(it->second) + ")");
    }
  }

  void Push(const YAML::Node& node, const std::string& path, const std::string& source, const std::string& dir) {
    frames_.push_back({node, path, source, dir, {}, {}});
    CheckDuplicates(node, path);
  }

  // The mapping that the file named by `name` holds, as the struct at `path` (`key`: the
  // key that named it, for messages).
  void PushFile(const YAML::Node& name, const std::string& path, const std::string& key = "") {
    if (frames_.size() > 8) Fail(name, path, "files name each other more than 8 deep");
    const std::string file = Resolve(name, key.empty() ? path : key);
    const YAML::Node included = Parse(ReadText(file), file);
    if (!included.IsMap() && !included.IsNull())
      throw ParamError(file + ":" + std::to_string(included.Mark().line + 1) + ": " + path +
                       ": expected a mapping, got " + KindOf(included));
    Push(included.IsNull() ? YAML::Node(YAML::NodeType::Map) : included, path, file,
         fs::path(file).parent_path().string());
  }

  // Every key of the mapping must have been visited: an unknown one is a typo, not a
  // setting to drop silently.
  void Pop() {
    const Frame& f = frames_.back();
    for (const auto& item : f.node) {
      const std::string key = item.first.Scalar();
      if (f.seen.count(key)) continue;
      std::string hint;
      for (const std::string& k : f.order)
        if (hint.empty() && Distance(key, k) <= 2) hint = " (did you mean " + k + "?)";
      Fail(item.first, f.path.empty() ? key : f.path + "." + key,
           "unknown key" + hint + "; " + (f.path.empty() ? std::string("the file has ") : f.path + " has ") +
               Join(f.order));
    }
    frames_.pop_back();
  }

  // The value of field f in the current mapping, or a null node; records it as seen.
  YAML::Node Child(const FieldInfo& f) {
    Frame& frame = frames_.back();
    if (frame.seen.insert(f.name).second) frame.order.push_back(f.name);
    const YAML::Node& map = frame.node;  // const: operator[] must not add the key
    const YAML::Node n = map[f.name];
    if (!n) return YAML::Node(YAML::NodeType::Undefined);
    // `rate:` with nothing after it is a value forgotten, not a default asked for.
    if (n.IsNull()) {
      for (const auto& item : map)  // a null value's mark is the next token's: report the key's line
        if (item.first.Scalar() == f.name) Fail(item.first, Path(f), "no value; give one, or leave the key out for the default");
    }
    if (n.Tag() != "?" && n.Tag() != "!" && !n.Tag().empty())
      Fail(n, Path(f), "YAML tags (" + n.Tag() + ") are not used in parameter files");
    Note(Path(f), n);
    return n;
  }

  double Number(const FieldInfo&, const YAML::Node& n, const std::string& path, const char* unit) const {
    if (!n.IsScalar()) Fail(n, path, std::string("expected a number, got ") + Shown(n));
    const std::string& s = n.Scalar();
    // JSON has no infinity: tturt's JSON files write "inf" (quoted); no other quoted number.
    if (n.Tag() == "!" && s != "inf" && s != "-inf") Fail(n, path, "expected a number, got " + Shown(n));
    double v;
    if (s == "inf" || s == "+inf") {
      v = std::numeric_limits<double>::infinity();
    } else if (s == "-inf") {
      v = -std::numeric_limits<double>::infinity();
    } else {
      try {
        v = n.as<double>();
      } catch (const YAML::Exception&) {
        Fail(n, path, "expected a number, got " + Shown(n));
      }
      // yaml-cpp reads "1_000" as 1; YAML 1.2 has no digit separators.
      if (s.find('_') != std::string::npos) Fail(n, path, "expected a number, got " + s);
    }
    if (unit && std::string(unit) == "rad" && std::isfinite(v) && std::abs(v) > 2.0 * kPi + 1e-9)
      Fail(n, path,
           Num(v) + " rad is more than a full turn: angles in files are in radians (" + Num(v) + " deg is " +
               Num(v * kDegree) + " rad)");
    return v;
  }

  template <class I>
  I Integer(const FieldInfo& f, const YAML::Node& n) const {
    const std::string path = Path(f);
    if (!n.IsScalar() || n.Tag() == "!") Fail(n, path, "expected a whole number, got " + Shown(n));
    try {
      return n.as<I>();
    } catch (const YAML::Exception&) {
      Fail(n, path, "expected a whole number, got " + Shown(n));
    }
  }

  void Vector(const FieldInfo& f, double* data, int size) {
    const YAML::Node n = Child(f);
    if (!n) return;
    const std::string path = Path(f);
    if (!n.IsSequence() || static_cast<int>(n.size()) != size)
      Fail(n, path, "expected a list of " + std::to_string(size) + " numbers, got " +
                        (n.IsSequence() ? "a list of " + std::to_string(n.size()) : std::string(KindOf(n))));
    const std::vector<std::string> units = SplitUnits(f.unit, size);
    for (int i = 0; i < size; ++i)
      data[i] = Number(f, n[i], path + "[" + std::to_string(i) + "]", units[i].c_str());
  }

  SwitchingPolicy PolicyByNameAt(const YAML::Node& n, const std::string& path) const {
    const std::string s = n.IsScalar() ? n.Scalar() : "";
    for (const PolicyInfo& info : SwitchingPolicies())
      if (s == info.name) return info.kind;
    std::vector<std::string> names;
    for (const PolicyInfo& info : SwitchingPolicies()) names.push_back(std::string("\"") + info.name + '"');
    Fail(n, path, "must be one of " + Join(names) + ", got " + Shown(n));
  }

  std::string Resolve(const YAML::Node& n, const std::string& path) const {
    const std::string name = n.Scalar();
    const bool bare = name.find('/') == std::string::npos && fs::path(name).extension().empty();
    if (bare) {
      std::vector<std::string> tried;
      for (const std::string& dir : options_.search_dirs) {
        const fs::path candidate = fs::path(dir) / (name + ".yaml");
        std::error_code ec;
        if (fs::is_regular_file(candidate, ec)) return candidate.string();
        tried.push_back(candidate.string());
      }
      std::vector<std::string> shipped;
      for (const std::string& dir : options_.search_dirs) {
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(dir, ec))
          if (entry.path().extension() == ".yaml") shipped.push_back(entry.path().stem().string());
      }
      std::sort(shipped.begin(), shipped.end());
      Fail(n, path, "expected a mapping of its keys, or a file holding one: '" + name +
                        "' is neither a file name ending in .yaml nor a shipped file" +
                        (shipped.empty() ? "" : " (shipped: " + Join(shipped) + ")"));
    }
    const fs::path p = fs::path(name).is_absolute() ? fs::path(name) : fs::path(frames_.back().dir) / name;
    std::error_code ec;
    if (!fs::exists(p, ec)) Fail(n, path, "file " + p.string() + " does not exist");
    return p.string();
  }

  static constexpr const char* kPresetKey = "preset";

  const ReadOptions& options_;
  ReadReport* report_;
  std::vector<Frame> frames_;
  std::vector<Frame> pending_;  // a controller mapping's own keys, read over its preset
};

// ---------------------------------------------------------------------------------

}  // namespace

namespace yaml_io {

ReadReport Read(const std::string& text, const std::string& source, const Visitor& visit, const ReadOptions& options,
                const std::string& base_dir) {
  ReadReport report;
  const YAML::Node root = Parse(text, source);
  Reader reader(options, &report);
  try {
    reader.Root(root, source, base_dir, visit);
  } catch (const YAML::Exception& e) {  // a conversion yaml-cpp refused in a way not caught above
    throw ParamError(source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  return report;
}

ReadReport ReadFile(const std::string& path, const Visitor& visit, const ReadOptions& options) {
  const std::string dir = fs::path(path).parent_path().string();
  return Read(ReadText(path), path, visit, options, dir.empty() ? "." : dir);
}

ParamError Located(const std::invalid_argument& error, const ReadReport& report, const std::string& source,
                   const std::string& prefix) {
  const std::string what = prefix + error.what();
  std::string path = what.substr(0, what.find_first_of("[: "));
  while (!path.empty()) {
    const auto it = report.where.find(path);
    if (it != report.where.end()) return ParamError(it->second + ": " + what);
    const auto dot = path.rfind('.');
    path = dot == std::string::npos ? "" : path.substr(0, dot);
  }
  return ParamError(source + ": " + what);
}

}  // namespace yaml_io
}  // namespace tturt
