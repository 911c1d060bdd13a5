#include "tturt/law.hpp"

#include <algorithm>
#include <cmath>

namespace tturt {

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
    if (params.law == ControlLaw::kPDSMC) {
      const double s = e_dot(i) + g.lambda(i) * e(i);
      tau(i) += g.p(i) * SwitchingFunctionValue(params.switching_function, s, g.a(i));
    }
  }
  return tau;
}

}  // namespace tturt
