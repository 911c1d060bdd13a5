// The simulated vehicle: dynamics + tilt servo + thrusters, advanced by fixed-step RK4.
// Used by the closed-loop simulator and by the tturt-sim daemon alike.
#pragma once

#include <cstdint>
#include <limits>
#include <random>

#include "tturt/thrusters.hpp"
#include "tturt/tilt_servo.hpp"
#include "tturt/types.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {

struct PlantParams {
  VehicleParams vehicle;
  ThrusterParams thrusters;
  TiltServoParams servo;
  Disturbance disturbance;
  /// The paper's simplification (not the default): "x- and y-directional motions are
  /// restricted in the vertical mode". While the servo is commanded vertical, u = v = 0
  /// and x, y are held.
  bool restrict_xy_in_vertical = false;

  void Validate() const;
  /// Thrusters, servo, disturbance and restrict_xy_in_vertical; not the vehicle, which
  /// each file describes once at its top level (Scenario, the daemon configs).
  void Serialize(Archive* a);
};

/// The current a plant meets at each control tick: the disturbance's current_ned, varied
/// by its CurrentVariation (seeded): what the simulator and tturt-sim both draw.
class CurrentProcess {
 public:
  explicit CurrentProcess(const Disturbance& disturbance);
  /// False without a variation: then the current is current_ned and no draws are made.
  bool varying() const { return varying_; }
  /// The current over the next dt seconds, m/s (NED): the mean at the first call, then
  /// each process advanced exactly over dt.
  const Vector3& Next(double dt);

 private:
  CurrentVariation variation_;
  double vertical_, mean_speed_, mean_heading_, speed_, heading_;
  bool varying_, started_ = false;
  Vector3 current_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// Everything that evolves in the plant.
struct PlantState {
  Vector6 eta = Vector6::Zero();  ///< m, rad (earth frame)
  Vector6 nu = Vector6::Zero();   ///< m/s, rad/s (body frame)
  Vector4 thrust = Vector4::Zero();  ///< actual thrust before failures, N (lag state)
  TiltServoState servo;           ///< starts at rest in the horizontal configuration
};

class Plant {
 public:
  /// Throws std::invalid_argument on bad params.
  explicit Plant(const PlantParams& params);

  /// Commands the tilt servo (rad) at time t (s); a no-op if already going there.
  void CommandTilt(PlantState& state, double alpha, double t) const;

  /// One RK4 step of length h (s) from time t (s), thrust command f_cmd (N) held.
  /// f_cmd is limited by SaturateThrust before it reaches the thrusters.
  void Step(PlantState& state, const Vector4& f_cmd, double t, double h) const;
  /// The same step with `body_wrench` (N, N m, body frame) in place of the
  /// disturbance's: the predictive rollouts' plant pushed by an estimate.
  void Step(PlantState& state, const Vector4& f_cmd, double t, double h, const Vector6& body_wrench) const;

  /// n distinct states of this plant (1 to kMaxTogether), one Step each with its own
  /// command f_cmd[i] and time t[i] and the one body_wrench, computed together on a SIMD
  /// pack: each state exactly, bit for bit, `Step(*states[i], f_cmd[i], t[i], h, body_wrench)`.
  /// What the predictive rollouts' branches and the servo planner's candidates run.
  static constexpr int kMaxTogether = 8;
  void StepTogether(PlantState* const* states, const Vector4* f_cmd, const double* t, int n, double h,
                    const Vector6& body_wrench) const;

  /// `steps` RK4 steps of length h (s) with f_cmd (N) held over them all, step j from
  /// t = (first_step + j) h: exactly `Step(state, f_cmd, (first_step + j) * h, h)` for
  /// j = 0 .. steps-1 (the same arithmetic, bit for bit), with the per-command work
  /// (saturation, failures, B f) done once. What the simulator runs per control tick.
  void Advance(PlantState& state, const Vector4& f_cmd, std::int64_t first_step, std::int64_t steps,
               double h) const;

  /// Advance and Step in the current `current_ned` (m/s) instead of the disturbance's: a
  /// CurrentProcess's draw. Bit for bit Advance / Step of a plant with that current.
  void AdvanceInCurrent(PlantState& state, const Vector4& f_cmd, std::int64_t first_step, std::int64_t steps,
                        double h, const Vector3& current_ned) const;
  void StepInCurrent(PlantState& state, const Vector4& f_cmd, double t, double h, const Vector3& current_ned) const;
  /// Tilt angle at time t, rad.
  double TiltAngle(const PlantState& state, double t) const { return servo_.Angle(state.servo, t); }

  /// True while the state is finite and away from the Euler singularity
  /// (|theta| < 85 deg): past that the model is no longer meaningful.
  static bool Healthy(const PlantState& state);

  const PlantParams& params() const { return params_; }

  // --- The pieces of an advance, for the batched engine (batch.cpp) ------------------
  // Advance is Prepare once, then per step the stage wrenches (no lag) or matrices
  // (lag), then the RK4 arithmetic: a lane of the batched engine runs these same pieces.

  /// The per-command part of an advance.
  struct Command {
    Vector4 f_cmd = Vector4::Zero();  ///< saturated and deadbanded, N: the lag's input, an unlagged plant's thrust state
    Vector4 f = Vector4::Zero();      ///< f_cmd with the failures: an unlagged plant's thrust, N (unlagged only)
    bool restricted = false;          ///< the paper's simplification applies: x, y held, u = v = 0 around each step
    bool wrench_only = false;         ///< unlagged with no thrust: every stage's wrench is the body wrench
  };
  Command Prepare(const PlantState& state, const Vector4& f_cmd, bool zero_thrust_is_wrench) const;
  Command Prepare(const PlantState& state, const Vector4& f_cmd) const {
    return Prepare(state, f_cmd, zero_thrust_is_wrench_);
  }
  /// An unlagged step's wrench B(alpha) f + wrench at its stage times t, t + h/2 and
  /// t + h into tau[0..2], for the command c (prepared): the body wrench alone without
  /// thrust, B at the servo's three angles while it moves, B(alpha_end) three times at
  /// rest. True while it moves: at rest it stays at rest until the next command, and the
  /// wrenches stay the same.
  bool StageWrenches(const PlantState& state, const Command& c, const Vector6& wrench, double t, double h,
                     Vector6* tau) const;
  /// The servo's angle at the stage times t, t + h/2, t + h of the step at t (its
  /// commanded angle three times at rest), from which a lagged step forms B(alpha); true
  /// while it moves. The batched engine's lanes form B on their packs from these.
  bool StageAngles(const PlantState& state, double t, double h, double* alpha) const;
  bool lagged() const { return lag_; }
  bool has_cg_offset() const { return cg_; }
  bool has_current() const { return current_; }

 private:
  /// Step j of `steps` from time time(j): the common part of Step and Advance.
  template <class Time>
  void Run(PlantState& state, const Vector4& f_cmd, std::int64_t steps, double h, const Time& time,
           const Vector6& wrench, bool zero_thrust_is_wrench, const Vector3& current) const;
  /// StepTogether of unlagged, unrestricted states on packs of W lanes.
  template <int W, bool kCg, bool kCurrent>
  void StepPacks(PlantState* const* states, const Command* command, const double* t, int n, double h,
                 const Vector6& wrench) const;
  /// `steps` steps with the thrust lag: the thrust is a state integrated with eta and nu,
  /// the model's terms (kCg, kCurrent) fixed at compile time as in the unlagged steps.
  template <bool kCg, bool kCurrent, class Time>
  void RunLagged(PlantState& state, const Command& command, std::int64_t steps, double h, const Time& time,
                 const Vector6& wrench, const Vector3& current) const;
  /// B(alpha) of a move at a lagged step's stage times, kept across the steps of an advance.
  struct StageMatrices {
    Matrix64 moving[3];
    double end_time = std::numeric_limits<double>::quiet_NaN();  ///< the time moving[2] is B at
  };
  /// While the servo moves at t: B at the step's stage times into stage.moving, and true.
  bool MoveThrustMatrices(const PlantState& state, double t, double h, StageMatrices& stage) const;
  /// B(alpha) of a servo at rest at alpha: the cached one of a configuration, else
  /// computed into scratch.
  const Matrix64& RestingThrustMatrix(double alpha, Matrix64& scratch) const;

  PlantParams params_;
  TiltServo servo_;
  bool lag_;
  bool cg_, current_;  ///< a CG offset (g(eta) != 0), an ocean current
  /// No body wrench entry is -0.0: then B f + wrench = wrench exactly for f = 0,
  /// whatever B (a sum of signed zeros plus w is w for w != 0, and +0 for w = +0).
  bool zero_thrust_is_wrench_;
  Matrix64 b_horizontal_, b_vertical_;  ///< B(0), B(pi/2), computed once
};

}  // namespace tturt
