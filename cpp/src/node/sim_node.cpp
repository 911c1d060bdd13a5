#include "tturt/node/sim_node.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tturt::node {

namespace {

[[noreturn]] void Fail(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

}  // namespace

void SimNodeConfig::Validate() const {
  plant.Validate();
  noise.Validate();
  if (!eta0.allFinite()) Fail("eta0", "must be finite");
  if (std::abs(eta0(kPitch)) >= 85.0 * kDegree) Fail("eta0", "|theta| must be < 85 deg");
  if (!(step > 0.0) || !std::isfinite(step) || step > 0.1) Fail("step", "must be in (0, 0.1] s");
  if (!(sensor_rate > 0.0) || !std::isfinite(sensor_rate)) Fail("sensor_rate", "must be > 0 Hz");
  const double ratio = 1.0 / (sensor_rate * step);
  if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6 * ratio)
    Fail("sensor_rate", "its period must be a whole number of steps (" + std::to_string(step) + " s)");
  if (!(sensor_delay >= 0.0) || !std::isfinite(sensor_delay)) Fail("sensor_delay", "must be >= 0 s");
  if (!(command_timeout > 0.0) || !std::isfinite(command_timeout)) Fail("command_timeout", "must be > 0 s");
}

namespace {

const SimNodeConfig& Validated(const SimNodeConfig& config) {
  config.Validate();
  return config;
}

}  // namespace

SimNode::SimNode(const SimNodeConfig& config)
    : config_(Validated(config)),
      plant_(config_.plant),
      steps_per_sample_(std::llround(1.0 / (config_.sensor_rate * config_.step))),
      rng_(config_.noise.seed) {
  state_.eta = config_.eta0;
}

void SimNode::OnThrustPacket(const void* data, std::size_t size) {
  msgs::thrust_command_t msg;
  if (!Decode(data, size, msg)) {
    ++rejected_packets_;
    return;
  }
  const ThrustCommand command = FromMessage(msg);
  if (!command.thrust.allFinite() || !std::isfinite(command.alpha_command) ||
      command.alpha_command < -0.1 || command.alpha_command > kPi / 2 + 0.1) {
    ++rejected_packets_;
    return;
  }
  thrust_ = command.thrust;
  command_time_ = time();
  ++commands_received_;
  plant_.CommandTilt(state_, command.alpha_command, time());
}

std::vector<msgs::vehicle_state_t> SimNode::Sample(std::int64_t now_us) {
  std::vector<msgs::vehicle_state_t> out;
  const double t = time();
  if (steps_ % steps_per_sample_ == 0 && sampled_step_ != steps_) {
    sampled_step_ = steps_;
    VehicleState sample;
    sample.utime = now_us;
    sample.eta = state_.eta;
    sample.nu = state_.nu;
    sample.alpha = plant_.TiltAngle(state_, t);
    for (int i = 0; i < 6; ++i) {
      if (config_.noise.eta_std(i) > 0.0) sample.eta(i) += config_.noise.eta_std(i) * normal_(rng_);
      if (config_.noise.nu_std(i) > 0.0) sample.nu(i) += config_.noise.nu_std(i) * normal_(rng_);
    }
    delayed_.push_back({t + config_.sensor_delay, ToMessage(sample)});
  }
  while (!delayed_.empty() && delayed_.front().release_time <= t + 1e-12) {
    out.push_back(delayed_.front().msg);
    delayed_.pop_front();
  }
  return out;
}

void SimNode::Advance() {
  const double t = time();
  // A silent controller (crashed, unplugged) must not leave the thrusters running.
  const bool fresh = command_time_ >= 0.0 && t - command_time_ <= config_.command_timeout;
  plant_.Step(state_, fresh ? thrust_ : Vector4::Zero(), t, config_.step);
  ++steps_;
  if (!Plant::Healthy(state_)) throw std::runtime_error("the simulated vehicle left the model's domain");
}

}  // namespace tturt::node
