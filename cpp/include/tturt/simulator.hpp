// Closed-loop simulation: the SwitchingController (the very object the vehicle daemon
// runs) against the Plant, zero-order hold of thrust over each control tick.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>

#include "tturt/controller.hpp"
#include "tturt/plant.hpp"

namespace tturt {

/// Gaussian measurement noise added to what the controller sees (not to the plant).
struct SensorNoise {
  Vector6 eta_std = Vector6::Zero();  ///< m, rad
  Vector6 nu_std = Vector6::Zero();   ///< m/s, rad/s
  std::uint64_t seed = 0;

  void Validate() const;
  void Serialize(Archive* a);
};

/// The sensor noise of a SensorNoise: its one implementation, shared by Simulate (the
/// measurement of each control tick) and tturt-sim's SimNode (each state message), so
/// that one seed gives the same noise in `tturt simulate` and in a SIL whose sensor rate
/// is the control rate. A 64-bit Mersenne Twister seeded with `seed` and a standard normal
/// distribution; each measurement takes 12 draws, in the order eta_0, nu_0, eta_1, nu_1,
/// ..., eta_5, nu_5, scaled by the stds (a component whose std is zero is left as it is,
/// its draw still taken), or none at all when every std is zero.
class NoiseSource {
 public:
  explicit NoiseSource(const SensorNoise& noise);
  /// False when every std is zero: measurements are then exact and take no draws.
  bool enabled() const { return enabled_; }
  /// Adds the next measurement's noise to eta (m, rad) and nu (m/s, rad/s), in place.
  void Apply(Vector6& eta, Vector6& nu);

 private:
  Vector6 eta_std_, nu_std_;
  bool enabled_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

struct SimulationParams {
  double t_end = 60.0;  ///< s; must be a whole number of control periods
  double step = 0.001;  ///< RK4 step, s; must divide the control period
  SensorNoise noise;
  /// The metrics' convergence window, s (> 0): the ticks with t >= t_last - window + 1e-12.
  double convergence_window = 10.0;
  /// Converged: every dimensionless error below this over the window (> 0).
  double allowable_dimless = 1.0;
  /// Record every Nth control tick (rows of ticks 0, N, 2N, ...); 0 records nothing
  /// (metrics only). The metrics use every tick whatever N.
  std::int64_t record_every = 1;

  /// Throws std::invalid_argument naming the field (timing is checked by Simulate).
  void Validate() const;
  void Serialize(Archive* a);
};

/// Run metrics, computed on the fly from every control tick's dimensionless error
/// d_k = |e_i| / ref_i of the true state (one definition for every caller).
struct SimulationMetrics {
  /// max_i d_k,i < allowable_dimless for every tick k of the convergence window; false
  /// after a divergence, with no ticks, or with a window holding none.
  bool converged = false;
  double final_max_dimless = std::numeric_limits<double>::infinity();  ///< max_i d_last,i (inf: diverged)
  double mean_error_norm = std::numeric_limits<double>::infinity();    ///< mean_k |d_k|_2 (inf: diverged)
  std::int64_t switches = 0;                                          ///< tilts started
  std::int64_t diverged_tick = -1;                                    ///< first tick not simulated, or -1
  /// |mean_k e_k,i| over the convergence window: the steady offset per DOF, m and rad
  /// (angle errors wrapped); NaN after a divergence, with a window holding no ticks, or
  /// when the signed errors were not given.
  Vector6 steady_offset = Vector6::Constant(std::numeric_limits<double>::quiet_NaN());
};

template <int Cols>
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Cols, Eigen::RowMajor>;

/// One row per recorded control tick k (every record_every-th: k = 0, N, 2N, ...): the
/// state at t_k before that tick's integration and the thrust command held over
/// [t_k, t_k+1) (docs/model.md, Timing). After a divergence (non-finite state or |theta| >=
/// 85 deg) the rows of the ticks not simulated are NaN (t still k * control_period,
/// configuration that of the last tick simulated, tilting false).
struct SimulationLog {
  Eigen::VectorXd t;                       ///< s, k * control_period
  RowMatrix<6> eta;                        ///< m, rad
  RowMatrix<6> nu;                         ///< m/s, rad/s
  Eigen::VectorXd alpha;                   ///< servo angle, rad
  RowMatrix<4> thrust;                     ///< commanded thrust after saturation, N
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> configuration;  ///< 0 horizontal, 1 vertical
  Eigen::Matrix<bool, Eigen::Dynamic, 1> tilting;
  RowMatrix<6> dimless;                    ///< |e_i| / ref_i of the true state
  std::int64_t switches = 0;               ///< tilts started
  std::int64_t diverged_tick = -1;         ///< first tick not simulated, or -1
  std::int64_t rk4_steps = 0;
  std::int64_t rollout_steps = 0;          ///< the predictive policy's rollouts' RK4 steps (its model's)
  SimulationMetrics metrics;               ///< of every tick, recorded or not
};

/// The metrics of a run fed one tick at a time: what Simulate computes on the fly, and
/// RunMetrics from arrays (states heard elsewhere, e.g. over LCM). NaN errors make the
/// metrics NaN (converged false), as NumPy's max and mean would.
class MetricsAccumulator {
 public:
  /// t_last: time of the run's last tick, s (the window is t >= t_last - window + 1e-12).
  MetricsAccumulator(double t_last, double convergence_window, double allowable_dimless);
  /// The tick at time t (s) with the dimensionless error dimless.
  void Add(double t, const Vector6& dimless);
  /// ... and its signed error e = eta_d - eta (m, rad), for the steady offset.
  void Add(double t, const Vector6& dimless, const Vector6& error);
  /// The metrics of the ticks added; a divergence (diverged_tick >= 0) or no ticks give
  /// converged false and infinite errors.
  SimulationMetrics Finish(std::int64_t switches, std::int64_t diverged_tick) const;

 private:
  double window_start_, allowable_;
  std::int64_t ticks_ = 0;
  double window_max_ = -std::numeric_limits<double>::infinity();
  double last_max_ = std::numeric_limits<double>::infinity();
  double norm_sum_ = 0.0, norm_compensation_ = 0.0;  // Neumaier's compensated sum
  Vector6 window_error_sum_ = Vector6::Zero();
  std::int64_t window_ticks_ = 0, window_errors_ = 0;  // ticks of the window, and those with a signed error
};

/// The metrics of recorded ticks t (N, s) with their dimensionless errors (N x 6) and,
/// when `errors` has N rows, their signed errors (m, rad; 0 rows: no steady offset), by
/// the MetricsAccumulator. Throws std::invalid_argument for mismatched sizes or bad
/// window/allowable.
SimulationMetrics RunMetrics(const Eigen::VectorXd& t, const RowMatrix<6>& dimless, std::int64_t switches,
                             std::int64_t diverged_tick, double convergence_window, double allowable_dimless,
                             const RowMatrix<6>& errors = RowMatrix<6>(0, 6));

/// Bytes of the record of one tick (t, eta, nu, alpha, thrust, configuration, tilting,
/// dimless), and the largest record Simulate allocates.
constexpr std::int64_t kRecordBytesPerTick = 8 * (1 + 6 + 6 + 1 + 4 + 6) + 1 + 1;
constexpr std::int64_t kMaxRecordBytes = std::int64_t{2} << 30;  // 2 GiB

/// Number of whole ticks in `duration` (tolerance 1e-9 on the ratio); throws
/// std::invalid_argument naming `field` when it is not a whole number.
std::int64_t WholeTicks(const char* field, double duration, double period);

/// The timing and record checks of Simulate, without running: step > 0 divides the
/// control period, t_end a whole number of periods (at most 1e8 ticks), the record within
/// kMaxRecordBytes. Returns the number of ticks; throws std::invalid_argument naming the field.
/// record: also the record's size (Simulate; a scenario is checked without, since how a
/// run is recorded is chosen when it runs).
std::int64_t CheckSimulationTiming(double control_period, const SimulationParams& sim, bool record = true);

/// Told the ticks done of the total every kProgressTicks ticks; returning false stops the
/// run (Simulate then throws SimulationCancelled). For progress bars and Ctrl-C.
using SimulationProgress = std::function<bool(std::int64_t done, std::int64_t total)>;
constexpr std::int64_t kProgressTicks = 100000;  ///< about 20 ms of work

/// Thrown by Simulate when its progress callback asks to stop.
class SimulationCancelled : public std::runtime_error {
 public:
  SimulationCancelled() : std::runtime_error("simulation cancelled") {}
};

/// Runs the closed loop from rest at eta0 towards the constant set point eta_d.
/// Throws std::invalid_argument for non-finite eta0/eta_d, bad timing or bad params,
/// and, before allocating, for a record larger than kMaxRecordBytes (naming t_end and
/// record_every, and the size it would need).
SimulationLog Simulate(const PlantParams& plant, const SwitchingController& controller,
                       const Vector6& eta0, const Vector6& eta_d, const SimulationParams& sim,
                       const SimulationProgress& progress = {});

}  // namespace tturt
