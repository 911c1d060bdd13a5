#include "tturt/thrusters.hpp"

#include <cmath>

#include "validate.hpp"

namespace tturt {

void ThrusterRating::Validate() const {
  if (std::isnan(max_thrust) || !(max_thrust > 0.0))
    detail::Fail("max_thrust", "must be > 0 (inf for no limit), got " + detail::Num(max_thrust));
  detail::RequireNonNegative("time_constant", time_constant);
  detail::RequireNonNegative("deadband", deadband);
  // A deadband at or above the limit leaves no command that thrusts: a typo, not a rating.
  if (!(deadband < max_thrust))
    detail::Fail("deadband", "must be below max_thrust (" + detail::Num(max_thrust) + " N), got " +
                                 detail::Num(deadband));
}

void ThrusterParams::Validate() const { ThrusterRating::Validate(); }

Vector4 ApplyDeadband(const Vector4& f, double deadband) {
  if (!(deadband > 0.0)) return f;
  return (f.cwiseAbs().array() < deadband).select(Vector4::Zero(), f);
}

Vector4 SaturateThrust(const Vector4& f, double max_thrust) {
  const double peak = f.cwiseAbs().maxCoeff();
  if (!(peak > max_thrust)) return f;
  // f_i * (max / peak) can round to one ulp above max for the largest f_i: clamp it, so
  // that |f_i| <= max_thrust holds exactly (the direction changes by at most an ulp).
  return (f * (max_thrust / peak)).cwiseMax(-max_thrust).cwiseMin(max_thrust);
}

Vector4 ThrustRate(const ThrusterParams& params, const Vector4& command, const Vector4& actual) {
  return (command - actual) / params.time_constant;
}

Vector4 ApplyFailures(const ThrusterParams& params, const Vector4& thrust) {
  Vector4 f = thrust;
  for (int i = 0; i < 4; ++i)
    if (params.failed[static_cast<std::size_t>(i)]) f(i) = 0.0;
  return f;
}

std::string ThrusterIndexProblem(double index, const std::array<bool, 4>& flags, const std::string& shown) {
  if (!(index >= 0.0 && index <= 3.0 && index == std::floor(index)))
    return "thruster indices are whole numbers 0..3, got " + shown;
  if (flags[static_cast<std::size_t>(index)])
    return "thruster " + std::to_string(static_cast<int>(index)) + " is listed twice";
  return "";
}

std::array<bool, 4> ThrusterFlags(const std::string& name, const std::vector<double>& indices) {
  std::array<bool, 4> flags{};
  for (const double index : indices) {
    const std::string problem = ThrusterIndexProblem(index, flags, detail::Num(index));
    if (!problem.empty()) throw std::invalid_argument(name + ": " + problem);
    flags[static_cast<std::size_t>(index)] = true;
  }
  return flags;
}

}  // namespace tturt
