// YAML files of the parameter structs, read and written from their one description
// (serialize.hpp) with yaml-cpp. Reading is strict: unknown keys, wrong types, duplicate
// keys and degrees where radians belong are errors naming the file, the line and the
// field. A string where a struct belongs names a file holding it (`vehicle: heavy.yaml`,
// relative to the file that names it) or a shipped one (`vehicle: tturt`, looked up in
// ReadOptions::search_dirs).
#pragma once

#include <functional>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "tturt/serialize.hpp"

namespace tturt {

/// A bad parameter file: "source:line: field: what is wrong". Derived from
/// std::invalid_argument so that the bindings turn it into a Python ValueError.
class ParamError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct ReadOptions {
  /// Where a bare name (no '/', no extension) is looked up as <dir>/<name>.yaml.
  std::vector<std::string> search_dirs;
};

/// What a read found: the line of every field the text set, by its path
/// ("controller.gains.kd"), and the file it came from.
struct ReadReport {
  std::map<std::string, std::string> where;  ///< path -> "source:line"
  bool Has(const std::string& path) const { return where.count(path) != 0; }
};

/// A field of the reference: its path, kind, default, unit and meaning.
struct FieldDoc {
  std::string path, kind, value, unit, doc;
};

namespace yaml_io {

using Visitor = std::function<void(Archive*)>;

/// Largest file read, bytes: a parameter file is a few kB.
constexpr std::size_t kMaxFileBytes = std::size_t{1} << 20;

/// Reads `text` (YAML; JSON is YAML too) over the fields `visit` points at; fields the
/// text leaves out keep their values. `source` names the text in messages, and relative
/// file names in it are taken from `base_dir`. Throws ParamError.
ReadReport Read(const std::string& text, const std::string& source, const Visitor& visit,
                const ReadOptions& options = {}, const std::string& base_dir = ".");
/// True for a TOML text (the first line that is not a comment is a `[table]` header).
bool LooksLikeToml(const std::string& text);
/// The bytes of the regular file at `path`, at most `limit`: a folder, a device, a FIFO
/// or a socket is refused before anything is read, the open never blocks, and at most
/// limit + 1 bytes are read (a file that grows while read is caught too). `what` names
/// the kind of file in messages. Throws ParamError naming the file.
std::string ReadRegularFile(const std::string& path, std::size_t limit, const std::string& what);
/// The text of the parameter file at `path`: ReadRegularFile with kMaxFileBytes.
std::string ReadText(const std::string& path);
/// Reads the file at `path` (at most kMaxFileBytes). Throws ParamError.
ReadReport ReadFile(const std::string& path, const Visitor& visit, const ReadOptions& options = {});
/// The fields as YAML, every one written, each with its unit and meaning as a comment;
/// `header` (lines without '#') opens the text. Reads back to equal values. Without
/// `comments`, the values alone: a canonical text of the values (what digests hash).
std::string Write(const Visitor& visit, const std::string& header = "", bool comments = true);
/// The reference of every field, in visiting order.
std::vector<FieldDoc> Describe(const Visitor& visit);
/// `error` from a Validate() ("gains.kd[2]: ...") with the file and line of that field
/// when the text set it (or of its closest enclosing field), prefixed by `prefix`.
ParamError Located(const std::invalid_argument& error, const ReadReport& report, const std::string& source,
                   const std::string& prefix = "");

}  // namespace yaml_io

/// Loads a T (a struct with Serialize) from YAML text over `value`.
template <class T>
T LoadYaml(const std::string& text, const std::string& source = "<yaml>", T value = T{},
           const ReadOptions& options = {}, ReadReport* report = nullptr) {
  ReadReport r = yaml_io::Read(text, source, [&](Archive* a) { value.Serialize(a); }, options);
  if (report) *report = r;
  return value;
}

/// Reads the file at `path` over a default T and validates it: an error of Validate() is
/// located at the file and line of its field (yaml_io::Located). Throws ParamError.
template <class T>
T LoadValidatedFile(const std::string& path, const ReadOptions& options = {}) {
  T value{};
  const ReadReport report = yaml_io::ReadFile(path, [&](Archive* a) { value.Serialize(a); }, options);
  try {
    value.Validate();
  } catch (const std::invalid_argument& e) {
    throw yaml_io::Located(e, report, path);
  }
  return value;
}

/// A T as YAML text with comments.
template <class T>
std::string DumpYaml(T value, const std::string& header = "") {
  return yaml_io::Write([&](Archive* a) { value.Serialize(a); }, header);
}

}  // namespace tturt
