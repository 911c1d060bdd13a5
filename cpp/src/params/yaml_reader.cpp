// The strict YAML reader of serialize.hpp's descriptions: every key known, every value
// checked, file:line in every message; files naming files (a struct's value may be a
// file's name); `controller: {preset: ...}` read in layers.
#include "tturt/thrusters.hpp"
#include "yaml_common.hpp"
#include "yaml_values.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

namespace tturt {

using namespace yaml_detail;

namespace {

// Refuses what is not a regular file, naming what it is.
void CheckRegular(const std::string& path, const struct stat& info, const std::string& what) {
  if (S_ISREG(info.st_mode)) return;
  if (S_ISDIR(info.st_mode)) throw ParamError(path + ": is a folder, not a " + what);
  const char* kind = S_ISFIFO(info.st_mode)   ? "a FIFO"
                     : S_ISCHR(info.st_mode)  ? "a character device"
                     : S_ISBLK(info.st_mode)  ? "a block device"
                     : S_ISSOCK(info.st_mode) ? "a socket"
                                              : "not a regular file";
  throw ParamError(path + ": is " + std::string(kind) + ", not a " + what + " (a regular file)");
}

}  // namespace

std::string yaml_io::ReadRegularFile(const std::string& path, std::size_t limit, const std::string& what) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) throw ParamError(path + ": cannot read: " + std::strerror(errno));
  CheckRegular(path, info, what);  // before the open: a socket cannot be opened, a FIFO may block
  // O_NONBLOCK: should the file have become a FIFO since, the open still returns at once.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw ParamError(path + ": cannot read: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, &info) != 0) throw ParamError(path + ": cannot read: " + std::strerror(errno));
  CheckRegular(path, info, what);  // what was opened
  const auto too_large = [&](const std::string& size) {
    return ParamError(path + ": " + size + " bytes; a " + what + " is at most " + std::to_string(limit) + " bytes");
  };
  if (static_cast<std::uintmax_t>(info.st_size) > limit) throw too_large(std::to_string(info.st_size));
  // Sized by the file (plus one byte, to see it grow), grown only for files that say 0
  // (/proc) or grow while read, never beyond limit + 1.
  std::string bytes(static_cast<std::size_t>(info.st_size) + 1, '\0');
  std::size_t got = 0;
  while (true) {
    if (got == bytes.size()) {
      if (got > limit) break;
      bytes.resize(std::min(limit + 1, 2 * got + 4096));
    }
    const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw ParamError(path + ": read error: " + std::strerror(errno));
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got > limit) throw too_large("over " + std::to_string(limit));
  bytes.resize(got);
  return bytes;
}

std::string yaml_io::ReadText(const std::string& path) {
  return ReadRegularFile(path, yaml_io::kMaxFileBytes, "parameter file");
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
    if (const YAML::Node n = Child(f)) *value = ReadNumber(Here(f), n, f.unit);
  }
  void Visit(const FieldInfo& f, std::int64_t* value) override {
    if (const YAML::Node n = Child(f)) *value = ReadInteger<std::int64_t>(Here(f), n);
  }
  void Visit(const FieldInfo& f, std::uint64_t* value) override {
    if (const YAML::Node n = Child(f)) *value = ReadInteger<std::uint64_t>(Here(f), n);
  }
  void Visit(const FieldInfo& f, int* value) override {
    if (const YAML::Node n = Child(f)) *value = ReadInteger<int>(Here(f), n);
  }
  void Visit(const FieldInfo& f, bool* value) override {
    if (const YAML::Node n = Child(f)) *value = ReadBool(Here(f), n);
  }
  void Visit(const FieldInfo& f, std::string* value) override {
    if (const YAML::Node n = Child(f)) *value = ReadString(Here(f), n);
  }
  void Visit(const FieldInfo& f, Vector3* value) override { Vector(f, value->data(), 3); }
  void Visit(const FieldInfo& f, Vector6* value) override { Vector(f, value->data(), 6); }
  void Visit(const FieldInfo& f, std::array<bool, 4>* value) override {
    if (const YAML::Node n = Child(f)) *value = ReadThrusterList(Here(f), n);
  }
  void VisitEnum(const FieldInfo& f, int* value, const std::vector<EnumName>& names) override {
    if (const YAML::Node n = Child(f)) *value = ReadEnum(Here(f), n, names);
  }

  // `policy: NAME` or `policy: {name: NAME, OPTION: VALUE...}`: the options of that policy only.
  void Visit(const FieldInfo& f, PolicyParams* value) override {
    const YAML::Node n = Child(f);
    if (!n) return;
    const At at = Here(f);
    if (n.IsScalar()) {  // `policy: predictive`: the policy with its default options
      value->kind = ReadPolicyName(at.Sub(".name"), n);
      return;
    }
    if (!n.IsMap()) at.Fail(n, std::string("expected a policy name or a mapping with `name`, got ") + KindOf(n));
    CheckKeys(at, n);
    if (const YAML::Node name = n["name"]) value->kind = ReadPolicyName(at.Sub(".name"), name);
    Note(at.path + ".name", n["name"] ? n["name"] : n);
    const PolicyInfo& info = PolicyInfoOf(value->kind);
    for (const auto& item : n) {
      const std::string key = item.first.Scalar();
      if (key != "name") PolicyOption(info, at.Sub("." + key), item, value);
    }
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
        Here(f).Sub(std::string(".") + kPresetKey)
            .Fail(name, std::string("expected the name of a preset or its file, got ") + KindOf(name));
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
    Here(f).Fail(n, std::string("expected a mapping or the name of a file, got ") + KindOf(n));
  }
  bool NextLayer() override {
    if (pending_.empty() || pending_.back().path != frames_.back().path) return false;
    Pop();  // the preset's layer: every key of its file known
    frames_.push_back(std::move(pending_.back()));
    pending_.pop_back();
    CheckKeys({frames_.back().source, frames_.back().path}, frames_.back().node);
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
  At Here(const FieldInfo& f) const { return {frames_.back().source, Path(f)}; }

  void Note(const std::string& path, const YAML::Node& at) {
    if (report_) report_->where[path] = frames_.back().source + ":" + std::to_string(at.Mark().line + 1);
  }

  void PolicyOption(const PolicyInfo& info, const At& at, const std::pair<YAML::Node, YAML::Node>& item,
                    PolicyParams* value) {
    const std::string key = item.first.Scalar();
    const tturt::PolicyOption* option = nullptr;
    for (const tturt::PolicyOption& o : info.options)
      if (key == o.name) option = &o;
    if (option == nullptr) {
      std::vector<std::string> names;
      for (const tturt::PolicyOption& o : info.options) names.push_back(o.name);
      at.Fail(item.first, std::string("is not an option of policy '") + info.name + "'" +
                              (names.empty() ? " (it has none)" : "; its options: " + Join(names)));
    }
    const double v = ReadNumber(at, item.second, option->unit);
    Note(at.path, item.first);
    try {
      SetPolicyOption(*value, key, v);
    } catch (const std::invalid_argument& e) {
      std::string why = e.what();
      why = why.substr(why.find(": ") == std::string::npos ? 0 : why.find(": ") + 2);
      at.Fail(item.second, why);
    }
  }

  void Push(const YAML::Node& node, const std::string& path, const std::string& source, const std::string& dir) {
    frames_.push_back({node, path, source, dir, {}, {}});
    CheckKeys({frames_.back().source, path}, node);  // the frame's copy: `source` may be the last frame's
  }

  // The mapping that the file named by `name` holds, as the struct at `path` (`key`: the
  // key that named it, for messages).
  void PushFile(const YAML::Node& name, const std::string& path, const std::string& key = "") {
    const At at{frames_.back().source, key.empty() ? path : key};
    if (frames_.size() > 8) At{frames_.back().source, path}.Fail(name, "files name each other more than 8 deep");
    const std::string file = ResolveFile(at, name, options_.search_dirs, frames_.back().dir);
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
        if (hint.empty() && EditDistance(key, k) <= 2) hint = " (did you mean " + k + "?)";
      At{f.source, f.path.empty() ? key : f.path + "." + key}.Fail(
          item.first, "unknown key" + hint + "; " + (f.path.empty() ? std::string("the file has ") : f.path + " has ") +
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
        if (item.first.Scalar() == f.name)
          Here(f).Fail(item.first, "no value; give one, or leave the key out for the default");
    }
    if (n.Tag() != "?" && n.Tag() != "!" && !n.Tag().empty())
      Here(f).Fail(n, "YAML tags (" + n.Tag() + ") are not used in parameter files");
    Note(Path(f), n);
    return n;
  }

  void Vector(const FieldInfo& f, double* data, int size) {
    const YAML::Node n = Child(f);
    if (!n) return;
    const At at = Here(f);
    if (!n.IsSequence() || static_cast<int>(n.size()) != size)
      at.Fail(n, "expected a list of " + std::to_string(size) + " numbers, got " +
                     (n.IsSequence() ? "a list of " + std::to_string(n.size()) : std::string(KindOf(n))));
    const std::vector<std::string> units = SplitUnits(f.unit, size);
    for (int i = 0; i < size; ++i) data[i] = ReadNumber(at.Sub("[" + std::to_string(i) + "]"), n[i], units[i].c_str());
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
