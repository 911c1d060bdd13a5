#include "tturt/simulator.hpp"

#include <cmath>
#include <limits>
#include <random>

#include "validate.hpp"

namespace tturt {

void SensorNoise::Validate() const {
  detail::RequireNonNegative("noise.eta_std", eta_std);
  detail::RequireNonNegative("noise.nu_std", nu_std);
}

std::int64_t WholeTicks(const char* field, double duration, double period) {
  detail::RequireFinite(field, duration);
  const double ratio = duration / period;
  const double whole = std::round(ratio);
  if (std::abs(ratio - whole) > 1e-9 * std::max(1.0, whole))
    detail::Fail(field, "must be a whole multiple of " + detail::Num(period) + " s, got " +
                            detail::Num(duration));
  return static_cast<std::int64_t>(whole);
}

SimulationLog Simulate(const PlantParams& plant_params, const SwitchingController& controller,
                       const Vector6& eta0, const Vector6& eta_d, const SimulationParams& sim) {
  detail::RequireFinite("eta0", eta0);
  detail::RequireFinite("eta_d", eta_d);
  if (std::abs(eta0(kPitch)) >= kMaxPitch) detail::Fail("eta0", "|theta| must be < 85 deg");
  const double dt = controller.params().control_period;
  detail::RequirePositive("step", sim.step);
  if (sim.step > dt) detail::Fail("step", "must not exceed control_period");
  const std::int64_t substeps = WholeTicks("step (control_period / step)", dt, sim.step);
  detail::RequirePositive("t_end", sim.t_end);
  const std::int64_t n = WholeTicks("t_end", sim.t_end, dt);
  sim.noise.Validate();
  if (n > 100'000'000) detail::Fail("t_end", "too many ticks (> 1e8)");

  // The plant's servo and the controller each have their own tilt duration, so a
  // controller that misjudges its servo can be studied; tturt.simulate sets both.
  const PlantParams& pp = plant_params;
  const Plant plant(pp);

  SimulationLog log;
  log.t.resize(n);
  log.eta.resize(n, 6);
  log.nu.resize(n, 6);
  log.alpha.resize(n);
  log.thrust.resize(n, 4);
  log.configuration.resize(n);
  log.tilting.resize(n);
  log.dimless.resize(n, 6);

  PlantState state;
  state.eta = eta0;
  ControllerState cstate;
  const bool noisy = !sim.noise.eta_std.isZero(0.0) || !sim.noise.nu_std.isZero(0.0);
  std::mt19937_64 rng(sim.noise.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double h = dt / static_cast<double>(substeps);

  for (std::int64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    Vector6 eta_m = state.eta, nu_m = state.nu;
    if (noisy) {
      for (int i = 0; i < 6; ++i) {
        eta_m(i) += sim.noise.eta_std(i) * normal(rng);
        nu_m(i) += sim.noise.nu_std(i) * normal(rng);
      }
    }
    // The servo angle is measured exactly (only eta and nu are noisy).
    const double alpha = plant.TiltAngle(state, t);
    const ControllerOutput out = controller.Step(cstate, k, eta_m, nu_m, eta_d, alpha);
    plant.CommandTilt(state, out.alpha_command, t);
    const Vector4 f_cmd = SaturateThrust(out.thrust, pp.thrusters.max_thrust);

    log.t(k) = t;
    log.eta.row(k) = state.eta.transpose();
    log.nu.row(k) = state.nu.transpose();
    log.alpha(k) = plant.TiltAngle(state, t);  // after the command: an instant tilt is there at once
    log.thrust.row(k) = f_cmd.transpose();
    log.configuration(k) = static_cast<std::int8_t>(out.configuration);
    log.tilting(k) = out.tilting;
    log.dimless.row(k) = controller.Dimensionless(SwitchingController::Error(state.eta, eta_d)).transpose();

    for (std::int64_t j = 0; j < substeps; ++j) {
      plant.Step(state, f_cmd, static_cast<double>(k * substeps + j) * h, h);
    }
    log.rk4_steps += substeps;
    if (!Plant::Healthy(state)) {
      log.diverged_tick = k + 1;
      break;
    }
  }
  log.switches = cstate.switches;
  if (log.diverged_tick >= 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::int64_t k = log.diverged_tick; k < n; ++k) {
      log.t(k) = static_cast<double>(k) * dt;
      log.eta.row(k).setConstant(nan);
      log.nu.row(k).setConstant(nan);
      log.alpha(k) = nan;
      log.thrust.row(k).setConstant(nan);
      log.configuration(k) = log.configuration(log.diverged_tick - 1);
      log.tilting(k) = false;
      log.dimless.row(k).setConstant(nan);
    }
  }
  return log;
}

}  // namespace tturt
