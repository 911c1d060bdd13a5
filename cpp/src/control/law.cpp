#include "tturt/law.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "tturt/vehicle.hpp"
#include "validate.hpp"

namespace tturt {

namespace {

// The keys of LawTerms, as the registry lists what a law carries.
constexpr const char* kIntegral = "integral_rate";
constexpr const char* kRestoring = "restoring";
constexpr const char* kObserver = "observer_bandwidth";

// J(eta)^-T w: a body-frame wrench w as the earth-frame generalised force whose J^T is w.
// J^-T = blockdiag(R, T^-T) with T^-1 = [[1, 0, -s_th], [0, c_phi, s_phi c_th], [0, -s_phi, c_phi c_th]].
Vector6 EarthForceOf(const Vector6& eta, const Vector6& w) {
  const double cphi = std::cos(eta(kRoll)), sphi = std::sin(eta(kRoll));
  const double cth = std::cos(eta(kPitch)), sth = std::sin(eta(kPitch));
  Vector6 out;
  out.head<3>() = Rotation(eta) * w.head<3>();
  const double mx = w(3), my = w(4), mz = w(5);
  out(3) = mx;
  out(4) = cphi * my - sphi * mz;
  out(5) = -sth * mx + sphi * cth * my + cphi * cth * mz;
  return out;
}

}  // namespace

void LawTerms::Validate() const {
  detail::RequireNonNegative("law_terms.integral_rate", integral_rate);
  detail::RequireNonNegative("law_terms.integral_force_limit", integral_force_limit);
  detail::RequireNonNegative("law_terms.integral_moment_limit", integral_moment_limit);
  detail::RequireNonNegative("law_terms.observer_bandwidth", observer_bandwidth);
  // Faster than a few control ticks the discrete observer is no longer first order.
  if (observer_bandwidth > 20.0)
    detail::Fail("law_terms.observer_bandwidth", "must be <= 20 rad/s, got " + detail::Num(observer_bandwidth));
}

const std::vector<LawInfo>& Laws() {
  static const std::vector<LawInfo> kLaws = {
      {"pd", ControlLaw::kPD, "PD", "proportional-derivative on the configuration's DOFs (paper eq. 11)", false,
       {kIntegral, kRestoring, kObserver}},
      {"pdsmc", ControlLaw::kPDSMC, "PD-SMC",
       "PD plus the sliding term P phi(e_dot + Lambda e) (paper eqs. 12-15, sigmoid by default)", true,
       {kIntegral, kRestoring, kObserver}},
  };
  return kLaws;
}

void RequireCarries(const LawInfo& law, const LawTerms& terms) {
  const std::pair<const char*, bool> used[] = {
      {kIntegral, terms.integral()}, {kRestoring, terms.restoring}, {kObserver, terms.observer()}};
  for (const auto& [key, on] : used) {
    const std::string name = key;  // a structured binding is not captured by a C++17 lambda
    const bool carries =
        std::any_of(law.terms.begin(), law.terms.end(), [&](const char* t) { return name == t; });
    if (on && !carries)
      detail::Fail("law_terms." + name, std::string("law '") + law.name + "' cannot carry this term");
  }
}

const LawInfo& LawInfoOf(ControlLaw kind) {
  for (const LawInfo& info : Laws())
    if (info.kind == kind) return info;
  detail::Fail("law", "unknown law");
}

ControlLaw LawByName(const std::string& name) {
  std::string names;
  for (const LawInfo& info : Laws()) {
    if (name == info.name) return info.kind;
    names += (names.empty() ? "" : ", ") + std::string(info.name);
  }
  detail::Fail("law", "unknown law '" + name + "'; choose one of " + names);
}

Gains Gains::Table1() {
  // Table 1 is given as x, y, yaw | z, roll, pitch; stored here in eta order.
  Gains g;
  g.kp << 44.46, 150.35, 40.39, 5.16, 43.43, 11.40;
  g.kd << 439.86, 996.01, 103.06, 3.14, 41.11, 60.85;
  g.p << 41.63, 40.94, 58.45, 2.78, 3.62, 7.91;
  g.lambda << 0.95, 0.95, 0.44, 0.47, 0.30, 0.94;
  g.a << 15.49, 13.28, 1.87, 5.49, 3.04, 1.95;
  return g;
}

DofMask ConfigurationDofs(Configuration configuration) {
  DofMask m = DofMask::Zero();
  if (configuration == Configuration::kHorizontal) m(kX) = m(kY) = m(kYaw) = 1.0;
  else m(kZ) = m(kRoll) = m(kPitch) = 1.0;
  return m;
}

double SwitchingFunctionValue(SwitchingFunction kind, double s, double a) {
  switch (kind) {
    case SwitchingFunction::kSigmoid:
      return 2.0 / (1.0 + std::exp(-a * s)) - 1.0;
    case SwitchingFunction::kSign:
      return static_cast<double>((s > 0.0) - (s < 0.0));
    case SwitchingFunction::kSaturation:
      return std::clamp(a * s, -1.0, 1.0);
  }
  return 0.0;
}

Vector6 ControlForce(const LawParams& params, const DofMask& active, const Vector6& e, const Vector6& e_dot) {
  const Gains& g = params.gains;
  Vector6 tau = Vector6::Zero();
  for (int i = 0; i < 6; ++i) {
    if (active(i) == 0.0) continue;
    tau(i) = g.kp(i) * e(i) + g.kd(i) * e_dot(i);
    if (params.law == ControlLaw::kPDSMC) {  // the registry's one sliding law (not looked up per DOF)
      const double s = e_dot(i) + g.lambda(i) * e(i);
      tau(i) += g.p(i) * SwitchingFunctionValue(params.switching_function, s, g.a(i));
    }
  }
  return tau;
}

void UpdateObserver(const LawParams& params, const VehicleParams& model, LawState& st, const Vector6& eta,
                    const Vector6& nu, double dt) {
  if (!params.terms.observer()) return;
  // Generalised momentum p = M nu: M nu_dot = tau - C nu - D nu - g_hat + d. With
  // z = integral of (M a_model + d_hat) and d_hat = K (M nu - z), d_hat_dot = K (d - d_hat):
  // a first-order estimate of everything the model lacks (current drag, Munk moments,
  // trim, model error), without differentiating the noisy velocity.
  const Vector6 p = model.mass.cwiseProduct(nu);
  if (!st.started) {
    st.momentum = p - st.disturbance / params.terms.observer_bandwidth;  // d_hat as it was (0 at first)
    st.started = true;
    return;
  }
  const Vector6 tau = ThrustMatrix(st.alpha, model.width, model.length) * st.thrust;
  const Vector6 modelled = model.mass.cwiseProduct(Acceleration(model, Disturbance{}, eta, nu, tau));
  st.momentum += dt * (modelled + st.disturbance);
  st.disturbance = params.terms.observer_bandwidth * (p - st.momentum);
}

Vector6 TermsForce(const LawParams& params, const VehicleParams& model, LawState& st, const DofMask& active,
                   const DofMask& integrating, const Vector6& e, const Vector6& eta, double dt) {
  const LawTerms& t = params.terms;
  Vector6 tau = Vector6::Zero();
  if (!t.any()) return tau;
  if (t.integral()) {
    for (int i = 0; i < 6; ++i) {
      if (active(i) == 0.0) continue;  // the other half's integral stays as it was
      const double limit = i < 3 ? t.integral_force_limit : t.integral_moment_limit;
      if (integrating(i) != 0.0) st.integral(i) = std::clamp(st.integral(i) + dt * t.integral_rate * params.gains.kp(i) * e(i),
                                                 -limit, limit);
      tau(i) += st.integral(i);
    }
  }
  if (t.restoring || t.observer()) {
    Vector6 wrench = Restoring(model, eta);
    if (t.observer()) wrench -= st.disturbance;
    tau += EarthForceOf(eta, wrench).cwiseProduct(active);
  }
  return tau;
}

}  // namespace tturt
