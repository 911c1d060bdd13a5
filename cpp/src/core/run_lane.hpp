// One closed-loop run's per-tick logic around the plant's advance: Simulate runs one,
// the batched engine (batch.cpp) one per lane, so that a lane is Simulate's run exactly.
// Private to the core.
#pragma once

#include "tturt/simulator.hpp"

namespace tturt::detail {

class RunLane {
 public:
  /// Checks the inputs and allocates the record as Simulate does (std::invalid_argument).
  RunLane(const PlantParams& plant_params, const SwitchingController& controller, const Vector6& eta0,
          const Vector6& eta_d, const SimulationParams& sim);

  /// The constructor's checks without building anything (std::invalid_argument).
  static void Check(const PlantParams& plant_params, const SwitchingController& controller, const Vector6& eta0,
                    const Vector6& eta_d, const SimulationParams& sim);

  /// Every tick simulated, or the run diverged.
  bool done() const { return k_ >= n_ || log_.diverged_tick >= 0; }
  std::int64_t tick() const { return k_; }
  std::int64_t ticks() const { return n_; }

  /// The controller's tick k: measures, steps the controller, commands the servo, adds
  /// the metrics and the record's row, and draws the tick's current.
  void Tick();
  /// The advance prepared by Tick, by the plant itself (the scalar engine).
  void Advance();
  /// After the advance (by Advance or a batched engine): counts it, checks the state.
  void EndTick();
  /// The log of the run (moves it out: call once, when done).
  SimulationLog Finish();

  // What a batched engine's lane reads and writes of the tick's advance.
  const Plant& plant() const { return plant_; }
  PlantState& state() { return state_; }
  /// The thrust command held over the tick, N (saturated as the output stage's).
  const Vector4& thrust_command() const { return f_cmd_; }
  /// The body wrench of every stage (the disturbance's), and the current of this tick.
  const Vector6& wrench() const { return plant_.params().disturbance.body_wrench; }
  const Vector3& current() const { return current_ned_; }
  std::int64_t first_step() const { return k_ * substeps_; }
  std::int64_t substeps() const { return substeps_; }
  double h() const { return h_; }

 private:
  const Plant plant_;
  const SwitchingController& controller_;
  const Vector6 eta_d_;
  const std::int64_t n_, substeps_, every_, rows_;
  const double dt_, h_;
  PlantState state_;
  ControllerState cstate_;
  NoiseSource noise_;
  CurrentProcess current_process_;
  MetricsAccumulator metrics_;
  SimulationLog log_;
  std::int64_t k_ = 0, row_ = 0;  // the tick, and the record's next row (that of tick row * every)
  std::int8_t last_configuration_;
  Vector4 f_cmd_ = Vector4::Zero();
  Vector3 current_ned_;
};

}  // namespace tturt::detail
