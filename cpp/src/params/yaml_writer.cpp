// The YAML writer of serialize.hpp's descriptions: every field, its unit and meaning as a
// comment (angles also in degrees).
#include "yaml_common.hpp"

#include <sstream>

namespace tturt {

using namespace yaml_detail;

namespace {

class Writer final : public Archive {
 public:
  explicit Writer(bool comments) : comments_(comments) {}
  std::string text;

  void Visit(const FieldInfo& f, double* v) override {
    Key(f, f.unit && std::string(f.unit) == "rad" ? *v : std::numeric_limits<double>::quiet_NaN());
    text += " " + Number(*v) + "\n";
  }
  void Visit(const FieldInfo& f, std::int64_t* v) override { Line(f, std::to_string(*v)); }
  void Visit(const FieldInfo& f, std::uint64_t* v) override { Line(f, std::to_string(*v)); }
  void Visit(const FieldInfo& f, int* v) override { Line(f, std::to_string(*v)); }
  void Visit(const FieldInfo& f, bool* v) override { Line(f, *v ? "true" : "false"); }
  void Visit(const FieldInfo& f, std::string* v) override { Line(f, ScalarText(*v)); }
  void Visit(const FieldInfo& f, Vector3* v) override { Line(f, List(v->data(), 3)); }
  void Visit(const FieldInfo& f, Vector6* v) override { Line(f, List(v->data(), 6)); }
  void Visit(const FieldInfo& f, std::array<bool, 4>* v) override {
    std::vector<std::string> items;
    for (int i = 0; i < 4; ++i)
      if ((*v)[i]) items.push_back(std::to_string(i));
    Line(f, "[" + Join(items) + "]");
  }
  void Visit(const FieldInfo& f, PolicyParams* v) override {
    const PolicyInfo& info = PolicyInfoOf(v->kind);
    Key(f);
    text += "\n";
    ++depth_;
    std::vector<std::string> names;
    for (const PolicyInfo& p : SwitchingPolicies()) names.push_back(p.name);
    Line({"name", "", ("one of " + Join(names) + ": " + info.doc).c_str()}, info.name);
    for (const PolicyOption& o : info.options) Line({o.name, o.unit, o.doc}, Number(v->*(o.field)));
    --depth_;
  }
  void VisitEnum(const FieldInfo& f, int* v, const std::vector<EnumName>& names) override {
    const std::string doc = std::string(f.doc) + " (" + Join(AllNames(names)) + ")";
    Line({f.name, f.unit, doc.c_str()}, NameOf(names, *v));
  }

 protected:
  bool BeginStruct(const FieldInfo& f) override {
    if (depth_ == 0 && !text.empty()) text += "\n";
    Key(f);
    text += "\n";
    ++depth_;
    return true;
  }
  void EndStruct() override { --depth_; }

 private:
  void Key(const FieldInfo& f, double angle = std::numeric_limits<double>::quiet_NaN()) {
    const std::string indent(2 * depth_, ' ');
    const std::string comment = Comment(f, angle);
    if (comments_ && !comment.empty()) text += indent + "# " + comment + "\n";
    text += indent + f.name + ":";
  }
  void Line(const FieldInfo& f, const std::string& value) {
    Key(f);
    text += " " + value + "\n";
  }
  static std::string List(const double* data, int size) {
    std::vector<std::string> items;
    for (int i = 0; i < size; ++i) items.push_back(Number(data[i]));
    return "[" + Join(items) + "]";
  }
  int depth_ = 0;
  bool comments_;
};

// ---------------------------------------------------------------------------------

}  // namespace

namespace yaml_io {

std::string Write(const Visitor& visit, const std::string& header, bool comments) {
  Writer writer(comments);
  visit(&writer);
  std::string out;
  std::istringstream lines(header);
  for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  if (!out.empty()) out += "\n";
  return out + writer.text;
}

}  // namespace yaml_io
}  // namespace tturt
