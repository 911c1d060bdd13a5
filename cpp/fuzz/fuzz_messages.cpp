// libFuzzer target: every byte string as each of the four LCM messages, through the
// decoders and the daemons' packet handlers (validation, ordering, staleness), signed and
// unsigned. A finding is a crash, a sanitizer report or an exception escaping: the
// handlers must count bad input, never throw.
#include <cstddef>
#include <cstdint>

#include "tturt/msgs/controller_status_t.hpp"
#include "tturt/node/controller_node.hpp"
#include "tturt/node/sim_node.hpp"
#include "tturt/node/translators.hpp"

namespace {

tturt::node::ControllerNode& Controller() {
  static tturt::node::ControllerNode node{tturt::node::ControllerNodeConfig{}, 42};
  return node;
}

tturt::node::SimNode& Sim() {
  static tturt::node::SimNode node{tturt::node::SimNodeConfig{}};
  return node;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tturt;
  msgs::vehicle_state_t state;
  msgs::setpoint_t setpoint;
  msgs::thrust_command_t thrust;
  msgs::controller_status_t status;
  (void)node::Decode(data, size, state);
  (void)node::Decode(data, size, setpoint);
  (void)node::Decode(data, size, thrust);
  (void)node::Decode(data, size, status);
  // The first byte picks the handler, so that one input reaches each in turn.
  static std::int64_t now_us = 1'000'000;
  now_us += 10'000;
  node::ControllerNode& controller = Controller();
  const std::uint8_t* body = size > 0 ? data + 1 : data;
  const std::size_t length = size > 0 ? size - 1 : 0;
  switch (size > 0 ? data[0] % 5 : 0) {
    case 0: controller.OnStatePacket(body, length, now_us); break;
    case 1: controller.OnSetpointPacket(body, length, now_us); break;
    case 2: controller.OnThrustPacket(body, length, now_us); break;
    case 3: (void)Sim().OnThrustPacket(body, length, now_us % 3 == 0 ? -1 : now_us); break;
    default: (void)controller.Tick(now_us); break;
  }
  return 0;
}
