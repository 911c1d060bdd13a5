// The batched engine: many closed-loop runs advanced together, one per SIMD lane. Each
// lane runs Simulate's per-tick logic (controller, noise, metrics, record) and the
// plant's RK4 arithmetic on a pack of lanes, so that every run's log is Simulate's to
// the bit (docs/speed.md, "The batched engine").
#pragma once

#include <string>
#include <vector>

#include "tturt/simulator.hpp"

namespace tturt {

/// One run of a batch: Simulate's arguments. The pointers must outlive SimulateBatch.
struct BatchRun {
  const PlantParams* plant = nullptr;
  const SwitchingController* controller = nullptr;
  Vector6 eta0 = Vector6::Zero();
  Vector6 eta_d = Vector6::Zero();
  const SimulationParams* sim = nullptr;
};

/// The instruction set the batched engine uses on this CPU: "avx512f", "avx2" or "sse2"
/// (the portable build's baseline), chosen at run time; the environment variable
/// TTURT_MAX_ISA (one of those names) caps it, so that a narrower kernel can be checked on
/// a wider CPU (std::invalid_argument for any other value).
std::string BatchInstructionSet();
/// The lanes of the widest pack of that instruction set: 8, 4 or 2.
int WidestBatchLanes();

/// Runs every run, `lanes` at a time (1, 2, 4 or 8; 0: WidestBatchLanes()), and returns
/// their logs in order, each identical to Simulate's of the same arguments. Runs whose
/// plants differ in kind (thrust lag or not, CG offset or not, current or not, RK4 step)
/// go into separate lane sets; a lane whose run ends takes the next run at once. 1 lane
/// is Simulate run by run. progress(done, total) is told the runs finished as each one
/// ends; returning false stops the batch (SimulationCancelled). Throws
/// std::invalid_argument naming the run ("runs[3]: eta0: ...") before running any, or
/// for a bad `lanes`.
std::vector<SimulationLog> SimulateBatch(const std::vector<BatchRun>& runs, int lanes = 0,
                                         const SimulationProgress& progress = {});

}  // namespace tturt
