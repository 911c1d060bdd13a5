// The switching hovering controller, composed of four small parts:
//   a switching policy (policy.hpp) that picks the configuration outside a tilt;
//   a per-configuration law (law.hpp), PD or PD-SMC on that configuration's DOFs;
//   an allocator (allocator.hpp), B(alpha)^+ J^T of the working thrusters;
//   an output stage: the thrust limit keeping direction, and the tilt gate.
// Each control tick: if no tilt is under way, ask the policy; if it leaves the
// configuration, start a tilt (thrust zero until it ends, unless tilt_control);
// otherwise apply the law through the allocator. Time enters only as the tick index.
// The simulator, the vehicle daemon (ControllerNode) and Python share this one object.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "tturt/allocator.hpp"
#include "tturt/law.hpp"
#include "tturt/plant.hpp"
#include "tturt/policy.hpp"
#include "tturt/types.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {

struct ControllerParams {
  ControlLaw law = ControlLaw::kPDSMC;
  SwitchingFunction switching_function = SwitchingFunction::kSigmoid;
  Gains gains = Gains::Table1();
  LawTerms law_terms;            ///< disturbance rejection (default: none, the paper's law)
  PolicyParams policy;           ///< when to switch (default: the paper's rule)
  /// Control during a tilt through B(alpha)^+ at the measured servo angle, on all six
  /// DOFs, weak singular values dropped. Only for thrusters that may thrust while they
  /// rotate; off by default (the paper: thrust off while tilting).
  bool tilt_control = false;
  /// With tilt_control: the allocation while the servo moves (least squares, or one that
  /// pushes no DOF against the law's demand: the half being left is not kicked on the way).
  TiltAllocation tilt_allocation = TiltAllocation::kLeastSquares;
  /// Continuous tilt: no configurations, and no policy but the predictive one (the servo
  /// planner, on tilts of kPlannedFromTilt and longer). The servo is a slow actuator:
  /// whenever it rests, the controller finds the angle of a 15 deg grid whose B(alpha)
  /// best makes the law's six-DOF wrench (least squares per reference, roll and pitch
  /// weighted 5x, each DOF more as its error passes 0.3 references) and, if that is 20 %
  /// better than where it is, moves one grid step towards it. The law acts on all six
  /// DOFs through B(alpha)^+ at the measured angle; without tilt_control the thrust is off
  /// during each (short) move.
  bool continuous_tilt = false;
  ThrusterSet failed_thrusters{};  ///< thrusters the allocator must not use
  double tilt_duration = 0.6;    ///< T_tilt, s (>= 0)
  double control_period = 0.01;  ///< s (> 0)
  double position_reference = 0.1;           ///< m, for the dimensionless error
  double angle_reference = 10.0 * kDegree;   ///< rad
  /// Output stage: N per thruster, larger commands scaled down keeping direction.
  double max_thrust = std::numeric_limits<double>::infinity();
  /// Output stage, the tilt gate: outside a tilt, thrust only while the measured tilt
  /// angle is this close to the configuration's, rad.
  double max_tilt_error = 5.0 * kDegree;

  /// Throws std::invalid_argument naming the field. The gains must satisfy the
  /// paper's eq. 18 condition per DOF with D = 0 (worst case): Kd - Lambda M > 0 and
  /// Lambda Kp > 0, with Lambda > 0, a > 0 and P >= 0.
  void Validate(const VehicleParams& model) const;
  LawParams Law() const { return {law, switching_function, gains, law_terms}; }
  /// Every field but control_period, which the loop running the controller sets (a
  /// scenario's simulation.control_period, the daemon's loop.rate).
  void Serialize(Archive* a);
};

/// The switching part of the controller's state: what a rollout copies.
struct SwitchingState {
  Configuration configuration = Configuration::kHorizontal;  ///< in force, or tilted to
  bool tilting = false;
  std::int64_t tilt_end_tick = 0;    ///< first tick at which control resumes
  std::int64_t switches = 0;         ///< number of tilts started
  std::int64_t arrival_tick = 0;     ///< tick the last tilt ended (0 at the start)
  std::int64_t hold_until_tick = 0;  ///< the policy is not asked before this tick
  double alpha_target = 0.0;         ///< continuous tilt: the angle the servo is sent to, rad
};

/// One branch of a predictive evaluation: the controller's model rolled forward.
struct RolloutBranch {
  PlantState plant;
  SwitchingState control;
  LawState law;
  std::int64_t tick = 0;  ///< rollout ticks done
  double cost = 0.0;      ///< summed 2-norm of the dimensionless error (inf: left the model's domain)
  /// With PredictionState::record_paths: the position (NED, m) at rollout ticks 0, every,
  /// 2 every, ... and at the last one (SwitchingController::PathEvery). Empty otherwise.
  std::vector<Vector3> path;
};

/// The predictive policy's evaluation, resumable across control ticks. Continuous tilt's
/// servo planner evaluates within one tick and uses only next_tick, evaluations and
/// rollout_ticks.
struct PredictionState {
  bool running = false;
  std::int64_t start_tick = 0;  ///< control tick whose state the evaluation rolls forward
  std::int64_t next_tick = 0;   ///< earliest control tick of the next evaluation
  std::int64_t evaluations = 0;
  std::int64_t rollout_ticks = 0;  ///< rollout ticks run so far, every branch (one RK4 step each)
  std::array<RolloutBranch, 2> branch;  ///< [0]: switch now, [1]: stay, then the rate gate
  Vector6 wrench = Vector6::Zero();     ///< the disturbance estimate the rollouts carry (body frame)
  /// Record each branch's path as it is rolled (a viewer's debug channel); off, the
  /// evaluation allocates nothing.
  bool record_paths = false;
};

/// The controller's mutable state (Pinocchio-style Data), owned by the caller.
struct ControllerState : SwitchingState {
  LawState law;
  PredictionState prediction;
};

struct ControllerOutput {
  Vector4 thrust = Vector4::Zero();  ///< f, N, thrusters 1..4, after the output stage
  Configuration configuration = Configuration::kHorizontal;
  bool tilting = false;
  bool tilt_mismatch = false;        ///< the tilt gate held the thrust at zero
  double alpha_command = 0.0;        ///< tilt angle to command to the servo, rad
  Vector6 error = Vector6::Zero();   ///< e = eta_d - eta, angles wrapped to (-pi, pi]
  Vector6 dimless = Vector6::Zero(); ///< |e_i| / ref_i
  Vector6 tau_eta = Vector6::Zero(); ///< earth-frame generalised force of the law
};

class SwitchingController {
 public:
  /// model: the controller's own view of the vehicle (nominal parameters): mass for the
  /// stability check, W and L for B, and the whole model for the predictive rollouts.
  /// Throws std::invalid_argument on bad params.
  SwitchingController(const ControllerParams& params, const VehicleParams& model);

  /// One control tick. tick: index of this tick (time = tick * control_period);
  /// eta, eta_d: earth frame (m, rad); nu: body frame (m/s, rad/s); alpha: the measured
  /// tilt angle (rad). Precondition: finite inputs and ticks given in increasing order.
  ControllerOutput Step(ControllerState& state, std::int64_t tick, const Vector6& eta, const Vector6& nu,
                        const Vector6& eta_d, double alpha) const;

  /// Near pitch +-90 deg, where ZYX Euler angles (and so the law's J(eta)) are singular:
  /// control of pitch alone, towards level. The thrusters tilt to (or finish their tilt
  /// and return to) the vertical configuration, thrust off meanwhile; then a body-frame
  /// pitch moment M = -(kp_theta theta + kd_theta theta_dot), the law's pitch gains, goes
  /// through B(pi/2)^+ (no J: roll and yaw are ill-defined there) and the output stage.
  /// A predictive evaluation under way is dropped. Step takes over from the same state.
  ControllerOutput StepPitchRecovery(ControllerState& state, std::int64_t tick, const Vector6& eta, const Vector6& nu,
                                     double alpha) const;
  /// The servo angle `state` commands, rad: its configuration's, or continuous tilt's target.
  double CommandedAngle(const SwitchingState& state) const {
    return params_.continuous_tilt ? state.alpha_target : ConfigurationAngle(state.configuration);
  }
  /// Ticks a tilt keeps the thrust off: ceil(T_tilt / control_period), tolerance 1e-9.
  std::int64_t tilt_ticks() const { return tilt_ticks_; }
  const ControllerParams& params() const { return params_; }
  const VehicleParams& model() const { return model_; }

  /// e = eta_d - eta with angle errors wrapped to (-pi, pi].
  static Vector6 Error(const Vector6& eta, const Vector6& eta_d);
  /// d_i = |e_i| / ref_i.
  Vector6 Dimensionless(const Vector6& error) const;
  /// The paper's switching logic: horizontal if max(d_x, d_y, d_psi) >= max(d_z, d_phi, d_theta).
  static Configuration WantedConfiguration(const Vector6& dimless) { return PaperRule(dimless); }
  /// tau_eta of the law on the DOFs of `configuration`, zero on the others.
  Vector6 ControlForce(Configuration configuration, const Vector6& e, const Vector6& e_dot) const;
  /// f = B_w(alpha_cfg)^+ J(eta)^T tau_eta (before the output stage).
  Vector4 Allocate(Configuration configuration, const Vector6& eta, const Vector6& tau_eta) const;
  const Allocator& allocator() const { return allocator_; }

  /// The predictive policy's two rollouts ("switch now", "stay, then the rate gate") as
  /// the evaluation that starts at `tick` from `before` (the state before that tick's
  /// Step) rolls them: every rollout tick's pose, and each branch's cost (what the policy
  /// compares). For a viewer: the run itself never records them. Throws
  /// std::invalid_argument unless the policy is predictive.
  struct RolloutPaths {
    Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> switch_now, stay;
    double switch_now_cost = 0.0, stay_cost = 0.0;
  };
  RolloutPaths Rollouts(const ControllerState& before, std::int64_t tick, const Vector6& eta, const Vector6& nu,
                        const Vector6& eta_d) const;
  /// Continuous tilt's grid of servo targets: 0, 90 / kTiltGridSteps, ..., 90 deg.
  static constexpr long kTiltGridSteps = 6;
  /// Continuous tilt's servo planner runs on tilts this long or longer (s): on faster
  /// servos the greedy rule did better in real water (docs/real-water.md).
  static constexpr double kPlannedFromTilt = 2.5;
  /// Whether `params` plan the servo: continuous tilt, the predictive policy, a tilt of
  /// kPlannedFromTilt or longer.
  static bool PlansServo(const ControllerParams& params) {
    return params.continuous_tilt && params.policy.kind == SwitchingPolicy::kPredictive && SlowServo(params);
  }
  /// A servo of kPlannedFromTilt or slower: where the planner runs, and where continuous
  /// tilt's integral stays frozen while the servo moves.
  static bool SlowServo(const ControllerParams& params) { return params.tilt_duration >= kPlannedFromTilt; }
  /// At most this many rollout ticks in one planning tick (7 candidates x ceil((T_tilt +
  /// horizon) / rollout_step)); more is refused (ValueError naming policy_options.horizon).
  static constexpr std::int64_t kMaxPlanTicks = 100000;
  /// At most this many points per recorded path (PredictionState::record_paths).
  static constexpr std::int64_t kMaxPathPoints = 100;
  /// Rollout ticks between two recorded path points: ceil(horizon ticks / kMaxPathPoints)
  /// (0 unless the policy is predictive).
  std::int64_t PathEvery() const;

 private:
  struct Rollout;       // the predictive policy's model of the closed loop
  struct ServoPlanner;  // continuous tilt's, with the predictive policy

  ControllerOutput StepSwitching(SwitchingState& state, LawState& law, PredictionState* prediction,
                                 std::int64_t tick, const Vector6& eta, const Vector6& nu, const Vector6& eta_d,
                                 double alpha) const;
  /// What every tick starts with: the errors into `out` and the observer's update; returns
  /// e_dot, and J(eta) into `jacobian` when given (for the allocation: the same sin and cos).
  Vector6 BeginTick(ControllerOutput& out, LawState& law, const Vector6& eta, const Vector6& nu,
                    const Vector6& eta_d, Matrix6* jacobian = nullptr) const;
  /// tau_eta of the law and its terms on `active` (the integral takes this tick's error on
  /// the DOFs of `integrating`).
  Vector6 LawForce(LawState& law, const DofMask& active, const DofMask& integrating, const Vector6& e,
                   const Vector6& e_dot, const Vector6& eta) const;
  /// Continuous tilt's f for body wrench `wrench` (J^T tau_eta): params_.tilt_allocation
  /// while the servo moves, B(alpha)^+ at rest.
  Vector4 ContinuousAllocation(bool moving, double alpha, const Vector6& eta, const Vector6& tau_eta,
                               const Vector6& wrench) const;
  /// f while the servo moves through alpha, by params_.tilt_allocation.
  Vector4 AllocateMoving(double alpha, const Vector6& eta, const Vector6& tau_eta) const;
  /// Continuous tilt's tick (ControllerParams::continuous_tilt); `prediction`: the servo
  /// planner's state (none inside its own rollouts).
  ControllerOutput StepContinuous(SwitchingState& state, LawState& law, PredictionState* prediction,
                                  std::int64_t tick, const Vector6& eta, const Vector6& nu, const Vector6& eta_d,
                                  double alpha) const;
  /// Continuous tilt's greedy rule: the grid index one step from `here` towards the angle
  /// whose B(alpha) best makes body wrench w, or `here`; `dimless`: the tick's errors in
  /// references, which weigh the DOFs (TiltResidual).
  long GreedyServoStep(long here, const Vector6& w, const Vector6& dimless) const;
  /// The servo planner: the grid index one step from `here` towards the best rolled-out
  /// candidate, or none where the greedy rule is to decide.
  std::optional<long> PlannedServoStep(PredictionState& p, long here, double alpha, const LawState& law, const Vector6& eta,
                                       const Vector6& nu, const Vector6& eta_d) const;
  /// The weighted least-squares residual of making body wrench w at grid angle grid_index,
  /// each DOF weighted per reference of error, roll and pitch 5x, times `urgency`.
  double TiltResidual(long grid_index, const Vector6& w, const Vector6& urgency) const;
  /// TiltResidual's extra weight per DOF, from its error in references: 1 up to 0.3, then
  /// growing 2 per reference.
  static Vector6 ResidualUrgency(const Vector6& dimless);
  /// Both branches of an evaluation set up from the measured state (Predict's start).
  void StartEvaluation(PredictionState& p, const SwitchingState& state, const LawState& law, std::int64_t tick,
                       const Vector6& eta, const Vector6& nu) const;
  /// The predictive policy at a tick outside a tilt: true to switch now.
  bool Predict(PredictionState& p, const SwitchingState& state, const LawState& law, bool due, std::int64_t tick,
               const Vector6& eta, const Vector6& nu, const Vector6& eta_d) const;

  ControllerParams params_;
  VehicleParams model_;
  LawParams law_;  // params_.Law(), formed once: not copied every tick
  Vector6 reference_;
  Vector6 kp_per_reference_;  // Kp ref: what one reference of error asks of the law (TiltResidual)
  std::int64_t tilt_ticks_;
  std::int64_t period_ticks_ = 1;  // predictive: control ticks between evaluations
  Allocator allocator_;
  // Predictive only (the planner with continuous tilt, the rollouts without); shared: the
  // controller copies cheaply.
  std::shared_ptr<const Rollout> rollout_;
  std::shared_ptr<const ServoPlanner> planner_;
  // Continuous tilt's grid angles 0, 15, ..., 90 deg: B(alpha) and the allocator's
  // B(alpha)^+ (an SVD each), formed once: the greedy rule weighs every angle at every
  // tick the servo rests, and the planner rolls that rule out. B keeps a failed thruster's
  // column: B^+ has a zero row for it, so B B^+ is what the working thrusters make.
  std::array<Matrix64, kTiltGridSteps + 1> grid_b_;
  std::array<Matrix46, kTiltGridSteps + 1> grid_pinv_;
};

/// Wraps an angle to (-pi, pi].
double WrapAngle(double angle);

/// Rollout ticks of one predictive evaluation, both branches: 2 x max(1, ceil((T_tilt +
/// horizon) / rollout_step)) (tolerance 1e-9); a huge count saturates instead of overflowing.
std::int64_t RolloutTicksPerEvaluation(const ControllerParams& params);

}  // namespace tturt
