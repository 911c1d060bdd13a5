#include "tturt/scenario.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "validate.hpp"

namespace tturt {

void CheckTypedPose(const std::string& option, const Vector6& typed) {
  for (int i = 0; i < 6; ++i) {
    const double v = typed(i);
    if (!std::isfinite(v))
      throw std::invalid_argument(option + ": value " + std::to_string(i + 1) + " must be finite, got " +
                                  detail::Num(v));
    if (i < 3 && std::abs(v) > kMaxTypedPosition)
      throw std::invalid_argument(option + ": position " + detail::Num(v) + " m is over " +
                                  detail::Num(kMaxTypedPosition) + " m; positions are in metres");
    if (i >= 3 && std::abs(v) > kMaxTypedAngleDeg)
      throw std::invalid_argument(option + ": angle " + detail::Num(v) + " deg exceeds " +
                                  detail::Num(kMaxTypedAngleDeg) + " deg; angles are in degrees");
  }
}


using detail::Prefixed;

void ModelError::Validate() const {
  detail::RequirePositive("mass", mass);
  detail::RequirePositive("damping", damping);
}

void LinkFaults::Validate() const {
  for (const auto& [name, p] : {std::pair<const char*, double>{"loss", loss}, {"burst", burst},
                                {"duplicate", duplicate}, {"reorder", reorder}})
    if (!(p >= 0.0 && p <= 1.0)) detail::Fail(name, "must be a probability in [0, 1], got " + detail::Num(p));
  if (burst_length < 1) detail::Fail("burst_length", "must be >= 1, got " + std::to_string(burst_length));
}

void SensorParams::Validate() const {
  detail::RequirePositive("rate", rate);
  detail::RequireNonNegative("delay", delay);
  detail::RequirePositive("command_timeout", command_timeout);
  Prefixed("faults.", [&] { faults.Validate(); });
}

PlantParams Scenario::Plant() const {
  PlantParams p = plant;
  p.vehicle = vehicle;
  p.vehicle.mass = vehicle.mass.cwiseProduct(model_error.mass);
  p.vehicle.quadratic_damping = vehicle.quadratic_damping.cwiseProduct(model_error.damping);
  return p;
}

void Scenario::Validate() const {
  Prefixed("vehicle.", [&] { vehicle.Validate(); });
  Prefixed("model_error.", [&] { model_error.Validate(); });
  Prefixed("plant.thrusters.", [&] { plant.thrusters.Validate(); });
  Prefixed("plant.servo.", [&] { plant.servo.Validate(); });
  Prefixed("plant.disturbance.", [&] { plant.disturbance.Validate(); });
  detail::RequirePositive("control_period", controller.control_period);  // before the controller's checks use it
  Prefixed("controller.", [&] { controller.Validate(vehicle); });
  detail::RequireFinite("eta0", eta0);
  if (std::abs(eta0(kPitch)) >= kMaxPitch) detail::Fail("eta0", "|theta| must be < 85 deg");
  detail::RequireFinite("eta_d", eta_d);
  if (std::abs(eta_d(kPitch)) >= kMaxPitch) detail::Fail("eta_d", "|theta| must be < 85 deg (the Euler singularity)");
  Prefixed("simulation.", [&] { (void)CheckSimulationTiming(controller.control_period, simulation, false); });
  Prefixed("sensors.", [&] { sensors.Validate(); });
}

}  // namespace tturt
