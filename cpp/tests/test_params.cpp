// Parameter files: YAML round trips of the parameter structs and strict reading.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "test_util.hpp"
#include "tturt/scenario.hpp"
#include "tturt/yaml_io.hpp"

namespace tturt {
namespace {

using test::V6;

const std::string kVehicles = TTURT_SOURCE_DIR "/data/vehicles";

// The message of the ParamError `f` throws ("" when it throws none).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(Yaml, AScenarioSurvivesARoundTripBitForBit) {
  Scenario s;
  s.vehicle.mass(2) = 1.0 / 3.0;
  s.vehicle.cg_offset = Vector3(0.0, 0.1 + 0.2, 1e-300);
  s.model_error.damping(5) = 1.25;
  s.plant.thrusters.max_thrust = 42.5;
  s.plant.thrusters.failed = {{false, false, true, false}};
  s.plant.servo.tilt_duration = 1.2;
  s.controller.law = ControlLaw::kPD;
  s.controller.switching_function = SwitchingFunction::kSaturation;
  s.controller.gains.kp(4) = 123.456789012345;
  s.controller.policy.kind = SwitchingPolicy::kPredictive;
  s.controller.policy.horizon = 2.5;
  s.controller.max_thrust = std::numeric_limits<double>::infinity();
  s.eta0 = V6(0.3, -0.3, 0.0, 30 * kDegree, -30 * kDegree, 30 * kDegree);
  s.simulation.t_end = 12.0;
  s.simulation.noise.seed = 18446744073709551615ull;
  s.sensors.faults.burst_length = 7;

  const std::string text = DumpYaml(s, "a test scenario");
  const Scenario back = LoadYaml<Scenario>(text);
  EXPECT_EQ(back.vehicle.mass, s.vehicle.mass);
  EXPECT_EQ(back.vehicle.cg_offset, s.vehicle.cg_offset);
  EXPECT_EQ(back.model_error.damping, s.model_error.damping);
  EXPECT_EQ(back.plant.thrusters.max_thrust, 42.5);
  EXPECT_EQ(back.plant.thrusters.failed, s.plant.thrusters.failed);
  EXPECT_EQ(back.plant.servo.tilt_duration, 1.2);
  EXPECT_EQ(back.controller.law, ControlLaw::kPD);
  EXPECT_EQ(back.controller.switching_function, SwitchingFunction::kSaturation);
  EXPECT_EQ(back.controller.gains.kp, s.controller.gains.kp);
  EXPECT_EQ(back.controller.policy.kind, SwitchingPolicy::kPredictive);
  EXPECT_EQ(back.controller.policy.horizon, 2.5);
  EXPECT_EQ(back.controller.max_thrust, std::numeric_limits<double>::infinity());
  EXPECT_EQ(back.eta0, s.eta0);
  EXPECT_EQ(back.simulation.t_end, 12.0);
  EXPECT_EQ(back.simulation.noise.seed, s.simulation.noise.seed);
  EXPECT_EQ(back.sensors.faults.burst_length, 7);
  EXPECT_EQ(DumpYaml(back, "a test scenario"), text);  // and writes the same text again
  EXPECT_NE(text.find("# a test scenario"), std::string::npos);
}

TEST(Yaml, FieldsLeftOutKeepTheirDefaults) {
  const VehicleParams v = LoadYaml<VehicleParams>("width: 0.5\n");
  EXPECT_EQ(v.width, 0.5);
  EXPECT_EQ(v.length, VehicleParams{}.length);
  EXPECT_EQ(v.mass, VehicleParams{}.mass);
}

TEST(Yaml, MistakesAreRefusedNamingTheLineAndField) {
  const std::string unknown = ErrorOf([] { LoadYaml<VehicleParams>("width: 0.5\nlenght: 0.7\n", "v.yaml"); });
  EXPECT_NE(unknown.find("v.yaml:2"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("lenght"), std::string::npos) << unknown;
  const std::string degrees = ErrorOf([] { LoadYaml<Scenario>("eta0: [0, 0, 0, 30, 0, 0]\n", "s.yaml"); });
  EXPECT_NE(degrees.find("eta0"), std::string::npos) << degrees;
  EXPECT_NE(degrees.find("radians"), std::string::npos) << degrees;
  EXPECT_NE(ErrorOf([] { LoadYaml<VehicleParams>("width: wide\n"); }).find("width"), std::string::npos);
  EXPECT_NE(ErrorOf([] { LoadYaml<VehicleParams>("width: 0.5\nwidth: 0.6\n"); }), "");   // duplicate key
  EXPECT_NE(ErrorOf([] { LoadYaml<VehicleParams>("mass: [1, 2, 3]\n"); }).find("mass"), std::string::npos);
  EXPECT_NE(ErrorOf([] { LoadYaml<Scenario>("controller: {law: pid}\n"); }).find("controller.law"), std::string::npos);
}

TEST(Yaml, ShippedVehiclesAreFoundByName) {
  VehicleParams v;
  yaml_io::ReadFile(kVehicles + "/tturt-long.yaml", [&](Archive* a) { v.Serialize(a); });
  EXPECT_EQ(v.width, 0.36);
  EXPECT_EQ(v.length, 0.9);
  EXPECT_NO_THROW(v.Validate());
  // `vehicle: tturt-long` in a scenario names the shipped file.
  const Scenario s = LoadYaml<Scenario>("vehicle: tturt-long\n", "<scenario>", Scenario{}, ReadOptions{{kVehicles}});
  EXPECT_EQ(s.vehicle.length, 0.9);
  const std::string missing = ErrorOf([] { LoadYaml<Scenario>("vehicle: tturt-short\n", "<s>", Scenario{}, ReadOptions{{kVehicles}}); });
  EXPECT_NE(missing.find("tturt-long"), std::string::npos) << missing;  // lists the shipped ones
  // The paper's vehicle file holds the defaults.
  VehicleParams paper;
  yaml_io::ReadFile(kVehicles + "/tturt.yaml", [&](Archive* a) { paper.Serialize(a); });
  EXPECT_EQ(paper.mass, VehicleParams{}.mass);
  EXPECT_EQ(paper.width, VehicleParams{}.width);
}

}  // namespace
}  // namespace tturt
