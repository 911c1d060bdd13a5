// A scenario: everything one closed-loop run needs (vehicle, plant, controller, start,
// set point, simulation). The file `tturt simulate --scenario`, `sweep`, `map`, `sil`
// and `tturt-sim --config` read, and what tturt.RunSpec saves.
#pragma once

#include <string>

#include "tturt/controller.hpp"
#include "tturt/plant.hpp"
#include "tturt/serialize.hpp"
#include "tturt/simulator.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {

/// A pose typed on a command line, [x, y, z m, roll, pitch, yaw DEGREES]: every value
/// finite, positions within kMaxTypedPosition, angles within kMaxTypedAngleDeg; else
/// std::invalid_argument naming `option` (the one check of every tool's --eta0, --eta-d).
void CheckTypedPose(const std::string& option, const Vector6& typed);


/// The simulated vehicle's M and D diagonals are the model's times these factors.
struct ModelError {
  Vector6 mass = Vector6::Ones();
  Vector6 damping = Vector6::Ones();

  void Validate() const;
  void Serialize(Archive* a);
};

/// Faults tturt-sim injects into its state messages, seeded (for tests of the link).
struct LinkFaults {
  double loss = 0.0;          ///< probability that a state is lost
  double burst = 0.0;         ///< probability that a loss of burst_length states starts
  std::int64_t burst_length = 10;
  double duplicate = 0.0;     ///< probability that a state is sent twice
  double reorder = 0.0;       ///< probability that a state is overtaken by the next one
  std::uint64_t seed = 0;

  void Validate() const;
  void Serialize(Archive* a);
};

/// The state messages of tturt-sim (the in-process simulator senses at every tick).
struct SensorParams {
  double rate = 100.0;            ///< Hz
  double delay = 0.0;             ///< s, transport delay
  double command_timeout = 0.5;   ///< s without a thrust command -> zero thrust
  LinkFaults faults;

  void Validate() const;
  void Serialize(Archive* a);
};

struct Scenario {
  /// The vehicle: the controller's model of it, and the plant's before model_error.
  VehicleParams vehicle;
  ModelError model_error;
  /// Thrusters, servo, disturbance of the simulated vehicle (its `vehicle` is ignored:
  /// Plant() builds it from vehicle and model_error).
  PlantParams plant;
  /// The controller; its control_period is the scenario's control_period.
  ControllerParams controller;
  /// Start pose at rest, m and rad; default: the paper's simulation scenario's.
  Vector6 eta0 = (Vector6() << 0.3, -0.3, 0.0, 30.0 * kDegree, -30.0 * kDegree, 30.0 * kDegree).finished();
  Vector6 eta_d = (Vector6() << 0.0, 0.0, 0.3, 0.0, 0.0, 0.0).finished();  ///< set point, m and rad (the paper's)
  SimulationParams simulation;
  SensorParams sensors;

  /// The simulated vehicle: vehicle with M and D scaled by model_error.
  PlantParams Plant() const;
  /// Checks every part (names the field: "plant.servo.tilt_duration: ...").
  void Validate() const;
  void Serialize(Archive* a);
};

}  // namespace tturt
