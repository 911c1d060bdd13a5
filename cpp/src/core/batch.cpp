// The batched engine (tturt/batch.hpp). A lane set holds W runs of one plant kind; each
// control tick runs every lane's RunLane::Tick (scalar: controller, noise, metrics),
// then the tick's RK4 steps for all lanes at once on packs of W doubles (GCC/clang
// vector extensions), then each lane's EndTick. The per-step inputs that branch (the
// servo moving or at rest, the paper's x-y restriction) are each lane's own, through the
// Plant's own pieces (Plant::Prepare, the stage wrenches or the servo's stage angles); the arithmetic
// is plant_step.hpp's, the scalar plant's, so that a lane is Simulate to the bit.
//
// The widest instruction set is chosen at run time: the step kernels are compiled three
// times, for the portable baseline and with the target attributes "avx2" and "avx512f",
// never with FMA (a fused multiply-add rounds once where the scalar plant rounds twice).
// The packs' helpers are always inlined into the step kernels: no pack crosses a call
// (the core builds with -Wno-psabi for GCC's note on passing one).

#include "tturt/batch.hpp"

#include <map>
#include <memory>
#include <tuple>

#include "isa.hpp"
#include "packs.hpp"
#include "plant_step.hpp"
#include "run_lane.hpp"
#include "validate.hpp"

namespace tturt {

namespace {

using detail::RunLane;

// What groups runs into one lane set: the plant's kind, fixed at compile time in the step
// kernels, and the RK4 step.
using Kind = std::tuple<bool, bool, bool, std::int64_t, double>;  // lag, CG offset, current, substeps, h

// A lane's per-tick and per-step bookkeeping beside the packs.
struct LaneSlot {
  std::unique_ptr<RunLane> run;
  std::size_t index = 0;  // of the run in the batch
  Plant::Command command{};
  bool moving_phase = true;  // unlagged: the servo may still be moving this tick
  double x_held = 0.0, y_held = 0.0;
};

// The W lanes' packs: what the step kernel reads and writes.
template <int W>
struct Packs {
  using V = typename PackOf<W>::V;
  detail::RateTerms<V> terms;
  detail::LagTerms<V> lag;
  V x[12], thrust[4];
  V alpha[3];   // lagged: the servo's angle at t, t + h/2, t + h
  V width, length;  // m, B's arms
  V b[3][24];   // lagged: B at the three angles (column-major, as Eigen's)
  bool b_stale = true;  // an angle changed since b was formed
  V tau[3][6];  // unlagged: the wrench at t, t + h/2, t + h
};

// Sets lane l of the packs to an idle lane's values: zero state under zero wrench with
// unit masses, so that it computes zeros (no NaN, no denormal).
template <int W>
void Idle(Packs<W>& p, int l) {
  SetIdleTerms(p.terms, l);
  for (int i = 0; i < 6; ++i) {
    p.lag.wrench[i][l] = 0.0;
    for (int s = 0; s < 3; ++s) p.tau[s][i][l] = 0.0;
  }
  for (int i = 0; i < 12; ++i) p.x[i][l] = 0.0;
  for (int j = 0; j < 4; ++j) {
    p.thrust[j][l] = p.lag.f_cmd[j][l] = 0.0;
    p.lag.works[j][l] = 0;
  }
  for (int s = 0; s < 3; ++s) p.alpha[s][l] = 0.0;
  p.width[l] = p.length[l] = 0.0;
  p.b_stale = true;
  p.lag.time_constant[l] = 1.0;
}

// Lane l's constants of its run: the rates' terms, the failures, the wrench, the lag.
template <int W>
void LoadRun(Packs<W>& p, int l, const RunLane& run) {
  const PlantParams& pp = run.plant().params();
  double weight_cg[3];
  SetLaneTerms(p.terms, l, detail::RateTermsOf(pp.vehicle, run.current(), weight_cg));
  for (int i = 0; i < 6; ++i) p.lag.wrench[i][l] = run.wrench()(i);
  for (int j = 0; j < 4; ++j) p.lag.works[j][l] = pp.thrusters.failed[static_cast<std::size_t>(j)] ? 0 : -1;
  p.lag.time_constant[l] = pp.thrusters.time_constant;
  p.width[l] = pp.vehicle.width;
  p.length[l] = pp.vehicle.length;
  p.b_stale = true;
}

// The per-step inputs of every busy lane for the step at its time: the servo's stage
// angles (lagged; B is formed on the packs when one changed) or the stage wrenches
// (unlagged), and the paper's restriction's holds.
template <int W, bool kLag>
TTURT_ALWAYS_INLINE void StageInputs(Packs<W>& p, LaneSlot* slots, std::int64_t j) {
  for (int l = 0; l < W; ++l) {
    LaneSlot& s = slots[l];
    if (!s.run) continue;
    RunLane& run = *s.run;
    const double h = run.h();
    const double t = static_cast<double>(run.first_step() + j) * h;
    if (s.command.restricted) {
      s.x_held = p.x[kX][l];
      s.y_held = p.x[kY][l];
      p.x[6][l] = p.x[7][l] = 0.0;
    }
    if constexpr (kLag) {
      double alpha[3];
      run.plant().StageAngles(run.state(), t, h, alpha);
      for (int stage = 0; stage < 3; ++stage) {
        if (alpha[stage] != p.alpha[stage][l]) {
          p.alpha[stage][l] = alpha[stage];
          p.b_stale = true;
        }
      }
    } else if (s.moving_phase) {  // at rest the wrenches stay: t only grows
      Vector6 tau[3];
      s.moving_phase = run.plant().StageWrenches(run.state(), s.command, run.wrench(), t, h, tau);
      for (int stage = 0; stage < 3; ++stage)
        for (int i = 0; i < 6; ++i) p.tau[stage][i][l] = tau[stage](i);
    }
  }
}

template <int W>
TTURT_ALWAYS_INLINE void Unrestrict(Packs<W>& p, const LaneSlot* slots) {
  for (int l = 0; l < W; ++l) {
    const LaneSlot& s = slots[l];
    if (!s.run || !s.command.restricted) continue;
    p.x[kX][l] = s.x_held;
    p.x[kY][l] = s.y_held;
    p.x[6][l] = p.x[7][l] = 0.0;
  }
}

// The tick's RK4 steps of every lane: the kernel every instruction set compiles.
template <int W, bool kLag, bool kCg, bool kCurrent>
TTURT_ALWAYS_INLINE void StepsOf(Packs<W>& p, LaneSlot* slots, std::int64_t substeps, double h) {
  for (std::int64_t j = 0; j < substeps; ++j) {
    StageInputs<W, kLag>(p, slots, j);
    if constexpr (kLag) {
      if (p.b_stale) {  // B as the scalar plant forms it (ThrustEntries), from the angles
        for (int stage = 0; stage < 3; ++stage) detail::ThrustEntries(p.alpha[stage], p.width, p.length, p.b[stage]);
        p.b_stale = false;
      }
      detail::Rk4StepLagged<kCg, kCurrent>(p.terms, p.lag, p.b[0], p.b[1], p.b[2], h, p.x, p.thrust);
    } else {
      detail::Rk4Step<kCg, kCurrent>(p.terms, p.tau[0], p.tau[1], p.tau[2], h, p.x);
    }
    Unrestrict<W>(p, slots);
  }
}

template <int W>
using StepsFn = void (*)(Packs<W>&, LaneSlot*, std::int64_t, double);

// One function per plant kind and instruction set; the kernel is inlined into each, so
// that it is compiled for that set.
#define TTURT_BATCH_STEPS(NAME, ATTRIBUTE)                                                    \
  template <int W, bool kLag, bool kCg, bool kCurrent>                                      \
  ATTRIBUTE void NAME(Packs<W>& p, LaneSlot* slots, std::int64_t substeps, double h) {      \
    StepsOf<W, kLag, kCg, kCurrent>(p, slots, substeps, h);                                 \
  }                                                                                         \
  template <int W>                                                                          \
  StepsFn<W> NAME##For(bool lag, bool cg, bool current) {                                   \
    if (lag) {                                                                              \
      if (cg) return current ? NAME<W, true, true, true> : NAME<W, true, true, false>;      \
      return current ? NAME<W, true, false, true> : NAME<W, true, false, false>;            \
    }                                                                                       \
    if (cg) return current ? NAME<W, false, true, true> : NAME<W, false, true, false>;      \
    return current ? NAME<W, false, false, true> : NAME<W, false, false, false>;            \
  }

#ifdef TTURT_PACKS_X86
TTURT_BATCH_STEPS(StepsAvx512, TTURT_TARGET_AVX512)
TTURT_BATCH_STEPS(StepsAvx2, TTURT_TARGET_AVX2)
#endif
TTURT_BATCH_STEPS(StepsBase, )

using detail::DetectIsa;
using detail::Isa;

template <int W>
StepsFn<W> KernelFor(Isa isa, bool lag, bool cg, bool current) {
#ifdef TTURT_PACKS_X86
  if (isa == Isa::kAvx512) return StepsAvx512For<W>(lag, cg, current);
  if (isa == Isa::kAvx2) return StepsAvx2For<W>(lag, cg, current);
#endif
  (void)isa;
  return StepsBaseFor<W>(lag, cg, current);
}

// Runs the runs `order` (indices into runs, all of one kind) W at a time into logs.
template <int W>
void RunLaneSet(const std::vector<BatchRun>& runs, const std::vector<std::size_t>& order, const Kind& kind,
                std::vector<SimulationLog>& logs, const std::function<void()>& finished) {
  const auto [lag, cg, current, substeps, h] = kind;
  const StepsFn<W> steps = KernelFor<W>(DetectIsa(), lag, cg, current);
  Packs<W> p;
  LaneSlot slots[W];
  std::size_t next = 0;  // of order
  const auto fill = [&](int l) {
    if (next == order.size()) {
      slots[l].run.reset();
      Idle(p, l);
      return;
    }
    const std::size_t i = order[next++];
    const BatchRun& r = runs[i];
    slots[l] = LaneSlot{};
    slots[l].run = std::make_unique<RunLane>(*r.plant, *r.controller, r.eta0, r.eta_d, *r.sim);
    slots[l].index = i;
    LoadRun(p, l, *slots[l].run);
  };
  int busy = 0;
  for (int l = 0; l < W; ++l) {
    fill(l);
    if (slots[l].run) ++busy;
  }
  while (busy > 0) {
    for (int l = 0; l < W; ++l) {
      LaneSlot& s = slots[l];
      if (!s.run) continue;
      RunLane& run = *s.run;
      run.Tick();
      s.command = run.plant().Prepare(run.state(), run.thrust_command());
      s.moving_phase = true;
      const PlantState& st = run.state();
      for (int i = 0; i < 6; ++i) {
        p.x[i][l] = st.eta(i);
        p.x[6 + i][l] = st.nu(i);
      }
      for (int j = 0; j < 4; ++j) {
        p.thrust[j][l] = st.thrust(j);
        p.lag.f_cmd[j][l] = s.command.f_cmd(j);
      }
      if (current)
        for (int i = 0; i < 3; ++i) p.terms.current[i][l] = run.current()(i);
    }
    steps(p, slots, substeps, h);
    for (int l = 0; l < W; ++l) {
      LaneSlot& s = slots[l];
      if (!s.run) continue;
      RunLane& run = *s.run;
      PlantState& st = run.state();
      for (int i = 0; i < 6; ++i) {
        st.eta(i) = p.x[i][l];
        st.nu(i) = p.x[6 + i][l];
      }
      if (lag) {
        for (int j = 0; j < 4; ++j) st.thrust(j) = p.thrust[j][l];
      } else {
        st.thrust = s.command.f_cmd;
      }
      run.EndTick();
      if (run.done()) {
        logs[s.index] = run.Finish();
        finished();
        fill(l);
        if (!slots[l].run) --busy;
      }
    }
  }
}

}  // namespace

std::string BatchInstructionSet() { return detail::IsaName(DetectIsa()); }

int WidestBatchLanes() {
  switch (DetectIsa()) {
    case Isa::kAvx512: return 8;
    case Isa::kAvx2: return 4;
    case Isa::kBase: break;
  }
  return 2;
}

std::vector<SimulationLog> SimulateBatch(const std::vector<BatchRun>& runs, int lanes,
                                         const SimulationProgress& progress) {
  if (lanes == 0) lanes = WidestBatchLanes();
  if (lanes != 1 && lanes != 2 && lanes != 4 && lanes != 8)
    detail::Fail("lanes", "must be 1, 2, 4 or 8 (0: the widest this CPU has), got " + std::to_string(lanes));
  std::map<Kind, std::vector<std::size_t>> kinds;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const BatchRun& r = runs[i];
    const std::string field = "runs[" + std::to_string(i) + "]";
    if (!r.plant || !r.controller || !r.sim) detail::Fail(field, "has no plant, controller or simulation");
    detail::Prefixed(field + ": ", [&] { RunLane::Check(*r.plant, *r.controller, r.eta0, r.eta_d, *r.sim); });
    const Plant plant(*r.plant);
    const double dt = r.controller->params().control_period;
    const std::int64_t substeps = WholeTicks("step (control_period / step)", dt, r.sim->step);
    kinds[Kind{plant.lagged(), plant.has_cg_offset(), plant.has_current(), substeps,
               dt / static_cast<double>(substeps)}]
        .push_back(i);
  }
  std::vector<SimulationLog> logs(runs.size());
  std::int64_t done = 0;
  const auto total = static_cast<std::int64_t>(runs.size());
  const std::function<void()> finished = [&] {
    ++done;
    if (progress && !progress(done, total)) throw SimulationCancelled();
  };
  for (const auto& [kind, order] : kinds) {
    if (lanes == 1) {  // the scalar engine
      for (const std::size_t i : order) {
        const BatchRun& r = runs[i];
        logs[i] = Simulate(*r.plant, *r.controller, r.eta0, r.eta_d, *r.sim);
        finished();
      }
    } else if (lanes == 2) {
      RunLaneSet<2>(runs, order, kind, logs, finished);
    } else if (lanes == 4) {
      RunLaneSet<4>(runs, order, kind, logs, finished);
    } else {
      RunLaneSet<8>(runs, order, kind, logs, finished);
    }
  }
  return logs;
}

}  // namespace tturt
