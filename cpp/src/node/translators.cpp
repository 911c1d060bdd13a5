#include "tturt/node/translators.hpp"

namespace tturt::node {

namespace {

template <int N>
void CopyOut(const Eigen::Matrix<double, N, 1>& v, double* out) {
  for (int i = 0; i < N; ++i) out[i] = v(i);
}

template <int N>
Eigen::Matrix<double, N, 1> CopyIn(const double* in) {
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = in[i];
  return v;
}

}  // namespace

msgs::vehicle_state_t ToMessage(const VehicleState& state) {
  msgs::vehicle_state_t msg{};
  msg.utime = state.utime;
  CopyOut<6>(state.eta, msg.eta);
  CopyOut<6>(state.nu, msg.nu);
  msg.alpha = state.alpha;
  msg.source = state.source;
  msg.vehicle_digest = state.vehicle_digest;
  msg.servo_digest = state.servo_digest;
  return msg;
}

VehicleState FromMessage(const msgs::vehicle_state_t& msg) {
  VehicleState state;
  state.utime = msg.utime;
  state.eta = CopyIn<6>(msg.eta);
  state.nu = CopyIn<6>(msg.nu);
  state.alpha = msg.alpha;
  state.source = msg.source;
  state.vehicle_digest = msg.vehicle_digest;
  state.servo_digest = msg.servo_digest;
  return state;
}

msgs::setpoint_t ToMessage(const Setpoint& setpoint) {
  msgs::setpoint_t msg{};
  msg.utime = setpoint.utime;
  CopyOut<6>(setpoint.eta_d, msg.eta_d);
  return msg;
}

Setpoint FromMessage(const msgs::setpoint_t& msg) {
  Setpoint setpoint;
  setpoint.utime = msg.utime;
  setpoint.eta_d = CopyIn<6>(msg.eta_d);
  return setpoint;
}

msgs::thrust_command_t ToMessage(const ThrustCommand& command) {
  msgs::thrust_command_t msg{};
  msg.utime = command.utime;
  msg.state_utime = command.state_utime;
  CopyOut<4>(command.thrust, msg.thrust);
  msg.alpha_command = command.alpha_command;
  msg.configuration = static_cast<std::int8_t>(command.configuration);
  msg.tilting = command.tilting;
  msg.valid_us = command.valid_us;
  msg.source = command.source;
  return msg;
}

ThrustCommand FromMessage(const msgs::thrust_command_t& msg) {
  ThrustCommand command;
  command.utime = msg.utime;
  command.state_utime = msg.state_utime;
  command.thrust = CopyIn<4>(msg.thrust);
  command.alpha_command = msg.alpha_command;
  command.configuration =
      msg.configuration == msgs::thrust_command_t::CONFIGURATION_VERTICAL ? Configuration::kVertical
                                                                           : Configuration::kHorizontal;
  command.tilting = msg.tilting;
  command.valid_us = msg.valid_us;
  command.source = msg.source;
  return command;
}

}  // namespace tturt::node
