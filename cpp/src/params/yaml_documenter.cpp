// The documenter of serialize.hpp's descriptions: one row per key (docs/parameters.md,
// tturt config reference).
#include "yaml_common.hpp"

namespace tturt {

using namespace yaml_detail;

namespace {

class Documenter final : public Archive {
 public:
  std::vector<FieldDoc> rows;

  void Visit(const FieldInfo& f, double* v) override { Row(f, "number", Number(*v)); }
  void Visit(const FieldInfo& f, std::int64_t* v) override { Row(f, "whole number", std::to_string(*v)); }
  void Visit(const FieldInfo& f, std::uint64_t* v) override { Row(f, "whole number", std::to_string(*v)); }
  void Visit(const FieldInfo& f, int* v) override { Row(f, "whole number", std::to_string(*v)); }
  void Visit(const FieldInfo& f, bool* v) override { Row(f, "true/false", *v ? "true" : "false"); }
  void Visit(const FieldInfo& f, std::string* v) override { Row(f, "string", ScalarText(*v)); }
  void Visit(const FieldInfo& f, Vector3* v) override { Row(f, "3 numbers", List(v->data(), 3)); }
  void Visit(const FieldInfo& f, Vector6* v) override { Row(f, "6 numbers", List(v->data(), 6)); }
  void Visit(const FieldInfo& f, std::array<bool, 4>* v) override {
    std::vector<std::string> items;
    for (int i = 0; i < 4; ++i)
      if ((*v)[i]) items.push_back(std::to_string(i));
    Row(f, "thruster indices", "[" + Join(items) + "]");
  }
  void Visit(const FieldInfo& f, PolicyParams* v) override {
    std::vector<std::string> names;
    for (const PolicyInfo& p : SwitchingPolicies()) names.push_back(p.name);
    Row({(std::string(f.name) + ".name").c_str(), "", ("one of " + Join(names) + "; " + f.doc).c_str()}, "name",
        PolicyInfoOf(v->kind).name);
    // Each option once, with the policies that read it.
    std::vector<std::pair<const PolicyOption*, std::vector<std::string>>> options;
    for (const PolicyInfo& p : SwitchingPolicies())
      for (const PolicyOption& o : p.options) {
        auto it = std::find_if(options.begin(), options.end(),
                               [&](const auto& entry) { return std::string(entry.first->name) == o.name; });
        if (it == options.end()) it = options.insert(options.end(), {&o, {}});
        it->second.push_back(p.name);
      }
    const PolicyParams defaults;
    for (const auto& [o, policies] : options) {
      const std::string key = std::string(f.name) + "." + o->name;
      const std::string doc = std::string(o->doc) + " (" + Join(policies) + ")";
      Row({key.c_str(), o->unit, doc.c_str()}, "number", Number(defaults.*(o->field)));
    }
  }
  void VisitEnum(const FieldInfo& f, int* v, const std::vector<EnumName>& names) override {
    Row(f, "one of " + Join(AllNames(names)), NameOf(names, *v));
  }

 protected:
  bool BeginStruct(const FieldInfo& f) override {
    Row(f, "section", "");
    path_.push_back(f.name);
    return true;
  }
  void EndStruct() override { path_.pop_back(); }

 private:
  std::string Prefix() const { return path_.empty() ? "" : Join(path_, ".") + "."; }
  void Row(const FieldInfo& f, const std::string& kind, const std::string& value) {
    rows.push_back({Prefix() + f.name, kind, value, f.unit ? f.unit : "", f.doc ? f.doc : ""});
  }
  static std::string List(const double* data, int size) {
    std::vector<std::string> items;
    for (int i = 0; i < size; ++i) items.push_back(Number(data[i]));
    return "[" + Join(items) + "]";
  }
  std::vector<std::string> path_;
};

}  // namespace

namespace yaml_io {

std::vector<FieldDoc> Describe(const Visitor& visit) {
  Documenter documenter;
  visit(&documenter);
  return documenter.rows;
}

}  // namespace yaml_io
}  // namespace tturt
