// The simulated vehicle daemon's logic without its shell: the core's Plant stepped
// in fixed steps, fed with thrust commands, sampled into state messages with optional
// noise and delay. tturt-sim paces it against the wall clock.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <random>
#include <vector>

#include "tturt/plant.hpp"
#include "tturt/scenario.hpp"
#include "tturt/simulator.hpp"
#include "tturt/node/translators.hpp"

namespace tturt::node {

struct SimNodeConfig {
  PlantParams plant;                  ///< vehicle, thrusters, servo (tilt duration), disturbance
  Vector6 eta0 = Vector6::Zero();     ///< start pose at rest, m and rad
  double step = 0.001;                ///< physics (RK4) step, s
  double sensor_rate = 100.0;         ///< Hz, state messages; step must divide its period
  double sensor_delay = 0.0;          ///< s, transport delay of the state messages
  SensorNoise noise;                  ///< Gaussian noise on the published eta and nu (the core's NoiseSource)
  double command_timeout = 0.5;       ///< s without a thrust command -> zero thrust
  LinkFaults faults;                  ///< loss, bursts, duplicates, reordering of the states
  /// The digest its states state of the vehicle (digest.hpp): the nominal one, before
  /// model error, which is what the controller's model is. 0: plant.vehicle's.
  std::int64_t vehicle_digest = 0;

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
  /// What tturt-sim takes from a scenario: its plant (vehicle and model error applied),
  /// eta0, simulation.step and .noise, and the sensors section.
  static SimNodeConfig FromScenario(const Scenario& scenario);
};

class SimNode {
 public:
  /// `source_id` goes on every state it publishes (vehicle_state_t.source).
  explicit SimNode(const SimNodeConfig& config, std::int64_t source_id = 1);

  /// A thrust_command_t packet; undecodable or non-finite ones are counted and ignored.
  /// The tilt command goes to the servo at once, the thrust from the next step on.
  /// Paired with a controller (PairWith), a command from any other source is foreign:
  /// counted, never applied. `answering` >= 0 (lockstep): only the command computed from
  /// the state of that utime is the answer; any other is foreign too. Returns true when
  /// the command was applied.
  bool OnThrustPacket(const void* data, std::size_t size, std::int64_t answering = -1);

  /// Takes commands only from the controller whose thrust_command_t.source is `source`
  /// (> 0). Unpaired, a lockstep run pairs with the source of the first answer.
  void PairWith(std::int64_t source) { paired_source_ = source; }
  std::int64_t paired_source() const { return paired_source_; }
  /// Commands refused as foreign: another source, or (lockstep) not the answer awaited.
  std::int64_t foreign_commands() const { return foreign_commands_; }
  /// The state utime the last applied command answered (-1: none yet).
  std::int64_t answered_state_utime() const { return answered_state_utime_; }

  /// Samples the state if a sensor sample is due at the present step (each step is
  /// sampled at most once) and returns the messages due for publication now: utime =
  /// now_us at sampling, released sensor_delay later. Call before Advance.
  std::vector<msgs::vehicle_state_t> Sample(std::int64_t now_us);

  /// Integrates one step with the thrust last commanded (zero once it is older than
  /// command_timeout). Throws std::runtime_error if the state leaves the model's domain.
  void Advance();

  double time() const { return static_cast<double>(steps_) * config_.step; }  ///< s
  const PlantState& state() const { return state_; }
  std::int64_t commands_received() const { return commands_received_; }
  /// Faults injected so far: states lost, sent twice, overtaken.
  std::int64_t lost() const { return lost_; }
  std::int64_t duplicated() const { return duplicated_; }
  std::int64_t reordered() const { return reordered_; }
  /// The thrust command in force at the present time (zero once it has expired), N.
  Vector4 applied_thrust() const;
  std::int64_t rejected_packets() const { return rejected_packets_; }

 private:
  SimNodeConfig config_;
  Plant plant_;
  PlantState state_;
  std::int64_t steps_ = 0;
  std::int64_t sampled_step_ = -1;
  std::int64_t last_utime_ = std::numeric_limits<std::int64_t>::min() + 1;  // of the last sample
  /// Queues a sampled message for release at sim time `when`, through the link faults.
  void Release(double when, const msgs::vehicle_state_t& msg);
  std::mt19937_64 fault_rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::int64_t burst_left_ = 0;
  std::int64_t lost_ = 0, duplicated_ = 0, reordered_ = 0;
  std::int64_t steps_per_sample_;
  Vector4 thrust_ = Vector4::Zero();
  double command_time_ = -1.0;  // sim time of the last accepted command
  std::int64_t paired_source_ = 0;  // 0: not paired
  std::int64_t source_id_, vehicle_digest_, servo_digest_;  // stated on every state
  std::int64_t foreign_commands_ = 0;
  std::int64_t answered_state_utime_ = -1;
  double command_validity_ = 0.0;  // s that command is applied (its valid_us, at most command_timeout)
  std::int64_t commands_received_ = 0, rejected_packets_ = 0;
  NoiseSource noise_;  // the core's sensor noise, the very draws tturt.simulate makes
  CurrentProcess current_;  // a varying current, drawn once a sample as tturt.simulate draws it once a tick
  Vector3 current_now_;
  struct Pending {
    double release_time;
    msgs::vehicle_state_t msg;
  };
  std::deque<Pending> delayed_;
};

}  // namespace tturt::node
