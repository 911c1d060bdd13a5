// Parameter checks shared by every Validate(): they throw std::invalid_argument
// naming the field, which the bindings turn into a Python ValueError.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

namespace tturt::detail {

[[noreturn]] inline void Fail(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

inline void RequireFinite(const std::string& field, double value) {
  if (!std::isfinite(value)) Fail(field, "must be finite, got " + std::to_string(value));
}

inline void RequirePositive(const std::string& field, double value) {
  RequireFinite(field, value);
  if (!(value > 0.0)) Fail(field, "must be > 0, got " + std::to_string(value));
}

inline void RequireNonNegative(const std::string& field, double value) {
  RequireFinite(field, value);
  if (!(value >= 0.0)) Fail(field, "must be >= 0, got " + std::to_string(value));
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
