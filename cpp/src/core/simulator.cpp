#include "tturt/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "validate.hpp"

namespace tturt {

void SensorNoise::Validate() const {
  detail::RequireNonNegative("noise.eta_std", eta_std);
  detail::RequireNonNegative("noise.nu_std", nu_std);
}

NoiseSource::NoiseSource(const SensorNoise& noise)
    : eta_std_(noise.eta_std),
      nu_std_(noise.nu_std),
      enabled_(!noise.eta_std.isZero(0.0) || !noise.nu_std.isZero(0.0)),
      rng_(noise.seed) {}

void NoiseSource::Apply(Vector6& eta, Vector6& nu) {
  if (!enabled_) return;
  for (int i = 0; i < 6; ++i) {  // one draw per component, always in this order
    const double eta_draw = normal_(rng_);
    if (eta_std_(i) != 0.0) eta(i) += eta_std_(i) * eta_draw;
    const double nu_draw = normal_(rng_);
    if (nu_std_(i) != 0.0) nu(i) += nu_std_(i) * nu_draw;
  }
}

std::int64_t WholeTicks(const char* field, double duration, double period) {
  detail::RequireFinite(field, duration);
  const double ratio = duration / period;
  constexpr double kMaxTicks = 9007199254740992.0;  // 2^53: whole and exact as a double, and an int64
  if (!(std::abs(ratio) <= kMaxTicks))
    detail::Fail(field, "must be at most 2^53 periods of " + detail::Num(period) + " s, got " + detail::Num(duration));
  const double whole = std::round(ratio);
  if (std::abs(ratio - whole) > 1e-9 * std::max(1.0, whole))
    detail::Fail(field, "must be a whole multiple of " + detail::Num(period) + " s, got " +
                            detail::Num(duration));
  return static_cast<std::int64_t>(whole);
}

void SimulationParams::Validate() const {
  noise.Validate();
  detail::RequirePositive("convergence_window", convergence_window);
  detail::RequirePositive("allowable_dimless", allowable_dimless);
  if (record_every < 0)
    detail::Fail("record_every", "must be >= 0 (0: metrics only), got " + std::to_string(record_every));
}

MetricsAccumulator::MetricsAccumulator(double t_last, double convergence_window, double allowable_dimless)
    : window_start_(t_last - convergence_window + 1e-12), allowable_(allowable_dimless) {}

void MetricsAccumulator::Add(double t, const Vector6& dimless, const Vector6& error) {
  if (t >= window_start_) {
    window_error_sum_ += error;
    ++window_errors_;
  }
  Add(t, dimless);
}

void MetricsAccumulator::Add(double t, const Vector6& dimless) {
  const double tick_max = dimless.maxCoeff<Eigen::PropagateNaN>();
  if (t >= window_start_) {
    ++window_ticks_;
    if (!std::isnan(window_max_) && !(tick_max <= window_max_)) window_max_ = tick_max;  // NaN sticks
  }
  last_max_ = tick_max;
  // The mean of up to 1e8 norms to full precision (NumPy's is a pairwise sum): Neumaier.
  const double x = dimless.norm(), sum = norm_sum_ + x;
  if (std::abs(norm_sum_) >= std::abs(x)) norm_compensation_ += (norm_sum_ - sum) + x;
  else norm_compensation_ += (x - sum) + norm_sum_;
  norm_sum_ = sum;
  ++ticks_;
}

SimulationMetrics MetricsAccumulator::Finish(std::int64_t switches, std::int64_t diverged_tick) const {
  SimulationMetrics m;
  m.switches = switches;
  m.diverged_tick = diverged_tick;
  if (diverged_tick >= 0 || ticks_ == 0) return m;
  m.converged = window_ticks_ > 0 && window_max_ < allowable_;
  m.final_max_dimless = last_max_;
  // An infinite or NaN norm: the plain sum is inf or NaN as NumPy's (the compensation, NaN).
  const double sum = std::isfinite(norm_sum_) ? norm_sum_ + norm_compensation_ : norm_sum_;
  m.mean_error_norm = sum / static_cast<double>(ticks_);
  if (window_errors_ > 0 && window_errors_ == window_ticks_)  // every tick of the window came with its error
    m.steady_offset = (window_error_sum_ / static_cast<double>(window_errors_)).cwiseAbs();
  return m;
}

SimulationMetrics RunMetrics(const Eigen::VectorXd& t, const RowMatrix<6>& dimless, std::int64_t switches,
                             std::int64_t diverged_tick, double convergence_window, double allowable_dimless,
                             const RowMatrix<6>& errors) {
  if (t.size() != dimless.rows())
    detail::Fail("dimless", "must have one row per tick: " + std::to_string(dimless.rows()) + " rows for " +
                                std::to_string(t.size()) + " ticks");
  const bool signed_errors = errors.rows() > 0;
  if (signed_errors && errors.rows() != t.size())
    detail::Fail("errors", "must have one row per tick (or none): " + std::to_string(errors.rows()) +
                               " rows for " + std::to_string(t.size()) + " ticks");
  detail::RequirePositive("convergence_window", convergence_window);
  detail::RequirePositive("allowable_dimless", allowable_dimless);
  const Eigen::Index n = t.size();
  MetricsAccumulator metrics(n > 0 ? t(n - 1) : 0.0, convergence_window, allowable_dimless);
  for (Eigen::Index k = 0; k < n; ++k) {
    if (signed_errors) metrics.Add(t(k), dimless.row(k).transpose(), errors.row(k).transpose());
    else metrics.Add(t(k), dimless.row(k).transpose());
  }
  return metrics.Finish(switches, diverged_tick);
}

namespace {

std::string Bytes(std::int64_t bytes) {
  return detail::Num(std::round(static_cast<double>(bytes) / double(1 << 20) * 10.0) / 10.0) + " MiB";
}

}  // namespace

std::int64_t CheckSimulationTiming(double control_period, const SimulationParams& sim, bool record) {
  const double dt = control_period;
  detail::RequirePositive("control_period", dt);
  detail::RequirePositive("step", sim.step);
  if (sim.step > dt) detail::Fail("step", "must not exceed control_period");
  (void)WholeTicks("step (control_period / step)", dt, sim.step);
  detail::RequirePositive("t_end", sim.t_end);
  const std::int64_t n = WholeTicks("t_end", sim.t_end, dt);
  sim.Validate();
  if (n > 100'000'000) detail::Fail("t_end", "too many ticks (> 1e8)");
  const std::int64_t every = sim.record_every;
  const std::int64_t rows = every == 0 || n == 0 ? 0 : 1 + (n - 1) / every;  // ticks 0, N, 2N, ... < n
  if (record && rows * kRecordBytesPerTick > kMaxRecordBytes)
    detail::Fail("record_every",
                 "the record of t_end = " + detail::Num(sim.t_end) + " s at record_every = " +
                     std::to_string(every) + " (" + std::to_string(rows) + " rows of " +
                     std::to_string(kRecordBytesPerTick) + " bytes) would need " +
                     Bytes(rows * kRecordBytesPerTick) + ", more than the " + Bytes(kMaxRecordBytes) +
                     " allowed: raise record_every, or 0 for the metrics alone");
  return n;
}

SimulationLog Simulate(const PlantParams& plant_params, const SwitchingController& controller,
                       const Vector6& eta0, const Vector6& eta_d, const SimulationParams& sim,
                       const SimulationProgress& progress) {
  detail::RequireFinite("eta0", eta0);
  detail::RequireFinite("eta_d", eta_d);
  if (std::abs(eta0(kPitch)) >= kMaxPitch) detail::Fail("eta0", "|theta| must be < 85 deg");
  const double dt = controller.params().control_period;
  const std::int64_t n = CheckSimulationTiming(dt, sim);
  const std::int64_t substeps = WholeTicks("step (control_period / step)", dt, sim.step);
  const std::int64_t every = sim.record_every;
  const std::int64_t rows = every == 0 || n == 0 ? 0 : 1 + (n - 1) / every;  // ticks 0, N, 2N, ... < n

  // The plant's servo and the controller each have their own tilt duration, so a
  // controller that misjudges its servo can be studied; tturt.simulate sets both.
  const PlantParams& pp = plant_params;
  const Plant plant(pp);

  SimulationLog log;
  log.t.resize(rows);
  log.eta.resize(rows, 6);
  log.nu.resize(rows, 6);
  log.alpha.resize(rows);
  log.thrust.resize(rows, 4);
  log.configuration.resize(rows);
  log.tilting.resize(rows);
  log.dimless.resize(rows, 6);

  PlantState state;
  state.eta = eta0;
  ControllerState cstate;
  NoiseSource noise(sim.noise);  // the sensors' noise, as tturt-sim draws it
  CurrentProcess current(pp.disturbance);  // a varying current, as tturt-sim draws it
  const bool noisy = noise.enabled();
  const double h = dt / static_cast<double>(substeps);

  // Metrics of every tick; the window is known before the run: the ticks with t >=
  // t_last - window + 1e-12, t_last the last tick's time (computed as the record's t).
  MetricsAccumulator metrics(n > 0 ? static_cast<double>(n - 1) * dt : 0.0, sim.convergence_window,
                             sim.allowable_dimless);
  std::int8_t last_configuration = static_cast<std::int8_t>(Configuration::kHorizontal);

  std::int64_t row = 0;  // next row of the record, that of tick row * every
  for (std::int64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    Vector6 eta_m = state.eta, nu_m = state.nu;
    noise.Apply(eta_m, nu_m);
    // The servo angle is measured exactly (only eta and nu are noisy).
    const double alpha = plant.TiltAngle(state, t);
    const ControllerOutput out = controller.Step(cstate, k, eta_m, nu_m, eta_d, alpha);
    plant.CommandTilt(state, out.alpha_command, t);
    const Vector4 f_cmd = SaturateThrust(out.thrust, pp.thrusters.max_thrust);
    last_configuration = static_cast<std::int8_t>(out.configuration);

    // The true state's dimensionless error: without noise the controller saw the true
    // state, and its out.dimless is that very value (same functions, same input).
    const Vector6 error = noisy ? SwitchingController::Error(state.eta, eta_d) : out.error;
    const Vector6 dimless = noisy ? controller.Dimensionless(error) : out.dimless;
    metrics.Add(t, dimless, error);

    if (row < rows && k == row * every) {
      log.t(row) = t;
      log.eta.row(row) = state.eta.transpose();
      log.nu.row(row) = state.nu.transpose();
      log.alpha(row) = plant.TiltAngle(state, t);  // after the command: an instant tilt is there at once
      log.thrust.row(row) = f_cmd.transpose();
      log.configuration(row) = last_configuration;
      log.tilting(row) = out.tilting;
      log.dimless.row(row) = dimless.transpose();
      ++row;
    }

    if (current.varying()) plant.AdvanceInCurrent(state, f_cmd, k * substeps, substeps, h, current.Next(dt));
    else plant.Advance(state, f_cmd, k * substeps, substeps, h);
    log.rk4_steps += substeps;
    if (progress && (k + 1) % kProgressTicks == 0 && !progress(k + 1, n)) {
      log.diverged_tick = -1;
      throw SimulationCancelled();
    }
    if (!Plant::Healthy(state)) {
      log.diverged_tick = k + 1;
      break;
    }
  }
  log.switches = cstate.switches;
  log.rollout_steps = cstate.prediction.rollout_ticks;

  log.metrics = metrics.Finish(log.switches, log.diverged_tick);

  // The rows of the ticks not simulated.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (; row < rows; ++row) {
    log.t(row) = static_cast<double>(row * every) * dt;
    log.eta.row(row).setConstant(nan);
    log.nu.row(row).setConstant(nan);
    log.alpha(row) = nan;
    log.thrust.row(row).setConstant(nan);
    log.configuration(row) = last_configuration;
    log.tilting(row) = false;
    log.dimless.row(row).setConstant(nan);
  }
  return log;
}

}  // namespace tturt
