#include "tturt/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "run_lane.hpp"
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

namespace detail {

namespace {

// The checks of Simulate's inputs, before anything is built.
std::int64_t CheckedTicks(const SwitchingController& controller, const Vector6& eta0, const Vector6& eta_d,
                          const SimulationParams& sim) {
  detail::RequireFinite("eta0", eta0);
  detail::RequireFinite("eta_d", eta_d);
  if (std::abs(eta0(kPitch)) >= kMaxPitch) detail::Fail("eta0", "|theta| must be < 85 deg");
  return CheckSimulationTiming(controller.params().control_period, sim);
}

}  // namespace

// The plant's servo and the controller each have their own tilt duration, so a
// controller that misjudges its servo can be studied; tturt.simulate sets both.
RunLane::RunLane(const PlantParams& plant_params, const SwitchingController& controller, const Vector6& eta0,
                 const Vector6& eta_d, const SimulationParams& sim)
    : plant_((CheckedTicks(controller, eta0, eta_d, sim), plant_params)),
      controller_(controller),
      eta_d_(eta_d),
      n_(CheckSimulationTiming(controller.params().control_period, sim)),
      substeps_(WholeTicks("step (control_period / step)", controller.params().control_period, sim.step)),
      every_(sim.record_every),
      rows_(every_ == 0 || n_ == 0 ? 0 : 1 + (n_ - 1) / every_),  // ticks 0, N, 2N, ... < n
      dt_(controller.params().control_period),
      h_(dt_ / static_cast<double>(substeps_)),
      noise_(sim.noise),                          // the sensors' noise, as tturt-sim draws it
      current_process_(plant_params.disturbance),  // a varying current, as tturt-sim draws it
      // Metrics of every tick; the window is known before the run: the ticks with t >=
      // t_last - window + 1e-12, t_last the last tick's time (computed as the record's t).
      metrics_(n_ > 0 ? static_cast<double>(n_ - 1) * dt_ : 0.0, sim.convergence_window, sim.allowable_dimless),
      last_configuration_(static_cast<std::int8_t>(Configuration::kHorizontal)),
      current_ned_(plant_params.disturbance.current_ned) {
  state_.eta = eta0;
  log_.t.resize(rows_);
  log_.eta.resize(rows_, 6);
  log_.nu.resize(rows_, 6);
  log_.alpha.resize(rows_);
  log_.thrust.resize(rows_, 4);
  log_.configuration.resize(rows_);
  log_.tilting.resize(rows_);
  log_.dimless.resize(rows_, 6);
}

void RunLane::Check(const PlantParams& plant_params, const SwitchingController& controller, const Vector6& eta0,
                    const Vector6& eta_d, const SimulationParams& sim) {
  (void)CheckedTicks(controller, eta0, eta_d, sim);
  plant_params.Validate();
  (void)WholeTicks("step (control_period / step)", controller.params().control_period, sim.step);
}

void RunLane::Tick() {
  const double t = static_cast<double>(k_) * dt_;
  Vector6 eta_m = state_.eta, nu_m = state_.nu;
  noise_.Apply(eta_m, nu_m);
  // The servo angle is measured exactly (only eta and nu are noisy).
  const double alpha = plant_.TiltAngle(state_, t);
  const ControllerOutput out = controller_.Step(cstate_, k_, eta_m, nu_m, eta_d_, alpha);
  plant_.CommandTilt(state_, out.alpha_command, t);
  f_cmd_ = SaturateThrust(out.thrust, plant_.params().thrusters.max_thrust);
  last_configuration_ = static_cast<std::int8_t>(out.configuration);

  // The true state's dimensionless error: without noise the controller saw the true
  // state, and its out.dimless is that very value (same functions, same input).
  const bool noisy = noise_.enabled();
  const Vector6 error = noisy ? SwitchingController::Error(state_.eta, eta_d_) : out.error;
  const Vector6 dimless = noisy ? controller_.Dimensionless(error) : out.dimless;
  metrics_.Add(t, dimless, error);

  if (row_ < rows_ && k_ == row_ * every_) {
    log_.t(row_) = t;
    log_.eta.row(row_) = state_.eta.transpose();
    log_.nu.row(row_) = state_.nu.transpose();
    log_.alpha(row_) = plant_.TiltAngle(state_, t);  // after the command: an instant tilt is there at once
    log_.thrust.row(row_) = f_cmd_.transpose();
    log_.configuration(row_) = last_configuration_;
    log_.tilting(row_) = out.tilting;
    log_.dimless.row(row_) = dimless.transpose();
    ++row_;
  }
  if (current_process_.varying()) current_ned_ = current_process_.Next(dt_);
}

void RunLane::Advance() {
  if (current_process_.varying()) plant_.AdvanceInCurrent(state_, f_cmd_, first_step(), substeps_, h_, current_ned_);
  else plant_.Advance(state_, f_cmd_, first_step(), substeps_, h_);
}

void RunLane::EndTick() {
  log_.rk4_steps += substeps_;
  ++k_;
  if (!Plant::Healthy(state_)) log_.diverged_tick = k_;
}

SimulationLog RunLane::Finish() {
  log_.switches = cstate_.switches;
  log_.rollout_steps = cstate_.prediction.rollout_ticks;
  log_.metrics = metrics_.Finish(log_.switches, log_.diverged_tick);
  // The rows of the ticks not simulated.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (; row_ < rows_; ++row_) {
    log_.t(row_) = static_cast<double>(row_ * every_) * dt_;
    log_.eta.row(row_).setConstant(nan);
    log_.nu.row(row_).setConstant(nan);
    log_.alpha(row_) = nan;
    log_.thrust.row(row_).setConstant(nan);
    log_.configuration(row_) = last_configuration_;
    log_.tilting(row_) = false;
    log_.dimless.row(row_).setConstant(nan);
  }
  return std::move(log_);
}

}  // namespace detail

SimulationLog Simulate(const PlantParams& plant_params, const SwitchingController& controller,
                       const Vector6& eta0, const Vector6& eta_d, const SimulationParams& sim,
                       const SimulationProgress& progress) {
  detail::RunLane run(plant_params, controller, eta0, eta_d, sim);
  while (!run.done()) {
    run.Tick();
    run.Advance();
    run.EndTick();
    if (progress && run.tick() % kProgressTicks == 0 && !progress(run.tick(), run.ticks()))
      throw SimulationCancelled();
  }
  return run.Finish();
}

}  // namespace tturt
