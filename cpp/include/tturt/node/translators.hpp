// Pure translators between the LCM messages and the core's Eigen types, and strict
// decoding of raw packets. The only place the daemons touch the wire format.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tturt/msgs/controller_status_t.hpp"
#include "tturt/msgs/rollouts_t.hpp"
#include "tturt/msgs/setpoint_t.hpp"
#include "tturt/msgs/thrust_command_t.hpp"
#include "tturt/msgs/vehicle_state_t.hpp"
#include "tturt/types.hpp"

namespace tturt::node {

struct VehicleState {
  std::int64_t utime = 0;  ///< us
  Vector6 eta = Vector6::Zero();  ///< m, rad (earth frame)
  Vector6 nu = Vector6::Zero();   ///< m/s, rad/s (body frame)
  double alpha = 0.0;             ///< measured tilt angle, rad
  std::int64_t source = 0;          ///< the sender's id (0: not stated)
  std::int64_t vehicle_digest = 0;  ///< digest.hpp's of the sender's vehicle (0: not stated)
  std::int64_t servo_digest = 0;    ///< and of its servo's tilt duration
};

struct Setpoint {
  std::int64_t utime = 0;
  Vector6 eta_d = Vector6::Zero();  ///< m, rad
};

struct ThrustCommand {
  std::int64_t utime = 0;
  std::int64_t state_utime = 0;
  Vector4 thrust = Vector4::Zero();  ///< N
  double alpha_command = 0.0;        ///< rad
  Configuration configuration = Configuration::kHorizontal;
  bool tilting = false;
  std::int32_t valid_us = 0;   ///< how long the thruster side may apply it (0: its own timeout)
  std::int64_t source = 0;     ///< the sending controller's id
};

msgs::vehicle_state_t ToMessage(const VehicleState& state);
VehicleState FromMessage(const msgs::vehicle_state_t& msg);
msgs::setpoint_t ToMessage(const Setpoint& setpoint);
Setpoint FromMessage(const msgs::setpoint_t& msg);
msgs::thrust_command_t ToMessage(const ThrustCommand& command);
ThrustCommand FromMessage(const msgs::thrust_command_t& msg);

/// Decodes a packet of type Msg: false unless it is exactly one well-formed message of
/// that type (right fingerprint, no missing or trailing bytes).
template <typename Msg>
bool Decode(const void* data, std::size_t size, Msg& out) {
  if (data == nullptr || size > static_cast<std::size_t>(INT32_MAX)) return false;
  const int length = static_cast<int>(size);
  const int used = out.decode(data, 0, length);
  return used == length;
}

template <typename Msg>
std::vector<std::uint8_t> Encode(const Msg& msg) {
  std::vector<std::uint8_t> buffer(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(buffer.data(), 0, static_cast<int>(buffer.size()));
  return buffer;
}

}  // namespace tturt::node
