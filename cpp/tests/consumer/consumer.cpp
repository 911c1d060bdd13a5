// Links the installed tturt: a shipped vehicle read with tturt::params, one controller
// tick of tturt::core, its thrust command as a tturt::msgs message sent through LCM's
// in-process provider and decoded by tturt::node. Exit code 0 when all of that works.
#include <lcm/lcm-cpp.hpp>

#include <cstdio>

#include "tturt/controller.hpp"
#include "tturt/node/translators.hpp"
#include "tturt/yaml_io.hpp"

int main() {
  using namespace tturt;
  VehicleParams vehicle;
  yaml_io::ReadFile(std::string(TTURT_DATA_DIR) + "/vehicles/tturt-long.yaml",
                    [&](Archive* a) { vehicle.Serialize(a); });
  const SwitchingController controller(ControllerParams{}, vehicle);
  ControllerState state;
  const Vector6 eta = (Vector6() << 0.5, 0, 0, 0, 0, 0).finished();
  const ControllerOutput out = controller.Step(state, 0, eta, Vector6::Zero(), Vector6::Zero(), 0.0);

  node::ThrustCommand command;
  command.thrust = out.thrust;
  const msgs::thrust_command_t message = node::ToMessage(command);
  lcm::LCM lc("memq://");
  if (!lc.good()) return std::puts("consumer: LCM is not good"), 1;
  struct Handler {
    int heard = 0;
    double thrust0 = 0.0;
    void On(const lcm::ReceiveBuffer* buffer, const std::string&) {
      msgs::thrust_command_t m;
      if (node::Decode(buffer->data, buffer->data_size, m)) ++heard, thrust0 = m.thrust[0];
    }
  } handler;
  lc.subscribe("TTURT_THRUST", &Handler::On, &handler);
  lc.publish("TTURT_THRUST", &message);
  lc.handle();
  std::printf("consumer: length %g m, thrust %g %g %g %g N, heard %d\n", vehicle.length, out.thrust(0), out.thrust(1),
              out.thrust(2), out.thrust(3), handler.heard);
  const bool ok = vehicle.length == 0.9 && handler.heard == 1 && handler.thrust0 == out.thrust(0) &&
                  out.thrust.cwiseAbs().maxCoeff() > 0.0;
  return ok ? 0 : 1;
}
