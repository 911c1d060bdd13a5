#include "tturt/node/controller_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tturt/node/digest.hpp"


namespace tturt::node {

using StatusMsg = msgs::controller_status_t;

namespace {

ControllerNodeConfig Validated(ControllerNodeConfig config) {
  config.Validate();
  return config;
}

bool AllFinite(const Vector6& v) { return v.allFinite(); }

}  // namespace

ControllerNode::ControllerNode(ControllerNodeConfig config, std::int64_t source_id)
    : config_(Validated(std::move(config))),
      controller_(config_.controller, config_.model),
      status_every_(std::max<std::int64_t>(1, std::llround(config_.rate / config_.EffectiveStatusRate()))),
      source_id_(source_id),
      vehicle_digest_(VehicleDigest(config_.model)),
      servo_digest_(ServoDigest(config_.controller.tilt_duration)),
      controller_digest_(ControllerDigest(config_.controller)),
      link_(config_.signing) {
  command_.configuration = msgs::thrust_command_t::CONFIGURATION_HORIZONTAL;
  controller_state_.prediction.record_paths = config_.publish_rollouts;
}

namespace {

// us from b to a, as a double: received stamps are any int64 (a forged one near INT64_MIN
// made `a - b` overflow, found by fuzz_messages), and a double difference cannot.
double MicrosBetween(std::int64_t a, std::int64_t b) { return static_cast<double>(a) - static_cast<double>(b); }

}  // namespace

double ControllerNode::StateAge(std::int64_t now_us) const {
  const std::int64_t since = config_.limits.state_clock_shared ? state_.utime : state_received_us_;
  return MicrosBetween(now_us, since) * 1e-6;
}

bool ControllerNode::StateFresh(std::int64_t now_us) const {
  return state_received_us_ >= 0 && StateAge(now_us) <= config_.limits.state_timeout;
}

ControllerNode::Verdict ControllerNode::JudgeState(const VehicleState& s, std::int64_t now_us) const {
  const Limits& l = config_.limits;
  if (!AllFinite(s.eta) || !AllFinite(s.nu) || !std::isfinite(s.alpha)) return Verdict::kReject;
  // A stamp from the future (shared clock) is a forgery or a broken clock: taking it
  // would lock the true source out until it went stale.
  if (l.state_clock_shared && MicrosBetween(s.utime, now_us) > l.max_state_lead * 1e6) return Verdict::kReject;
  // Not a tilt angle at all (a servo merely off its mark is the tilt gate's business).
  constexpr double kAlphaMargin = 20.0 * kDegree;
  if (s.alpha < -kAlphaMargin || s.alpha > kPi / 2 + kAlphaMargin) return Verdict::kReject;
  if (std::abs(s.eta(kRoll)) > 1e6 || std::abs(s.eta(kYaw)) > 1e6) return Verdict::kReject;  // any angle, sane numbers
  if (s.eta.head<3>().cwiseAbs().maxCoeff() > l.max_state_distance) return Verdict::kReject;
  // ZYX pitch is within +-90 deg; beyond max_state_tilt, the pitch recovery takes it.
  if (std::abs(s.eta(kPitch)) > kPi / 2 + 1e-9) return Verdict::kReject;
  if (s.nu.head<3>().cwiseAbs().maxCoeff() > l.max_state_speed) return Verdict::kReject;
  if (s.nu.tail<3>().cwiseAbs().maxCoeff() > l.max_state_rate) return Verdict::kReject;
  if (state_received_us_ < 0) return Verdict::kAccept;
  const bool fresh = StateFresh(now_us);
  // Time must move on: a replayed or frozen navigation output is not a fresh state. Once
  // the state in force has gone stale, a source whose clock stepped back (a restart, a
  // clock correction) may start over, but the very same utime never counts again.
  if (s.utime == state_.utime) return Verdict::kDuplicate;
  if (s.utime < state_.utime && fresh) return Verdict::kReordered;
  if (fresh && s.utime > state_.utime) {
    // The pose may move only as far as the velocities allow over the time between the
    // two measurements (twice the larger one, for a margin), plus a tolerance.
    const double dt = MicrosBetween(s.utime, state_.utime) * 1e-6;
    const double speed = std::max(s.nu.head<3>().norm(), state_.nu.head<3>().norm());
    const double rate = std::max(s.nu.tail<3>().norm(), state_.nu.tail<3>().norm());
    const double moved = (s.eta.head<3>() - state_.eta.head<3>()).norm();
    double turned = 0.0;
    // Near pitch +-90 deg roll and yaw are ill-defined (a navigation filter may flip
    // them at will): only pitch must move consistently there.
    const bool singular = std::max(std::abs(s.eta(kPitch)), std::abs(state_.eta(kPitch))) > l.max_state_tilt;
    for (int i = singular ? kPitch : kRoll; i <= (singular ? kPitch : kYaw); ++i)
      turned = std::max(turned, std::abs(WrapAngle(s.eta(i) - state_.eta(i))));
    // Euler rates exceed the body rates by up to 1/cos(pitch).
    const double euler = rate / std::max(0.05, std::cos(std::max(std::abs(s.eta(kPitch)), std::abs(state_.eta(kPitch)))));
    if (moved > 2.0 * speed * dt + l.jump_position || turned > 2.0 * euler * dt + l.jump_angle)
      return Verdict::kReject;
  }
  return Verdict::kAccept;
}

std::string ControllerNode::Mismatch(const VehicleState& s) const {
  const auto hex = [](std::int64_t d) {
    char text[20];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(d));
    return std::string(text);
  };
  std::string differs;  // "vehicle (digest ...) is not this controller's (...); tilt duration ..."
  const auto add = [&](const char* what, std::int64_t theirs, std::int64_t ours) {
    if (theirs == 0 || theirs == ours) return;  // 0: not stated
    differs += std::string(differs.empty() ? "" : "; ") + what + " (digest " + hex(theirs) +
               ") is not this controller's (" + hex(ours) + ")";
  };
  add("vehicle", s.vehicle_digest, vehicle_digest_);
  add("tilt duration", s.servo_digest, servo_digest_);
  return differs.empty() ? differs : "the plant's " + differs;
}

bool ControllerNode::SetpointAcceptable(const Setpoint& s) const {
  const Limits& l = config_.limits;
  if (!AllFinite(s.eta_d)) return false;
  for (int i = 0; i < 3; ++i)
    if (s.eta_d(i) < l.workspace_min(i) || s.eta_d(i) > l.workspace_max(i)) return false;
  return std::abs(s.eta_d(kRoll)) <= l.max_setpoint_tilt && std::abs(s.eta_d(kPitch)) <= l.max_setpoint_tilt &&
         std::abs(s.eta_d(kYaw)) <= 4.0 * kPi;  // any heading, but a sane number
}

namespace {

// Decodes and checks one packet: false (and counted) unless it is a well-formed message
// whose content passes `acceptable`.
template <typename Msg, typename Value, typename Check>
bool Admit(const void* data, std::size_t size, Check&& acceptable, std::int64_t& rejected_packets,
           std::int64_t& rejected_values, Value& out) {
  Msg msg;
  if (!Decode(data, size, msg)) {
    ++rejected_packets;
    return false;
  }
  out = FromMessage(msg);
  if (!acceptable(out)) {
    ++rejected_values;
    return false;
  }
  return true;
}

}  // namespace

void ControllerNode::OnStatePacket(const void* data, std::size_t size, std::int64_t now_us) {
  msgs::vehicle_state_t msg;
  if (!Decode(data, size, msg)) {
    ++rejected_packets_;
    bad_input_since_status_ = true;
    return;
  }
  const VehicleState state = FromMessage(msg);
  if (plant_source_ != 0 && state.source != plant_source_) {
    ++foreign_states_;
    return;
  }
  if (std::string differs = check_digests_ ? Mismatch(state) : std::string(); !differs.empty()) {  // another vehicle or servo: not ours to control
    ++mismatched_states_;
    mismatch_since_status_ = true;
    mismatch_ = std::move(differs);
    return;
  }
  switch (JudgeState(state, now_us)) {
    case Verdict::kDuplicate:  // harmless (a repeated datagram): counted apart, not bad input
      ++duplicate_states_;
      return;
    case Verdict::kReordered:
      ++reordered_states_;
      return;
    case Verdict::kReject:
      ++rejected_states_;
      bad_input_since_status_ = true;
      return;
    case Verdict::kAccept:
      break;
  }
  state_ = state;
  state_received_us_ = now_us;
  state_delay_ = config_.limits.state_clock_shared ? MicrosBetween(now_us, state.utime) * 1e-6 : -1.0;
  ++states_received_;
}

void ControllerNode::OnThrustPacket(const void* data, std::size_t size, std::int64_t now_us) {
  msgs::thrust_command_t msg;
  if (!Decode(data, size, msg) || msg.source == source_id_) return;  // garbage is the bus's, ours is ours
  ++foreign_commands_;
  foreign_heard_us_ = now_us;
}

void ControllerNode::OnSetpointPacket(const void* data, std::size_t size, std::int64_t now_us) {
  Setpoint setpoint;
  if (!Admit<msgs::setpoint_t>(data, size, [this](const Setpoint& s) { return SetpointAcceptable(s); },
                               rejected_packets_, rejected_setpoints_, setpoint)) {
    bad_input_since_status_ = true;
    return;
  }
  setpoint_ = setpoint;
  setpoint_received_us_ = now_us;
  ++setpoints_received_;
}

bool ControllerNode::Authenticate(std::string_view channel, const void* data, std::size_t size, std::int64_t wall_us,
                                  std::size_t* payload_size) {
  if (link_.Open(channel, data, size, wall_us, payload_size) == SignatureVerdict::kAccepted) return true;
  unauthenticated_since_status_ = true;
  return false;
}

std::int32_t ControllerNode::Faults(std::int64_t now_us) const {
  std::int32_t faults = 0;
  if (state_received_us_ < 0) faults |= StatusMsg::FAULT_NO_STATE;
  if (setpoint_received_us_ < 0) faults |= StatusMsg::FAULT_NO_SETPOINT;
  if (state_received_us_ >= 0 && !StateFresh(now_us)) {
    faults |= StatusMsg::FAULT_STATE_STALE;
    // It arrived within the timeout, but was measured before it: transport delay.
    if (MicrosBetween(now_us, state_received_us_) <= config_.limits.state_timeout * 1e6)
      faults |= StatusMsg::FAULT_STATE_DELAYED;
  }
  if (bad_input_since_status_) faults |= StatusMsg::FAULT_BAD_INPUT;
  if (stats_.missed_since_status) faults |= StatusMsg::FAULT_DEADLINE_MISS;
  if (tilt_mismatch_since_status_) faults |= StatusMsg::FAULT_TILT_MISMATCH;
  if (unauthenticated_since_status_) faults |= StatusMsg::FAULT_UNAUTHENTICATED;
  if (recovering_) faults |= StatusMsg::FAULT_PITCH_RECOVERY;
  if (mismatch_since_status_) faults |= StatusMsg::FAULT_PARAMS_MISMATCH;
  if (foreign_heard_us_ >= 0 &&
      MicrosBetween(now_us, foreign_heard_us_) <= config_.limits.second_controller_hold * 1e6)
    faults |= StatusMsg::FAULT_SECOND_CONTROLLER;
  return faults;
}

const msgs::thrust_command_t& ControllerNode::Tick(std::int64_t now_us) {
  const std::int64_t tick = ticks_++;
  const std::int32_t blocking = StatusMsg::FAULT_NO_STATE | StatusMsg::FAULT_NO_SETPOINT |
                                StatusMsg::FAULT_STATE_STALE | StatusMsg::FAULT_SECOND_CONTROLLER;
  active_ = !stopped_ && (Faults(now_us) & blocking) == 0;
  ThrustCommand command;
  command.utime = now_us;
  // Pitch recovery from beyond limits.max_state_tilt until kRecoveryHysteresis inside it.
  const double pitch = std::abs(state_.eta(kPitch));
  if (pitch > config_.limits.max_state_tilt) recovering_ = true;
  else if (pitch < config_.limits.max_state_tilt - kRecoveryHysteresis) recovering_ = false;
  rollouts_ready_ = false;
  if (active_) {
    const std::int64_t evaluations = controller_state_.prediction.evaluations;
    // The controller's output stage applies controller.max_thrust and the tilt gate.
    if (!recovering_) MoveReference();
    const ControllerOutput out =
        recovering_ ? controller_.StepPitchRecovery(controller_state_, tick, state_.eta, state_.nu, state_.alpha)
                    : controller_.Step(controller_state_, tick, state_.eta, state_.nu, reference_, state_.alpha);
    tilt_mismatch_since_status_ = tilt_mismatch_since_status_ || out.tilt_mismatch;
    command.thrust = out.thrust;
    command.state_utime = state_.utime;
    dimless_ = out.dimless;
    if (config_.publish_rollouts) TakeRollouts(tick, evaluations, now_us);
  }
  // Inactive: thrust stays zero; a tilt under way completes on its tick count.
  command.configuration = controller_state_.configuration;
  command.tilting = controller_state_.tilting &&
                    (controller_.params().continuous_tilt || tick < controller_state_.tilt_end_tick);
  command.alpha_command = controller_.CommandedAngle(controller_state_);
  command.valid_us = static_cast<std::int32_t>(
      std::llround(config_.limits.command_validity_ticks * 1e6 / config_.rate));
  command.source = source_id_;
  command_ = ToMessage(command);
  return command_;
}

void ControllerNode::TakeRollouts(std::int64_t tick, std::int64_t evaluations_before, std::int64_t now_us) {
  const PredictionState& p = controller_state_.prediction;
  if (p.start_tick == tick) evaluation_state_utime_ = state_.utime;
  if (p.evaluations == evaluations_before) return;
  rollouts_.utime = now_us;
  rollouts_.state_utime = evaluation_state_utime_;
  rollouts_.evaluation = p.evaluations;
  rollouts_.rollout_step = controller_.params().policy.rollout_step;
  rollouts_.every = static_cast<std::int32_t>(controller_.PathEvery());
  rollouts_.switch_now_cost = p.branch[0].cost;
  rollouts_.stay_cost = p.branch[1].cost;
  rollouts_.switch_now = p.branch[0].cost < p.branch[1].cost;  // Predict's verdict
  const auto copy = [](const std::vector<Vector3>& path, std::int32_t& n, std::vector<double>& out) {
    out.resize(3 * path.size());  // its capacity kept from the last evaluation
    for (std::size_t i = 0; i < path.size(); ++i)
      for (std::size_t k = 0; k < 3; ++k) out[3 * i + k] = path[i](static_cast<Eigen::Index>(k));
    n = static_cast<std::int32_t>(out.size());
  };
  copy(p.branch[0].path, rollouts_.n_switch_now, rollouts_.switch_now_path);
  copy(p.branch[1].path, rollouts_.n_stay, rollouts_.stay_path);
  rollouts_ready_ = true;
}

void ControllerNode::MoveReference() {
  const Limits& l = config_.limits;
  if (!std::isfinite(l.setpoint_speed) && !std::isfinite(l.setpoint_turn_rate)) {
    reference_ = setpoint_.eta_d;  // no limit: the set point as received, bit for bit
    return;
  }
  if (!reference_set_) {  // from where the vehicle is when control starts
    reference_ = state_.eta;
    reference_set_ = true;
  }
  const double dt = 1.0 / config_.rate;
  const Vector3 to_go = setpoint_.eta_d.head<3>() - reference_.head<3>();
  const double reach = l.setpoint_speed * dt;
  reference_.head<3>() = to_go.norm() <= reach ? Vector3(setpoint_.eta_d.head<3>())
                                               : Vector3(reference_.head<3>() + to_go * (reach / to_go.norm()));
  for (int i = kRoll; i <= kYaw; ++i) {
    const double turn = WrapAngle(setpoint_.eta_d(i) - reference_(i)), step = l.setpoint_turn_rate * dt;
    reference_(i) = std::abs(turn) <= step ? setpoint_.eta_d(i) : reference_(i) + std::copysign(step, turn);
  }
}

void ControllerNode::RecordTiming(double period_error_us, double compute_us, std::int64_t missed_deadlines) {
  stats_.period_error_us.Add(period_error_us);
  stats_.compute_us.Add(compute_us);
  if (missed_deadlines > 0) {
    stats_.deadline_misses += missed_deadlines;
    stats_.missed_since_status = true;
  }
}

bool ControllerNode::StatusDue() const { return ticks_ > 0 && (ticks_ - 1) % status_every_ == 0; }

msgs::controller_status_t ControllerNode::Status(std::int64_t now_us) {
  StatusMsg s{};
  s.utime = now_us;
  s.faults = Faults(now_us);
  s.active = active_;
  if (stopped_) s.mode = StatusMsg::MODE_STOPPED;
  else if (active_) s.mode = StatusMsg::MODE_ACTIVE;
  else if (s.faults & StatusMsg::FAULT_STATE_STALE) s.mode = StatusMsg::MODE_FAULT;
  else s.mode = StatusMsg::MODE_WAITING;
  s.configuration = command_.configuration;
  s.tilting = command_.tilting;
  for (int i = 0; i < 6; ++i) s.dimless[i] = dimless_(i);
  s.state_age = state_received_us_ < 0 ? -1.0 : MicrosBetween(now_us, state_received_us_) * 1e-6;
  s.setpoint_age = setpoint_received_us_ < 0 ? -1.0 : MicrosBetween(now_us, setpoint_received_us_) * 1e-6;
  s.ticks = ticks_;
  s.switches = controller_state_.switches;
  s.deadline_misses = stats_.deadline_misses;
  s.period_error_p50_us = stats_.period_error_us.Percentile(0.50);
  s.period_error_p99_us = stats_.period_error_us.Percentile(0.99);
  s.period_error_max_us = stats_.period_error_us.max();
  s.compute_p50_us = stats_.compute_us.Percentile(0.50);
  s.compute_p99_us = stats_.compute_us.Percentile(0.99);
  s.compute_max_us = stats_.compute_us.max();
  s.states_received = states_received_;
  s.setpoints_received = setpoints_received_;
  s.rejected_packets = rejected_packets_;
  s.rejected_states = rejected_states_;
  s.rejected_setpoints = rejected_setpoints_;
  s.duplicate_states = duplicate_states_;
  s.reordered_states = reordered_states_;
  s.state_delay = state_delay_;
  s.foreign_commands = foreign_commands_;
  s.foreign_states = foreign_states_;
  s.mismatched_states = mismatched_states_;
  s.vehicle_digest = vehicle_digest_;
  s.servo_digest = servo_digest_;
  s.controller_digest = controller_digest_;
  const SignatureCounts& signatures = link_.counts();
  s.unsigned_messages = signatures.unsigned_messages;
  s.bad_signatures = signatures.bad_signature;
  s.replayed_messages = signatures.replayed;
  s.old_messages = signatures.old;
  bad_input_since_status_ = false;
  unauthenticated_since_status_ = false;
  tilt_mismatch_since_status_ = false;
  mismatch_since_status_ = false;
  stats_.missed_since_status = false;
  return s;
}

msgs::thrust_command_t ControllerNode::StopCommand(std::int64_t now_us) {
  stopped_ = true;
  active_ = false;
  ThrustCommand command;
  command.utime = now_us;
  command.configuration = controller_state_.configuration;
  command.alpha_command = controller_.CommandedAngle(controller_state_);
  command.source = source_id_;
  command_ = ToMessage(command);
  return command_;
}

}  // namespace tturt::node
