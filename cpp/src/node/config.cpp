// tturt-controller configuration: validation, a strict parser of the TOML subset in
// config.hpp, and the writer. One schema (Fields) drives both the parser and the writer,
// so a key cannot be readable but not written, or the other way round.
#include "tturt/node/config.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "../validate.hpp"  // relative: found without an extra include directory

namespace tturt::node {
namespace {

// Shortest text that reads back to the same double: round trips and reads well
// in messages ("got 5000", not "got 5000.000000"). to_chars ignores the C locale.
std::string Num(double v, std::optional<int> precision = std::nullopt) {
  char buf[64];
  const auto r = precision ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, *precision)
                           : std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

template <typename E>
struct Choice {
  const char* name;
  E value;
};
constexpr Choice<ControlLaw> kLaws[] = {{"pd", ControlLaw::kPD}, {"pdsmc", ControlLaw::kPDSMC}};
constexpr Choice<SwitchingFunction> kSwitchingFunctions[] = {{"sigmoid", SwitchingFunction::kSigmoid},
                                                              {"sign", SwitchingFunction::kSign},
                                                              {"saturation", SwitchingFunction::kSaturation}};
const auto& ChoicesOf(const ControlLaw*) { return kLaws; }
const auto& ChoicesOf(const SwitchingFunction*) { return kSwitchingFunctions; }
// The switching policies' names come from the registry (policy.hpp), never from here.
const std::vector<Choice<SwitchingPolicy>>& ChoicesOf(const SwitchingPolicy*) {
  static const std::vector<Choice<SwitchingPolicy>> kPolicies = [] {
    std::vector<Choice<SwitchingPolicy>> out;
    for (const PolicyInfo& info : SwitchingPolicies()) out.push_back({info.name, info.kind});
    return out;
  }();
  return kPolicies;
}

template <typename E>
std::string QuotedChoices(const E* which) {
  std::vector<std::string> quoted;
  for (const auto& c : ChoicesOf(which)) quoted.push_back(std::string("\"") + c.name + '"');
  return Join(quoted);
}

// The registry's option `key` of `kind`, or nullptr.
const PolicyOption* FindPolicyOption(SwitchingPolicy kind, const std::string& key) {
  for (const PolicyOption& option : PolicyInfoOf(kind).options)
    if (key == option.name) return &option;
  return nullptr;
}

// The registry and the core name policy options "policy_options.<key>"; in the file they
// are the keys of the [policy] table: "policy.<key>".
std::string FileFieldNames(std::string message) {
  static const std::string kCore = "policy_options.";
  if (message.rfind(kCore, 0) == 0) message.replace(0, kCore.size(), "policy.");
  return message;
}

using Target = std::variant<double*, bool*, int*, std::string*, Vector3*, Vector6*, ThrusterSet*, ControlLaw*,
                            SwitchingFunction*, SwitchingPolicy*>;

struct Field {
  std::string table, key;
  Target target;
  std::string comment;
  bool angle = false;  // the writer adds the value in degrees to the comment
};

struct Table {
  const char* name;
  const char* comment;  // nullptr: [policy], whose keys and comment follow the chosen policy
};
constexpr const char* kPolicyTable = "policy";
constexpr Table kTables[] = {
    {"loop", "Control loop."},
    {"lcm", "LCM transport."},
    {"channels", "LCM channel names (non-empty, no whitespace)."},
    {"controller", "Switching PD / PD-SMC hovering controller (paper eqs. 11-15)."},
    {kPolicyTable, nullptr},
    {"gains", "Per-DOF gains, 6 numbers in eta order [x, y, z, roll, pitch, yaw]; defaults: the\n"
              "# paper's Table 1. Each DOF needs lambda > 0, kp > 0, p >= 0, a > 0 and\n"
              "# kd - lambda * M > 0 (eq. 18, M: the model's mass and added mass)."},
    {"limits", "What the controller accepts and commands."},
};

// The schema, in the order the writer emits it.
std::vector<Field> Fields(ControllerNodeConfig& c) {
  Limits& l = c.limits;
  ControllerParams& p = c.controller;
  return {
      {"loop", "rate", &c.rate, "Hz, control loop rate, 1 to 2000; the control period is 1 / rate"},
      {"loop", "status_rate", &c.status_rate, "Hz, rate of status messages, <= rate; 0: 10 Hz or the rate if lower"},
      {"loop", "realtime", &c.realtime, "true: try SCHED_FIFO scheduling at `priority` and mlockall"},
      {"loop", "priority", &c.priority, "SCHED_FIFO priority, integer 1 to 99"},
      {"lcm", "url", &c.lcm_url, "LCM provider URL (udpm://group:port?ttl=N; ttl=0 stays on this host)"},
      {"channels", "state", &c.channels.state, "vehicle state in (vehicle_state_t)"},
      {"channels", "setpoint", &c.channels.setpoint, "set point in (setpoint_t)"},
      {"channels", "thrust", &c.channels.thrust, "thrust commands out (thrust_command_t)"},
      {"channels", "status", &c.channels.status, "controller status out (controller_status_t)"},
      {"controller", "law", &p.law, "control law: \"pd\" or \"pdsmc\""},
      {"controller", "switching_function", &p.switching_function,
       "phi(s) of the sliding term: \"sigmoid\" (eq. 15), \"sign\" or \"saturation\" (clamp(a s, -1, 1))"},
      {"controller", "tilt_duration", &p.tilt_duration,
       "s, time to tilt between configurations (thrust off)"},
      {"controller", "position_reference", &p.position_reference,
       "m, position error of dimensionless error 1"},
      {"controller", "angle_reference", &p.angle_reference,
       "rad, angle error of dimensionless error 1", true},
      {"controller", "switching_policy", &p.policy.kind,
       "switching policy (when to change configuration), one of " + QuotedChoices(&p.policy.kind) +
           "; its options go in [policy]"},
      {"controller", "tilt_control", &p.tilt_control,
       "true: control while tilting through B(alpha)^+ at the measured servo angle (only for thrusters "
       "that may thrust while they rotate); false: thrust off while tilting (the paper)"},
      {"controller", "failed_thrusters", &p.failed_thrusters,
       "failed thrusters, never allocated: indices 0..3, e.g. [0, 2]; [] for none; at least two must work"},
      {"gains", "kp", &p.gains.kp, "Kp, proportional: N/m (x, y, z), N m/rad (roll, pitch, yaw)"},
      {"gains", "kd", &p.gains.kd, "Kd, derivative: N s/m (x, y, z), N m s/rad (roll, pitch, yaw)"},
      {"gains", "p", &p.gains.p, "P, sliding term amplitude: N (x, y, z), N m (roll, pitch, yaw)"},
      {"gains", "lambda", &p.gains.lambda, "Lambda, sliding surface s = e_dot + Lambda e: 1/s"},
      {"gains", "a", &p.gains.a, "a, switching function slope: s/m (x, y, z), s/rad (roll, pitch, yaw)"},
      {"limits", "max_thrust", &l.max_thrust,
       "N per thruster; larger commands are scaled down, keeping direction"},
      {"limits", "state_timeout", &l.state_timeout, "s; an older state means zero thrust from the next tick"},
      {"limits", "workspace_min", &l.workspace_min,
       "m, [x, y, z] earth frame (NED, z down): set points outside the box are rejected"},
      {"limits", "workspace_max", &l.workspace_max, "m, [x, y, z] earth frame, each > workspace_min"},
      {"limits", "max_setpoint_tilt", &l.max_setpoint_tilt,
       "rad, max |roll|, |pitch| of a set point, in (0, 85 deg]", true},
      {"limits", "max_state_distance", &l.max_state_distance, "m, max |x|, |y|, |z| of an accepted state"},
      {"limits", "max_state_tilt", &l.max_state_tilt, "rad, max |roll|, |pitch| of an accepted state", true},
      {"limits", "max_state_speed", &l.max_state_speed, "m/s, max |u|, |v|, |w| of an accepted state"},
      {"limits", "max_state_rate", &l.max_state_rate, "rad/s, max |p|, |q|, |r| of an accepted state"},
      {"limits", "max_tilt_error", &l.max_tilt_error,
       "rad, thrust only while the measured tilt is this close to the configuration's", true},
  };
}

struct Value {
  enum Kind { kNumber, kBool, kString, kArray } kind = kNumber;
  double number = 0.0;
  bool integer = false;  // written without '.', exponent, inf or nan (TOML's integer)
  bool boolean = false;
  std::string text;  // a string's value, a number's token
  std::vector<double> array;
};

const char* KindName(Value::Kind kind) {
  static const char* const kNames[] = {"a number", "a boolean", "a string", "an array"};
  return kNames[kind];
}

// TOML forbids control characters other than tab in strings and comments.
bool IsControl(char c) { return (static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f; }

class Parser {
 public:
  Parser(const std::string& text, const std::string& source, ControllerNodeConfig& config)
      : s_(text), source_(source), fields_(Fields(config)) {
    for (size_t k = 0; k < fields_.size(); ++k) index_[fields_[k].table + "." + fields_[k].key] = k;
  }

  // Fills the config; returns the line of each key given, to place validation errors.
  std::map<std::string, int> Run() {
    for (;;) {
      after_.clear();
      SkipBlanks();
      if (AtEnd()) return key_lines_;
      if (Peek() == '[') {
        Header();
      } else if (Peek() != '#' && Peek() != '\n' && Peek() != '\r') {
        KeyValue();
      }
      if (!EndOfLine()) Fail("unexpected text" + after_ + ": '" + RestOfLine() + "'");
    }
  }

 private:
  [[noreturn]] void Fail(const std::string& message, int line = 0) const {
    throw ConfigError(source_ + ":" + std::to_string(line ? line : line_) + ": " + message);
  }
  bool AtEnd() const { return i_ >= s_.size(); }
  char Peek() const { return AtEnd() ? '\0' : s_[i_]; }
  void SkipBlanks() {
    while (Peek() == ' ' || Peek() == '\t') ++i_;
  }
  bool Newline() {  // "\n" or "\r\n"
    const size_t n = Peek() == '\r' && i_ + 1 < s_.size() && s_[i_ + 1] == '\n' ? 2 : Peek() == '\n' ? 1 : 0;
    i_ += n;
    line_ += n > 0;
    return n > 0;
  }
  // Blanks, an optional comment, then the end of the line (or of the text).
  bool EndOfLine() {
    SkipBlanks();
    if (Peek() == '#')
      for (; !AtEnd() && s_[i_] != '\n' && s_[i_] != '\r'; ++i_)
        if (IsControl(s_[i_])) Fail("control character in a comment");
    return AtEnd() || Newline();
  }
  std::string RestOfLine(size_t begin = std::string::npos) const {
    if (begin == std::string::npos) begin = i_;
    return s_.substr(begin, s_.find_first_of("\r\n", begin) - begin);
  }
  std::string BareKey() {
    const size_t begin = i_;
    while (std::isalnum(static_cast<unsigned char>(Peek())) || Peek() == '_' || Peek() == '-') ++i_;
    return s_.substr(begin, i_ - begin);
  }
  // An unquoted token: a number, true or false (or garbage to report).
  std::string Word() {
    const size_t begin = i_;
    while (!AtEnd() && !std::strchr(" \t,[]#\r\n", s_[i_])) ++i_;
    return s_.substr(begin, i_ - begin);
  }

  // TOML decimal numbers only: optional sign, no leading zeros, digits on both sides of
  // '.', optional exponent; inf and nan. No underscores, hex, octal or binary. Scanned by
  // hand: std::regex recurses per character and overflows the stack on a long token.
  std::optional<Value> ParseNumber(std::string_view w, const std::string& name) const {
    Value v;
    v.text = w;
    const bool negative = !w.empty() && w[0] == '-';
    if (!w.empty() && (w[0] == '-' || w[0] == '+')) w.remove_prefix(1);  // from_chars takes no '+'
    size_t j = 0;
    const auto digits = [&] {
      const size_t begin = j;
      while (j < w.size() && w[j] >= '0' && w[j] <= '9') ++j;
      return j - begin;
    };
    if (w != "inf" && w != "nan") {
      const size_t int_digits = digits();
      if (int_digits == 0 || (int_digits > 1 && w[0] == '0')) return std::nullopt;
      v.integer = j == w.size();
      if (j < w.size() && w[j] == '.' && (++j, digits() == 0)) return std::nullopt;
      if (j < w.size() && (w[j] == 'e' || w[j] == 'E')) {
        if (++j < w.size() && (w[j] == '+' || w[j] == '-')) ++j;
        if (digits() == 0) return std::nullopt;
      }
      if (j != w.size()) return std::nullopt;
    }
    const auto r = std::from_chars(w.data(), w.data() + w.size(), v.number);
    if (r.ec != std::errc()) Fail(name + ": " + v.text + " is out of the range of a double");
    if (negative) v.number = -v.number;
    return v;
  }

  void Header() {
    ++i_;
    SkipBlanks();
    const std::string name = BareKey();
    SkipBlanks();
    if (name.empty() || Peek() != ']') Fail("expected a table header [name] (no dotted or array tables)");
    ++i_;
    std::vector<std::string> tables;
    for (const Table& t : kTables) tables.push_back(t.name);
    if (std::find(tables.begin(), tables.end(), name) == tables.end())
      Fail("unknown table [" + name + "]; the tables are " + Join(tables));
    if (auto [it, fresh] = table_lines_.emplace(name, line_); !fresh)
      Fail("duplicate table [" + name + "] (first at line " + std::to_string(it->second) + ")");
    table_ = name;
    after_ = " after [" + name + "]";
  }

  void KeyValue() {
    const size_t begin = i_;
    const std::string key = BareKey();
    if (!key.empty() && Peek() == '.')
      Fail("dotted keys (" + key + ".) are not supported: use a [table] header");
    SkipBlanks();
    if (key.empty() || Peek() != '=')
      Fail("expected [table], key = value or a comment, got '" + RestOfLine(begin) + "'");
    if (table_.empty()) Fail("key '" + key + "' is outside a table; put it under its [table]");
    const std::string name = table_ + "." + key;
    if (table_ == kPolicyTable) {  // checked against the chosen policy once the whole text is read
      PolicyOptionValue(key, name);
      return;
    }
    const auto found = index_.find(name);
    if (found == index_.end()) {
      std::vector<std::string> keys;
      for (const Field& f : fields_)
        if (f.table == table_) keys.push_back(f.key);
      Fail("unknown key '" + name + "'; [" + table_ + "] has " + Join(keys));
    }
    const int line = line_;
    if (auto [it, fresh] = key_lines_.emplace(name, line); !fresh)
      Fail("duplicate key '" + name + "' (first at line " + std::to_string(it->second) + ")");
    ++i_;
    SkipBlanks();
    Assign(fields_[found->second].target, ParseValue(name), name, line);
    after_ = " after the value of " + name;
  }

  void PolicyOptionValue(const std::string& key, const std::string& name) {
    const int line = line_;
    if (auto [it, fresh] = key_lines_.emplace(name, line); !fresh)
      Fail("duplicate key '" + name + "' (first at line " + std::to_string(it->second) + ")");
    ++i_;
    SkipBlanks();
    const Value v = ParseValue(name);
    if (v.kind != Value::kNumber) Fail(name + ": expected a number, got " + KindName(v.kind), line);
    policy_options_.push_back({key, v.number, line});
    after_ = " after the value of " + name;
  }

  Value ParseValue(const std::string& name) {
    Value v;
    if (Peek() == '"') {
      v.kind = Value::kString;
      for (++i_;;) {
        if (AtEnd() || Peek() == '\n' || Peek() == '\r') Fail(name + ": unterminated string");
        const char c = s_[i_++];
        if (c == '"') break;
        if (c == '\\') {
          if (Peek() != '"' && Peek() != '\\') Fail(name + ": unsupported escape (only \\\" and \\\\)");
          v.text += s_[i_++];
        } else if (IsControl(c)) {
          Fail(name + ": control character in string");
        } else {
          v.text += c;
        }
      }
    } else if (Peek() == '[') {  // numbers only; may span lines, with comments and a trailing comma
      v.kind = Value::kArray;
      const auto skip = [&] {
        while (EndOfLine() && !AtEnd()) {}
      };
      for (++i_;;) {
        skip();
        if (Peek() == ']') break;
        if (AtEnd()) Fail(name + ": unterminated array");
        const std::string w = Word();
        const std::optional<Value> n = ParseNumber(w, name);
        if (!n) Fail(name + ": expected a number in the array, got '" + (w.empty() ? RestOfLine() : w) + "'");
        v.array.push_back(n->number);
        skip();
        if (Peek() == ']') break;
        if (AtEnd()) Fail(name + ": unterminated array");
        if (Peek() != ',') Fail(name + ": expected ',' or ']' in the array, got '" + RestOfLine() + "'");
        ++i_;
      }
      ++i_;
    } else {
      const std::string w = Word();
      if (w.empty()) Fail(name + ": missing value");
      if (w == "true" || w == "false") {
        v.kind = Value::kBool;
        v.boolean = w == "true";
      } else if (const std::optional<Value> n = ParseNumber(w, name)) {
        v = *n;
      } else {
        Fail(name + ": expected a number, true/false, a \"string\" or an [array], got " + w);
      }
    }
    return v;
  }

  // Type checks happen here, against the field, and are reported at the key's line.
  void Assign(Target target, const Value& v, const std::string& name, int line) {
    const auto expect = [&](Value::Kind kind, const std::string& what) {
      if (v.kind != kind) Fail(name + ": expected " + what + ", got " + KindName(v.kind), line);
    };
    std::visit(
        [&](auto* out) {
          using T = std::remove_pointer_t<decltype(out)>;
          if constexpr (std::is_same_v<T, double>) {
            expect(Value::kNumber, "a number");
            *out = v.number;
          } else if constexpr (std::is_same_v<T, bool>) {
            expect(Value::kBool, "true or false");
            *out = v.boolean;
          } else if constexpr (std::is_same_v<T, int>) {
            expect(Value::kNumber, "an integer");
            if (!v.integer || std::abs(v.number) > 1e9)  // beyond int: no priority is that large
              Fail(name + ": expected an integer, got " + v.text, line);
            *out = static_cast<int>(v.number);
          } else if constexpr (std::is_same_v<T, std::string>) {
            expect(Value::kString, "a \"string\"");
            *out = v.text;
          } else if constexpr (std::is_same_v<T, Vector3> || std::is_same_v<T, Vector6>) {
            const std::string what = std::to_string(T::RowsAtCompileTime) + " numbers";
            expect(Value::kArray, "an array of " + what);
            if (v.array.size() != static_cast<size_t>(T::RowsAtCompileTime))
              Fail(name + ": expected " + what + ", got " + std::to_string(v.array.size()), line);
            for (int k = 0; k < T::RowsAtCompileTime; ++k) (*out)(k) = v.array[k];
          } else if constexpr (std::is_same_v<T, ThrusterSet>) {
            expect(Value::kArray, "an array of thruster indices 0..3");
            ThrusterSet set{};
            for (const double index : v.array) {
              if (!(index >= 0.0 && index <= 3.0) || index != std::floor(index))
                Fail(name + ": thruster indices are whole numbers 0..3, got " + Num(index), line);
              bool& listed = set[static_cast<size_t>(index)];
              if (listed) Fail(name + ": thruster " + Num(index) + " is listed twice", line);
              listed = true;
            }
            *out = set;
          } else {  // an enum given by name
            const std::string names = QuotedChoices(out);
            expect(Value::kString, "one of " + names);
            for (const auto& c : ChoicesOf(out)) {
              if (v.text == c.name) {
                *out = c.value;
                return;
              }
            }
            Fail(name + ": must be one of " + names + ", got \"" + v.text + "\"", line);
          }
        },
        target);
  }

 public:
  struct PolicyOptionEntry {
    std::string key;
    double value;
    int line;
  };
  /// The [policy] table's keys, in file order: resolved once the policy is known.
  const std::vector<PolicyOptionEntry>& policy_options() const { return policy_options_; }

 private:
  const std::string& s_;
  const std::string& source_;
  std::vector<PolicyOptionEntry> policy_options_;
  std::vector<Field> fields_;
  std::map<std::string, size_t> index_;  // "table.key" -> fields_
  std::map<std::string, int> key_lines_, table_lines_;
  std::string table_, after_;
  size_t i_ = 0;
  int line_ = 1;
};

std::string FormatValue(const Target& target) {
  return std::visit(
      [](auto* in) -> std::string {
        using T = std::remove_pointer_t<decltype(in)>;
        if constexpr (std::is_same_v<T, double>) {
          return Num(*in);
        } else if constexpr (std::is_same_v<T, bool>) {
          return *in ? "true" : "false";
        } else if constexpr (std::is_same_v<T, int>) {
          return std::to_string(*in);
        } else if constexpr (std::is_same_v<T, std::string>) {
          std::string quoted = "\"";
          for (char c : *in) quoted += c == '"' || c == '\\' ? std::string("\\") + c : std::string(1, c);
          return quoted + '"';
        } else if constexpr (std::is_same_v<T, Vector3> || std::is_same_v<T, Vector6>) {
          std::string list;
          for (int k = 0; k < T::RowsAtCompileTime; ++k) list += (k ? ", " : "") + Num((*in)(k));
          return "[" + list + "]";
        } else if constexpr (std::is_same_v<T, ThrusterSet>) {
          std::string list;
          for (size_t k = 0; k < in->size(); ++k)
            if ((*in)[k]) list += (list.empty() ? "" : ", ") + std::to_string(k);
          return "[" + list + "]";
        } else {
          for (const auto& c : ChoicesOf(in))
            if (c.value == *in) return std::string("\"") + c.name + '"';
          return "\"?\"";  // not a named value: the parser will reject it
        }
      },
      target);
}

// `text` as "# " comment lines of at most 100 characters, broken at spaces.
std::string Comment(const std::string& text) {
  constexpr size_t kWidth = 100 - 2;
  std::string out, line;
  std::istringstream words(text);
  for (std::string word; words >> word;) {
    if (!line.empty() && line.size() + 1 + word.size() > kWidth) {
      out += "# " + line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  return out + "# " + line + "\n";
}

const char* BoundText(PolicyOption::Bound bound) {
  switch (bound) {
    case PolicyOption::kNonNegative:
      return ">= 0";
    case PolicyOption::kPositive:
      return "> 0";
    case PolicyOption::kWhole:
      return "a whole number >= 1";
  }
  return "";
}

// The [policy] table: the chosen policy's options, their docs from the registry.
std::string FormatPolicyTable(const ControllerNodeConfig& config) {
  const PolicyParams& policy = config.controller.policy;
  const PolicyInfo& info = PolicyInfoOf(policy.kind);
  std::string out = "\n" + Comment(std::string("Options of the switching policy \"") + info.name +
                                   "\" ([controller] switching_policy): " + info.doc + ". " +
                                   (info.options.empty() ? "It has no options: this table stays empty."
                                                         : "Only this policy's options are accepted here; "
                                                           "a missing one keeps its default."));
  out += std::string("[") + kPolicyTable + "]\n";
  for (const PolicyOption& option : info.options) {
    const std::string unit = *option.unit ? std::string(option.unit) + ", " : "";
    std::string comment = unit + option.doc + "; " + BoundText(option.bound);
    std::string value = Num(policy.*option.field);
    const bool from_rate = option.field == &PolicyParams::spread_ticks && config.spread_ticks_from_rate;
    if (from_rate) {  // commented out: it keeps following the rate (a --rate override too)
      comment += ". While not set (commented out, as here) it is max(1, round(rate / 100)), so that "
                 "one evaluation spreads over about 10 ms whatever the loop rate, or more where a very "
                 "long tilt or horizon would not fit in 25 % of those ticks: " + value + " at " +
                 Num(config.rate) + " Hz";
    }
    out += Comment(comment) + (from_rate ? "# " : "") + option.name + " = " + value + "\n";
  }
  return out;
}

}  // namespace

ControllerParams DefaultNodeControllerParams() {
  ControllerParams params;
  params.policy.kind = SwitchingPolicy::kPredictive;
  return params;
}

double DefaultSpreadTicks(double rate) { return std::max(1.0, std::round(rate / 100.0)); }

double MinimumSpreadTicks(const ControllerParams& params, double rate) {
  const double per_tick = std::max(1.0, std::floor(kMaxRolloutTicksPerSecond / rate));
  return std::ceil(static_cast<double>(RolloutTicksPerEvaluation(params)) / per_tick);
}

void ControllerNodeConfig::Validate() {
  using detail::Fail;
  try {
    if (!(rate >= 1.0 && rate <= 2000.0)) Fail("loop.rate", "must be in [1, 2000] Hz, got " + Num(rate));
    if (!(status_rate >= 0.0 && status_rate <= rate))  // 0: the default, see EffectiveStatusRate
      Fail("loop.status_rate",
           "must be >= 0 and <= loop.rate (" + Num(rate) + " Hz), got " + Num(status_rate));
    if (priority < 1 || priority > 99)
      Fail("loop.priority", "must be in [1, 99], got " + std::to_string(priority));
    if (lcm_url.empty()) Fail("lcm.url", "must not be empty");
    if (std::any_of(lcm_url.begin(), lcm_url.end(), [](unsigned char c) { return std::isspace(c) || c < 0x20; }))
      Fail("lcm.url", "must not contain whitespace or control characters");
    using Channel = std::pair<const char*, const std::string&>;
    for (const auto& [name, value] :
         {Channel{"channels.state", channels.state}, {"channels.setpoint", channels.setpoint},
          {"channels.thrust", channels.thrust}, {"channels.status", channels.status}}) {
      if (value.empty()) Fail(name, "must not be empty");
      if (std::any_of(value.begin(), value.end(), [](unsigned char c) { return std::isspace(c); }))
        Fail(name, "must not contain whitespace, got \"" + value + "\"");
    }
    detail::RequirePositive("limits.max_thrust", limits.max_thrust);
    detail::RequirePositive("limits.state_timeout", limits.state_timeout);
    for (int k = 0; k < 3; ++k) {
      const std::string axis = std::string("[") + "xyz"[k] + "]";
      detail::RequireFinite("limits.workspace_min" + axis, limits.workspace_min(k));
      detail::RequireFinite("limits.workspace_max" + axis, limits.workspace_max(k));
      if (!(limits.workspace_min(k) < limits.workspace_max(k)))
        Fail("limits.workspace_max" + axis, "must be > limits.workspace_min" + axis + " (" +
                                                Num(limits.workspace_min(k)) + "), got " +
                                                Num(limits.workspace_max(k)));
    }
    if (!(limits.max_setpoint_tilt > 0.0 && limits.max_setpoint_tilt <= kMaxPitch))
      Fail("limits.max_setpoint_tilt", "must be in (0, 85 deg] = (0, " + Num(kMaxPitch) + "] rad, got " +
                                           Num(limits.max_setpoint_tilt));
    detail::RequirePositive("limits.max_state_distance", limits.max_state_distance);
    if (!(limits.max_state_tilt > 0.0 && limits.max_state_tilt <= kMaxPitch))  // Euler singularity
      Fail("limits.max_state_tilt", "must be in (0, 85 deg] = (0, " + Num(kMaxPitch) + "] rad, got " +
                                        Num(limits.max_state_tilt));
    detail::RequirePositive("limits.max_state_speed", limits.max_state_speed);
    detail::RequirePositive("limits.max_state_rate", limits.max_state_rate);
    if (!(limits.max_tilt_error > 0.0 && limits.max_tilt_error <= 45.0 * kDegree))
      Fail("limits.max_tilt_error", "must be in (0, 45 deg] = (0, " + Num(45.0 * kDegree) + "] rad, got " +
                                        Num(limits.max_tilt_error));
    // Checked here too so that these fields carry their table in the message.
    detail::RequireNonNegative("controller.tilt_duration", controller.tilt_duration);
    if (controller.tilt_duration > kMaxTiltDuration)
      Fail("controller.tilt_duration", "must be <= " + Num(kMaxTiltDuration) + " s, got " + Num(controller.tilt_duration));
    detail::RequirePositive("controller.position_reference", controller.position_reference);
    detail::RequirePositive("controller.angle_reference", controller.angle_reference);
    try {
      model.Validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("model.") + e.what());
    }
    controller.control_period = 1.0 / rate;
    // The controller's output stage enforces these two limits.
    controller.max_thrust = limits.max_thrust;
    controller.max_tilt_error = limits.max_tilt_error;
    PolicyParams& policy = controller.policy;
    if (spread_ticks_from_rate) policy.spread_ticks = DefaultSpreadTicks(rate);
    if (policy.kind == SwitchingPolicy::kPredictive && policy.horizon > 0.0 && policy.rollout_step > 0.0) {
      // Never a late tick: the rollouts of one control tick must fit the budget.
      const double least = MinimumSpreadTicks(controller, rate);
      if (spread_ticks_from_rate) {
        policy.spread_ticks = std::max(policy.spread_ticks, least);
      } else if (policy.spread_ticks < least) {
        Fail("policy.spread_ticks",
             "one predictive evaluation is " + std::to_string(RolloutTicksPerEvaluation(controller)) +
                 " rollout ticks; over " + Num(policy.spread_ticks) + " control tick(s) at " + Num(rate) +
                 " Hz that is more than the " + Num(std::max(1.0, std::floor(kMaxRolloutTicksPerSecond / rate))) +
                 " per tick that keep every tick on time: set it >= " + Num(least) +
                 " (or leave it unset), or shorten the tilt or horizon");
      }
    }
    try {
      (void)Allocator(model.width, model.length, controller.failed_thrusters);  // at least two working
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("controller.") + e.what());
    }
    controller.Validate(model);  // the gains and eq. 18: "gains.kd[z]: ...", the policy's options
  } catch (const ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw ConfigError(FileFieldNames(e.what()));
  }
}

ControllerNodeConfig ParseControllerConfig(const std::string& text, const std::string& source,
                                           std::optional<SwitchingPolicy> switching_policy) {
  ControllerNodeConfig config;
  Parser parser(text, source, config);
  const std::map<std::string, int> lines = parser.Run();
  // The whole text is read: the policy is known, whichever table came first.
  if (switching_policy) config.controller.policy.kind = *switching_policy;
  for (const Parser::PolicyOptionEntry& entry : parser.policy_options()) {
    try {
      SetPolicyOption(config.controller.policy, entry.key, entry.value);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(source + ":" + std::to_string(entry.line) + ": " + FileFieldNames(e.what()) +
                        (switching_policy ? " (the switching policy was overridden)" : ""));
    }
    if (FindPolicyOption(config.controller.policy.kind, entry.key)->field == &PolicyParams::spread_ticks)
      config.spread_ticks_from_rate = false;
  }
  try {
    config.Validate();
  } catch (const ConfigError& e) {
    // "gains.kd[z]: ..." -> the line of gains.kd, when the file set it.
    const std::string what = e.what();
    const auto line = lines.find(what.substr(0, what.find_first_of("[:")));
    throw ConfigError(source + (line != lines.end() ? ":" + std::to_string(line->second) : "") + ": " + what);
  }
  return config;
}

ControllerNodeConfig LoadControllerConfig(const std::string& path, std::optional<SwitchingPolicy> switching_policy) {
  std::error_code ec;
  // An ifstream opens a directory and reads nothing from it: that would be the defaults.
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": read error");
  return ParseControllerConfig(text.str(), path, switching_policy);
}

std::string FormatControllerConfig(const ControllerNodeConfig& config) {
  ControllerNodeConfig copy = config;  // Fields() points into a mutable config
  std::string out =
      "# tturt-controller configuration (TOML, read by tturt-controller --config FILE). Every\n"
      "# table and key is optional: a missing key keeps the built-in default. Units are SI,\n"
      "# angles in radians.\n";
  const std::vector<Field> fields = Fields(copy);
  for (const Table& t : kTables) {
    if (t.comment == nullptr) {
      out += FormatPolicyTable(copy);
      continue;
    }
    out += std::string("\n# ") + t.comment + "\n[" + t.name + "]\n";
    for (const Field& f : fields) {
      if (f.table != t.name) continue;
      std::string comment = f.comment;
      if (f.angle) comment += " (here " + Num(*std::get<double*>(f.target) / kDegree, 6) + " deg)";
      out += Comment(comment) + f.key + " = " + FormatValue(f.target) + "\n";
    }
  }
  return out;
}

}  // namespace tturt::node
