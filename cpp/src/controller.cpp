#include "tturt/controller.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "validate.hpp"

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

void ControllerParams::Validate(const VehicleParams& model) const {
  model.Validate();
  const char* const dof[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (int i = 0; i < 6; ++i) {
    const std::string suffix = std::string("[") + dof[i] + "]";
    detail::RequirePositive("gains.lambda" + suffix, gains.lambda(i));
    detail::RequirePositive("gains.kp" + suffix, gains.kp(i));
    detail::RequireFinite("gains.kd" + suffix, gains.kd(i));
    detail::RequireNonNegative("gains.p" + suffix, gains.p(i));
    detail::RequirePositive("gains.a" + suffix, gains.a(i));
    // Eq. 18, upper-left block of Q with D = 0: Kd - Lambda M must be positive.
    const double margin = gains.kd(i) - gains.lambda(i) * model.mass(i);
    if (!(margin > 0.0))
      detail::Fail("gains.kd" + suffix,
                   "breaks the stability condition Kd - Lambda*M > 0 (paper eq. 18): Kd = " +
                       std::to_string(gains.kd(i)) + ", Lambda*M = " +
                       std::to_string(gains.lambda(i) * model.mass(i)));
  }
  detail::RequireNonNegative("tilt_duration", tilt_duration);
  if (tilt_duration > kMaxTiltDuration)
    detail::Fail("tilt_duration", "must be <= " + std::to_string(kMaxTiltDuration) + " s, got " +
                                      std::to_string(tilt_duration));
  detail::RequirePositive("control_period", control_period);
  if (tilt_duration / control_period > 1e9)
    detail::Fail("control_period", "too short for the tilt duration (more than 1e9 ticks per tilt)");
  detail::RequirePositive("position_reference", position_reference);
  detail::RequirePositive("angle_reference", angle_reference);
}

double WrapAngle(double angle) {
  double w = std::remainder(angle, 2.0 * kPi);  // [-pi, pi]
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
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

SwitchingController::SwitchingController(const ControllerParams& params, const VehicleParams& model)
    : params_(params) {
  params_.Validate(model);
  reference_ << params_.position_reference, params_.position_reference, params_.position_reference,
      params_.angle_reference, params_.angle_reference, params_.angle_reference;
  tilt_ticks_ = static_cast<std::int64_t>(std::ceil(params_.tilt_duration / params_.control_period - 1e-9));
  tilt_ticks_ = std::max<std::int64_t>(tilt_ticks_, 0);
  for (Configuration c : {Configuration::kHorizontal, Configuration::kVertical}) {
    const Matrix64 b = ThrustMatrix(ConfigurationAngle(c), model.width, model.length);
    // B has rank 3 in either configuration: an SVD pseudoinverse, done once.
    Eigen::JacobiSVD<Matrix64> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double tol = 1e-10 * svd.singularValues()(0);
    Eigen::Matrix<double, 4, 1> inv = Eigen::Matrix<double, 4, 1>::Zero();
    for (int i = 0; i < 4; ++i)
      if (svd.singularValues()(i) > tol) inv(i) = 1.0 / svd.singularValues()(i);
    pinv_[static_cast<int>(c)] =
        svd.matrixV() * inv.asDiagonal() * svd.matrixU().leftCols<4>().transpose();
  }
}

Vector6 SwitchingController::Error(const Vector6& eta, const Vector6& eta_d) {
  Vector6 e = eta_d - eta;
  for (int i = 3; i < 6; ++i) e(i) = WrapAngle(e(i));
  return e;
}

Vector6 SwitchingController::Dimensionless(const Vector6& error) const {
  return error.cwiseAbs().cwiseQuotient(reference_);
}

Configuration SwitchingController::WantedConfiguration(const Vector6& d) {
  const double horizontal = std::max({d(kX), d(kY), d(kYaw)});
  const double vertical = std::max({d(kZ), d(kRoll), d(kPitch)});
  return horizontal >= vertical ? Configuration::kHorizontal : Configuration::kVertical;
}

Vector6 SwitchingController::ControlForce(Configuration configuration, const Vector6& e,
                                          const Vector6& e_dot) const {
  static constexpr int kActive[2][3] = {{kX, kY, kYaw}, {kZ, kRoll, kPitch}};
  const Gains& g = params_.gains;
  Vector6 tau = Vector6::Zero();
  for (int i : kActive[static_cast<int>(configuration)]) {
    tau(i) = g.kp(i) * e(i) + g.kd(i) * e_dot(i);
    if (params_.law == ControlLaw::kPDSMC) {
      const double s = e_dot(i) + g.lambda(i) * e(i);
      tau(i) += g.p(i) * SwitchingFunctionValue(params_.switching_function, s, g.a(i));
    }
  }
  return tau;
}

Vector4 SwitchingController::Allocate(Configuration configuration, const Vector6& eta,
                                      const Vector6& tau_eta) const {
  return pinv_[static_cast<int>(configuration)] * (Jacobian(eta).transpose() * tau_eta);
}

ControllerOutput SwitchingController::Step(ControllerState& state, std::int64_t tick,
                                           const Vector6& eta, const Vector6& nu,
                                           const Vector6& eta_d) const {
  ControllerOutput out;
  out.error = Error(eta, eta_d);
  out.dimless = Dimensionless(out.error);
  if (state.tilting && tick >= state.tilt_end_tick) state.tilting = false;
  if (!state.tilting) {
    const Configuration wanted = WantedConfiguration(out.dimless);
    if (wanted != state.configuration) {
      state.configuration = wanted;
      ++state.switches;
      state.tilting = tilt_ticks_ > 0;  // an instant tilt controls in this very tick
      state.tilt_end_tick = tick + tilt_ticks_;
    }
  }
  out.configuration = state.configuration;
  out.tilting = state.tilting;
  out.alpha_command = ConfigurationAngle(state.configuration);
  if (!state.tilting) {
    const Vector6 e_dot = -EtaDot(eta, nu);
    out.tau_eta = ControlForce(state.configuration, out.error, e_dot);
    out.thrust = Allocate(state.configuration, eta, out.tau_eta);
  }
  return out;
}

}  // namespace tturt
