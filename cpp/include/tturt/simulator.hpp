// Closed-loop simulation: the SwitchingController (the very object the vehicle daemon
// runs) against the Plant, zero-order hold of thrust over each control tick.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "tturt/controller.hpp"
#include "tturt/plant.hpp"

namespace tturt {

/// Gaussian measurement noise added to what the controller sees (not to the plant).
struct SensorNoise {
  Vector6 eta_std = Vector6::Zero();  ///< m, rad
  Vector6 nu_std = Vector6::Zero();   ///< m/s, rad/s
  std::uint64_t seed = 0;

  void Validate() const;
};

struct SimulationParams {
  double t_end = 60.0;  ///< s; must be a whole number of control periods
  double step = 0.001;  ///< RK4 step, s; must divide the control period
  SensorNoise noise;
};

template <int Cols>
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Cols, Eigen::RowMajor>;

/// One row per control tick k: the state at t_k before that tick's integration and
/// the thrust command held over [t_k, t_k+1) (MODEL.md, Timing). After a divergence
/// (non-finite state or |theta| >= 85 deg) the remaining rows are NaN.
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
};

/// Number of whole ticks in `duration` (tolerance 1e-9 on the ratio); throws
/// std::invalid_argument naming `field` when it is not a whole number.
std::int64_t WholeTicks(const char* field, double duration, double period);

/// Runs the closed loop from rest at eta0 towards the constant set point eta_d.
/// Throws std::invalid_argument for non-finite eta0/eta_d, bad timing or bad params.
SimulationLog Simulate(const PlantParams& plant, const SwitchingController& controller,
                       const Vector6& eta0, const Vector6& eta_d, const SimulationParams& sim);

}  // namespace tturt
