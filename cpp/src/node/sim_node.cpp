#include "tturt/node/sim_node.hpp"

#include <algorithm>

#include <cmath>
#include <iterator>
#include <stdexcept>
#include <string>

#include "tturt/node/digest.hpp"
#include "validate.hpp"

namespace tturt::node {

using detail::Fail;

void SimNodeConfig::Validate() const {
  plant.Validate();
  noise.Validate();
  detail::RequireFinite("eta0", eta0);
  if (std::abs(eta0(kPitch)) >= kMaxPitch) Fail("eta0", "|theta| must be < 85 deg");
  detail::RequirePositive("step", step);
  if (step > 0.1) Fail("step", "must be <= 0.1 s");
  detail::RequirePositive("sensor_rate", sensor_rate);
  if (1.0 / sensor_rate < step * (1.0 - 1e-9))
    Fail("sensor_rate", "its period must be at least one step (" + detail::Num(step) + " s)");
  WholeTicks("sensor_rate (its period / step)", 1.0 / sensor_rate, step);
  detail::RequireNonNegative("sensor_delay", sensor_delay);
  detail::RequirePositive("command_timeout", command_timeout);
  detail::Prefixed("faults.", [&] { faults.Validate(); });
}

SimNodeConfig SimNodeConfig::FromScenario(const Scenario& scenario) {
  SimNodeConfig config;
  config.plant = scenario.Plant();
  config.eta0 = scenario.eta0;
  config.step = scenario.simulation.step;
  config.noise = scenario.simulation.noise;
  config.sensor_rate = scenario.sensors.rate;
  config.sensor_delay = scenario.sensors.delay;
  config.command_timeout = scenario.sensors.command_timeout;
  config.faults = scenario.sensors.faults;
  config.vehicle_digest = VehicleDigest(scenario.vehicle);
  return config;
}

namespace {

const SimNodeConfig& Validated(const SimNodeConfig& config) {
  config.Validate();
  return config;
}

}  // namespace

SimNode::SimNode(const SimNodeConfig& config, std::int64_t source_id)
    : config_(Validated(config)),
      plant_(config_.plant),
      fault_rng_(config_.faults.seed),
      steps_per_sample_(std::llround(1.0 / (config_.sensor_rate * config_.step))),
      noise_(config_.noise),
      current_(config_.plant.disturbance),
      current_now_(config_.plant.disturbance.current_ned) {
  state_.eta = config_.eta0;
  source_id_ = source_id;
  vehicle_digest_ = config_.vehicle_digest != 0 ? config_.vehicle_digest : VehicleDigest(config_.plant.vehicle);
  servo_digest_ = ServoDigest(config_.plant.servo.tilt_duration);
}

bool SimNode::OnThrustPacket(const void* data, std::size_t size, std::int64_t answering) {
  msgs::thrust_command_t msg;
  if (!Decode(data, size, msg)) {
    ++rejected_packets_;
    return false;
  }
  const ThrustCommand command = FromMessage(msg);
  if (!command.thrust.allFinite() || !std::isfinite(command.alpha_command) ||
      command.alpha_command < -0.1 || command.alpha_command > kPi / 2 + 0.1) {
    ++rejected_packets_;
    return false;
  }
  // Lockstep: the answer to the state just published, and only it, from the paired
  // controller (the first answer pairs). A forged command cannot end the wait.
  const bool answers = answering < 0 || msg.state_utime == answering;
  if (answers && answering >= 0 && paired_source_ == 0 && msg.source > 0) paired_source_ = msg.source;
  if (!answers || (paired_source_ != 0 && msg.source != paired_source_)) {
    ++foreign_commands_;
    return false;
  }
  answered_state_utime_ = msg.state_utime;
  thrust_ = command.thrust;
  command_time_ = time();
  // The command's own validity (a few control ticks), never longer than the timeout: a
  // controller that dies stops the thrusters within a few of its ticks.
  command_validity_ = command.valid_us > 0 ? std::min(command.valid_us * 1e-6, config_.command_timeout)
                                           : config_.command_timeout;
  ++commands_received_;
  plant_.CommandTilt(state_, command.alpha_command, time());
  return true;
}

std::vector<msgs::vehicle_state_t> SimNode::Sample(std::int64_t now_us) {
  std::vector<msgs::vehicle_state_t> out;
  const double t = time();
  if (steps_ % steps_per_sample_ == 0 && sampled_step_ != steps_) {
    sampled_step_ = steps_;
    VehicleState sample;
    // Strictly increasing stamps: after a stall the catch-up steps come within the same
    // microsecond, and a repeated utime would look like a duplicate to the controller.
    sample.utime = std::max(now_us, last_utime_ + 1);
    last_utime_ = sample.utime;
    sample.eta = state_.eta;
    sample.nu = state_.nu;
    sample.alpha = plant_.TiltAngle(state_, t);
    sample.source = source_id_;
    sample.vehicle_digest = vehicle_digest_;
    sample.servo_digest = servo_digest_;
    noise_.Apply(sample.eta, sample.nu);  // the noise Simulate adds, draw for draw
    if (current_.varying()) current_now_ = current_.Next(1.0 / config_.sensor_rate);  // until the next sample
    Release(t + config_.sensor_delay, ToMessage(sample));
  }
  while (!delayed_.empty() && delayed_.front().release_time <= t + 1e-12) {
    out.push_back(delayed_.front().msg);
    delayed_.pop_front();
  }
  return out;
}

void SimNode::Release(double when, const msgs::vehicle_state_t& msg) {
  const LinkFaults& f = config_.faults;
  // One draw per decision, always in this order: the faults are a function of the seed.
  const double lose = uniform_(fault_rng_), burst = uniform_(fault_rng_), twice = uniform_(fault_rng_),
               late = uniform_(fault_rng_);
  if (burst_left_ > 0 || burst < f.burst || lose < f.loss) {
    if (burst_left_ > 0) --burst_left_;
    else if (burst < f.burst) burst_left_ = f.burst_length - 1;
    ++lost_;
    return;
  }
  // Overtaken: released after the next sample (one sample period later, plus a little).
  if (late < f.reorder) {
    when += 1.0 / config_.sensor_rate + 0.5 * config_.step;
    ++reordered_;
  }
  const auto insert = [&](const msgs::vehicle_state_t& m) {
    auto it = delayed_.end();
    while (it != delayed_.begin() && std::prev(it)->release_time > when) --it;  // kept in release order
    delayed_.insert(it, {when, m});
  };
  insert(msg);
  if (twice < f.duplicate) {
    insert(msg);
    ++duplicated_;
  }
}

Vector4 SimNode::applied_thrust() const {
  // A silent controller (crashed, unplugged) must not leave the thrusters running.
  const bool fresh = command_time_ >= 0.0 && time() - command_time_ <= command_validity_ + 1e-12;
  return fresh ? thrust_ : Vector4::Zero();
}

void SimNode::Advance() {
  const double t = time();
  if (current_.varying()) plant_.StepInCurrent(state_, applied_thrust(), t, config_.step, current_now_);
  else plant_.Step(state_, applied_thrust(), t, config_.step);
  ++steps_;
  if (!Plant::Healthy(state_)) throw std::runtime_error("the simulated vehicle left the model's domain");
}

}  // namespace tturt::node
