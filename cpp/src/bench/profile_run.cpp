// tturt-profile-run SCENARIO.yaml [RUNS [LANES]]: runs a scenario file's closed loop RUNS
// times (default 20), metrics only, and prints the best wall time and the RK4 steps per
// second, the rollouts' counted. With LANES (1, 2, 4, 8; 0 the widest) the RUNS copies go
// through the batched engine (SimulateBatch) at once, and the total time is printed. A native target for perf: the wheel's _core is stripped, so a
// profile of tturt.simulate cannot name the core's functions. Vehicle build only; not
// installed.
//
//   tturt.RunSpec(..., water="realistic").save("run.yaml")   (docs/speed.md), then
//   perf record -F 4000 build-vehicle/cpp/src/bench/tturt-profile-run run.yaml 30
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>

#include "tturt/batch.hpp"
#include "tturt/controller.hpp"
#include "tturt/scenario.hpp"
#include "tturt/simulator.hpp"
#include "tturt/yaml_io.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 4) {
    std::fprintf(stderr, "usage: tturt-profile-run SCENARIO.yaml [RUNS [LANES]]\n");
    return 2;
  }
  try {
    const std::string path = argv[1];
    long runs = 20;
    if (argc >= 3) {
      char* end = nullptr;
      runs = std::strtol(argv[2], &end, 10);
      if (end == argv[2] || *end != '\0' || runs < 1 || runs > 100000)
        throw std::invalid_argument(std::string("RUNS: must be a whole number in 1..100000, got '") + argv[2] + "'");
    }
    long lanes = -1;  // Simulate run by run
    if (argc == 4) {
      char* end = nullptr;
      lanes = std::strtol(argv[3], &end, 10);
      if (end == argv[3] || *end != '\0' || !(lanes == 0 || lanes == 1 || lanes == 2 || lanes == 4 || lanes == 8))
        throw std::invalid_argument(std::string("LANES: must be 0, 1, 2, 4 or 8, got '") + argv[3] + "'");
    }
    auto sc = tturt::LoadValidatedFile<tturt::Scenario>(path);
    sc.simulation.record_every = 0;  // metrics only, as studies and the benchmark run
    const tturt::SwitchingController controller(sc.controller, sc.vehicle);
    const tturt::PlantParams plant = sc.Plant();
    if (lanes >= 0) {
      const std::vector<tturt::BatchRun> batch(static_cast<std::size_t>(runs),
                                               tturt::BatchRun{&plant, &controller, sc.eta0, sc.eta_d, &sc.simulation});
      const auto start = std::chrono::steady_clock::now();
      const std::vector<tturt::SimulationLog> logs = tturt::SimulateBatch(batch, static_cast<int>(lanes));
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::int64_t total = 0;
      for (const auto& log : logs) total += log.rk4_steps + log.rollout_steps;
      std::printf("batch of %ld runs on %s: %.3f ms, %lld RK4 steps (rollouts' included), %.3f M steps/s\n", runs,
                  tturt::BatchInstructionSet().c_str(), wall * 1e3, static_cast<long long>(total),
                  static_cast<double>(total) / wall / 1e6);
      return 0;
    }
    double best = std::numeric_limits<double>::infinity();
    std::int64_t steps = 0;
    for (long r = 0; r < runs; ++r) {
      const auto start = std::chrono::steady_clock::now();
      const tturt::SimulationLog log = tturt::Simulate(plant, controller, sc.eta0, sc.eta_d, sc.simulation);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      steps = log.rk4_steps + log.rollout_steps;
    }
    std::printf("best %.3f ms a run, %lld RK4 steps (rollouts' included), %.3f M steps/s\n", best * 1e3,
                static_cast<long long>(steps), static_cast<double>(steps) / best / 1e6);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tturt-profile-run: %s\n", e.what());
    return 2;
  }
}
