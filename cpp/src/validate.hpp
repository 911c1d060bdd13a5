// Parameter checks shared by every Validate(): they throw std::invalid_argument
// naming the field, which the bindings turn into a Python ValueError.
#pragma once

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tturt::detail {

/// Shortest text that reads back to the same double ("5000", not "5000.000000");
/// to_chars ignores the C locale.
inline std::string Num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

[[noreturn]] inline void Fail(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

inline void RequireFinite(const std::string& field, double value) {
  if (!std::isfinite(value)) Fail(field, "must be finite, got " + Num(value));
}

inline void RequirePositive(const std::string& field, double value) {
  RequireFinite(field, value);
  if (!(value > 0.0)) Fail(field, "must be > 0, got " + Num(value));
}

inline void RequireNonNegative(const std::string& field, double value) {
  RequireFinite(field, value);
  if (!(value >= 0.0)) Fail(field, "must be >= 0, got " + Num(value));
}

/// Runs `check`, prefixing the field its std::invalid_argument names with `prefix`
/// ("tilt_duration: ..." -> "plant.servo.tilt_duration: ...").
template <class Check>
void Prefixed(const std::string& prefix, Check&& check) {
  try {
    check();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(prefix + e.what());
  }
}

template <typename Derived>
void RequireFinite(const std::string& field, const Derived& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) RequireFinite(field + "[" + std::to_string(i) + "]", v(i));
}

template <typename Derived>
void RequirePositive(const std::string& field, const Derived& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) RequirePositive(field + "[" + std::to_string(i) + "]", v(i));
}

template <typename Derived>
void RequireNonNegative(const std::string& field, const Derived& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) RequireNonNegative(field + "[" + std::to_string(i) + "]", v(i));
}

}  // namespace tturt::detail
