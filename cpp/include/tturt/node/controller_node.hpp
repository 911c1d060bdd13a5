// The vehicle controller daemon's logic without its shell: packets and monotonic
// time in, thrust and status messages out. tturt-controller wraps it in a fixed-rate
// LCM loop; the tests drive it directly (no sockets, no sleeping).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "tturt/controller.hpp"
#include "tturt/node/config.hpp"
#include "tturt/node/loop_stats.hpp"
#include "tturt/node/signing.hpp"
#include "tturt/node/translators.hpp"

namespace tturt::node {

class ControllerNode {
 public:
  /// Validates a copy of `config` (throws ConfigError). source_id: this controller's id
  /// in its thrust commands (the shell draws a random one per process).
  explicit ControllerNode(ControllerNodeConfig config, std::int64_t source_id = 1);

  /// A packet from the state channel, received at monotonic time now_us. Undecodable
  /// packets, states that are non-finite or out of the configured range, stamped ahead
  /// of now (shared clock), or whose pose jumps further than their velocity allows, are
  /// rejected and counted. States whose utime does not advance are not used either:
  /// duplicates and reordered states are counted apart (harmless); once the state in
  /// force is stale, an older but new utime starts over. None ever reaches the controller.
  void OnStatePacket(const void* data, std::size_t size, std::int64_t now_us);
  /// A packet from the thrust channel: this controller's own commands come back (ignored);
  /// one from another source means a second controller: no thrust until none has been
  /// heard for limits.second_controller_hold (FAULT_SECOND_CONTROLLER).
  void OnThrustPacket(const void* data, std::size_t size, std::int64_t now_us);
  /// A packet from the set point channel; set points outside the workspace are rejected.
  void OnSetpointPacket(const void* data, std::size_t size, std::int64_t now_us);

  /// With signing configured (signing.key_file): checks the signature of a packet heard
  /// on `channel` at wall-clock time wall_us (signing.hpp). True, with *payload_size the
  /// size of the message without its signature, when it is authentic; false otherwise
  /// (counted by kind, FAULT_UNAUTHENTICATED): the shell then drops the packet. Without
  /// signing: true, the whole packet.
  bool Authenticate(std::string_view channel, const void* data, std::size_t size, std::int64_t wall_us,
                    std::size_t* payload_size);
  /// A message as this controller sends it on `channel`: encoded, and signed when signing
  /// is configured. The buffer is reused by the next call.
  template <typename Msg>
  const std::vector<std::uint8_t>& Seal(std::string_view channel, const Msg& msg, std::int64_t wall_us) {
    return link_.Seal(channel, msg, wall_us);
  }

  /// Pitch recovery ends this far inside limits.max_state_tilt (no chatter at the edge).
  static constexpr double kRecoveryHysteresis = 5.0 * kDegree;

  /// One control tick at monotonic time now_us: zero thrust unless a set point and a
  /// state younger than limits.state_timeout are at hand (the set point tracked moves
  /// towards the one received at limits.setpoint_speed and setpoint_turn_rate, from the
  /// pose at the first active tick), and zero while the measured
  /// tilt angle is off the configuration's by more than limits.max_tilt_error;
  /// otherwise the switching controller's thrust, scaled to limits.max_thrust. With the
  /// state's |pitch| beyond limits.max_state_tilt (up to 90 deg), pitch alone is
  /// controlled back towards level (FAULT_PITCH_RECOVERY) until it is
  /// kRecoveryHysteresis inside it; the set point then applies again.
  const msgs::thrust_command_t& Tick(std::int64_t now_us);

  /// Timing of the tick just run, measured by the shell.
  void RecordTiming(double period_error_us, double compute_us, std::int64_t missed_deadlines);

  /// States accepted so far (a shell ticking on each new state watches it).
  std::int64_t states_received() const { return states_received_; }

  /// Takes states only from the plant whose vehicle_state_t.source is `source` (> 0);
  /// others are foreign: counted, never used. Unpaired (0), any source is taken.
  void PairWithPlant(std::int64_t source) { plant_source_ = source; }
  /// Off: a state's digests are not compared with this controller's (a study of a
  /// controller that misjudges its servo, as tturt sil runs one). On by default.
  void CheckDigests(bool on) { check_digests_ = on; }
  /// States refused as foreign (another source than the paired plant's).
  std::int64_t foreign_states() const { return foreign_states_; }
  /// States refused because their vehicle or servo digest is not this controller's; the
  /// last such refusal in words ("" before any), for the shell's one line.
  std::int64_t mismatched_states() const { return mismatched_states_; }
  const std::string& mismatch() const { return mismatch_; }
  /// This controller's digests (digest.hpp): vehicle model, tilt duration, controller.
  std::int64_t vehicle_digest() const { return vehicle_digest_; }
  std::int64_t servo_digest() const { return servo_digest_; }
  std::int64_t controller_digest() const { return controller_digest_; }

  /// True when the tick just run should be followed by a status message.
  bool StatusDue() const;
  /// The status now; clears the "since the last status" fault flags.
  msgs::controller_status_t Status(std::int64_t now_us);

  /// With publish_rollouts: the predictive evaluation the tick just run finished (its
  /// paths, costs and verdict), to publish on channels.rollouts; nullptr when none did.
  const msgs::rollouts_t* FinishedRollouts() const { return rollouts_ready_ ? &rollouts_ : nullptr; }

  /// The all-zero command sent before exiting, and the matching last status.
  msgs::thrust_command_t StopCommand(std::int64_t now_us);


 private:
  enum class Verdict { kAccept, kReject, kDuplicate, kReordered };
  Verdict JudgeState(const VehicleState& s, std::int64_t now_us) const;
  bool StateFresh(std::int64_t now_us) const;  // the state in force is within the timeout
  double StateAge(std::int64_t now_us) const;  // s: by its utime (shared clock) or its arrival
  bool SetpointAcceptable(const Setpoint& s) const;
  std::int32_t Faults(std::int64_t now_us) const;

  ControllerNodeConfig config_;
  SwitchingController controller_;
  ControllerState controller_state_;
  std::int64_t status_every_;  // ticks between status messages

  VehicleState state_;
  std::int64_t state_received_us_ = -1;
  Setpoint setpoint_;
  std::int64_t setpoint_received_us_ = -1;

  std::int64_t ticks_ = 0;
  bool active_ = false;
  bool tilt_mismatch_since_status_ = false;  // a tick held thrust: measured tilt off the configuration
  bool stopped_ = false;
  Vector6 dimless_ = Vector6::Zero();
  msgs::thrust_command_t command_{};

  std::int64_t states_received_ = 0, setpoints_received_ = 0;
  std::int64_t rejected_packets_ = 0, rejected_states_ = 0, rejected_setpoints_ = 0;
  std::int64_t duplicate_states_ = 0, reordered_states_ = 0;
  std::int64_t source_id_;
  Vector6 reference_ = Vector6::Zero();  // the set point tracked: towards setpoint_ at the limited rates
  bool reference_set_ = false;
  void MoveReference();
  std::int64_t foreign_commands_ = 0;
  std::int64_t plant_source_ = 0;  // 0: any source
  std::int64_t foreign_states_ = 0, mismatched_states_ = 0;
  bool mismatch_since_status_ = false;
  bool check_digests_ = true;
  std::string mismatch_;
  std::int64_t vehicle_digest_, servo_digest_, controller_digest_;
  /// "" when the state's stated digests are this controller's, else what differs.
  std::string Mismatch(const VehicleState& s) const;
  std::int64_t foreign_heard_us_ = -1;  // the last command of another controller
  double state_delay_ = -1.0;  // s, the state in force's age on arrival (shared clock)
  bool bad_input_since_status_ = false;
  SignedLink link_;
  bool unauthenticated_since_status_ = false;
  bool recovering_ = false;  // pitch recovery (SwitchingController::StepPitchRecovery) in force
  std::int64_t evaluation_state_utime_ = 0;  // the state the running evaluation started from
  bool rollouts_ready_ = false;
  msgs::rollouts_t rollouts_{};
  void TakeRollouts(std::int64_t tick, std::int64_t evaluations_before, std::int64_t now_us);
  LoopStats stats_;
};

}  // namespace tturt::node
