#!/usr/bin/env python3
"""Performance report of the tturt simulator against its targets.

Measures, in one run:
  1. RK4 steps per second of the C++ closed-loop simulator on one core
     (tturt.simulate, paper scenario, PD-SMC, T_tilt = 0.6 s, 60 s simulated, best of
     --repeats), divided by those of the bare scalar RK4 of the same plant
     (tturt._core.bare_rk4: diagonal M, Fossen's C(nu), quadratic D, J(eta), a
     zero-order-held force, no servo, controller or record), the two timed in turns in
     this run; and, for information, the plant stepped alone through the Python
     bindings (dominated by per-call overhead, so no target);
  2. RK4 steps per second of the tests' pure-NumPy reference model
     (tests/reference_model.py, same arguments, a short t_end) and the C++/NumPy ratio;
  3. wall time of the paper's sweep (PD and PD-SMC with the paper's rule, its five tilt
     durations: 10 runs of 60 s simulated), with workers=2 and workers=1, best of
     --sweep-repeats, and of the default sweep (four variants, nine durations);
  4. the switching policies' cost: one 60 s run per policy, and one predictive
     evaluation (both rollouts) as run inside a control tick, per tilt duration; and one
     planning tick of the real-water-tilt-control preset's servo planner (seven
     candidates), within the daemon's 10 ms period at 100 Hz.

Each figure is printed against its target. This is a report, not a test: the exit
status is 0 whatever the figures are. --json FILE also writes them as JSON.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import measured  # noqa: E402 (tools/measured.py, beside this script)
import tturt

# The independent NumPy reference model lives with the tests.
TESTS_DIR = Path(__file__).resolve().parent.parent / "tests"
sys.path.insert(0, str(TESTS_DIR))
import reference_model  # noqa: E402

TARGET_CPP_STEPS_PER_S = 2_000_000
TARGET_RATIO_VS_BARE = 0.8
TARGET_RATIO_VS_NUMPY = 500.0
TARGET_SWEEP_WALL_S = 2.0
TARGET_BATCH_VS_BARE = 1.6

CONTROLLER = "pdsmc"
TILT_DURATION = 0.6
T_END = 60.0


def best_of(repeats: int, fn):
    """(best wall time in s, last return value) over `repeats` calls of fn()."""
    best, value = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - start)
    return best, value


# The bare loop's input: the paper's start at rest under the held force B(0) f of a
# typical thrust command, in segments of 1 s (1000 steps) from that start: within a
# segment the Euler angles stay within +-0.62 rad, the closed loop's range (sin/cos cost
# depends on the argument's size; left to run, the open-loop yaw drifts to -6 rad).
BARE_THRUST = (10.0, -5.0, 8.0, -3.0)
BARE_SEGMENT_STEPS = 1000


def bench_cpp(repeats: int) -> dict:
    """tturt.simulate of the paper's scenario and the bare RK4 of as many steps, timed
    in turns (best of `repeats` each), and the ratio of their steps/s."""
    scenario = tturt.SCENARIOS["simulation"]

    def run():
        return tturt.simulate(scenario.eta0, scenario.eta_d, controller=CONTROLLER,
                              tilt_duration=TILT_DURATION, t_end=T_END, **scenario.options)

    result = run()  # warm-up (page faults, caches)
    steps = result.rk4_steps
    segments = max(1, round(steps / BARE_SEGMENT_STEPS))
    bare_steps = segments * BARE_SEGMENT_STEPS
    eta0, nu0 = np.asarray(scenario.eta0, dtype=float), np.zeros(6)
    tau = tturt._core.thrust_matrix(0.0) @ np.asarray(BARE_THRUST)

    def bare():
        return tturt._core.bare_rk4(BARE_SEGMENT_STEPS, eta0, nu0, tau, 0.001, segments)

    bare()
    wall = bare_wall = float("inf")
    for _ in range(repeats):  # in turns: a slow spell of the machine hits both
        wall = min(wall, best_of(1, run)[0])
        bare_wall = min(bare_wall, best_of(1, bare)[0])
    steps_per_s = steps / wall
    bare_steps_per_s = bare_steps / bare_wall
    return {"t_end_s": T_END, "rk4_steps": steps, "best_wall_s": wall, "steps_per_s": steps_per_s,
            "diverged": result.diverged, "converged": result.converged,
            "bare_rk4": {"rk4_steps": bare_steps, "segment_steps": BARE_SEGMENT_STEPS, "best_wall_s": bare_wall,
                         "steps_per_s": bare_steps_per_s},
            "ratio_vs_bare": steps_per_s / bare_steps_per_s}


#: The real-water run of the benchmark: the paper's scenario in the conditions that this
#: seed draws (tturt.model.water: 60 N thrusters with a 0.15 s lag, a current, a CG
#: offset, sensor noise, model error).
REAL_WATER_SEED = 3


def bench_real_water(repeats: int) -> dict:
    """tturt.simulate in realistic water (the paper's rule and the predictive policy, its
    rollouts' steps counted) against the bare RK4 with the same terms (_core.bare_rk4_real:
    the lag, the current, the CG offset, twelve normal draws a control tick), timed in turns."""
    from tturt.model.water import WATERS

    scenario = tturt.SCENARIOS["simulation"]
    drawn = WATERS["realistic"].conditions(REAL_WATER_SEED)
    vehicle = tturt._core.VehicleParams()
    out = {"seed": REAL_WATER_SEED, "conditions": {k: np.asarray(v).tolist() for k, v in drawn.items()}}

    def run(policy):
        return tturt.simulate(scenario.eta0, scenario.eta_d, controller=CONTROLLER, tilt_duration=TILT_DURATION,
                              t_end=T_END, switching_policy=policy, record_every=0, **drawn)

    # The predictive policy's rollouts are RK4 steps too (of the controller's model, each
    # with a step of the rollout's own controller): counted with the plant's.
    runs = {policy: run(policy) for policy in ("paper", "predictive")}
    steps = {policy: r.rk4_steps + r.rollout_steps for policy, r in runs.items()}
    segments = max(1, round(steps["paper"] / BARE_SEGMENT_STEPS))
    terms = dict(eta0=np.asarray(scenario.eta0, dtype=float), nu0=np.zeros(6), thrust0=np.zeros(4),
                 b=tturt._core.thrust_matrix(0.0), f_cmd=np.asarray(BARE_THRUST),
                 time_constant=drawn["thrust_time_constant"], current=np.asarray(drawn["current"], dtype=float),
                 cg_offset=np.asarray(drawn["cg_offset"], dtype=float), weight=vehicle.dry_mass * vehicle.gravity,
                 noise_every=10, seed=1, repeats=segments)

    def bare():
        return tturt._core.bare_rk4_real(BARE_SEGMENT_STEPS, **terms)

    bare()
    bare_wall, walls = float("inf"), {"paper": float("inf"), "predictive": float("inf")}
    for _ in range(repeats):
        for policy in walls:
            walls[policy] = min(walls[policy], best_of(1, lambda: run(policy))[0])
        bare_wall = min(bare_wall, best_of(1, bare)[0])
    bare_rate = segments * BARE_SEGMENT_STEPS / bare_wall
    for policy, wall in walls.items():
        rate = steps[policy] / wall
        out[policy] = {"best_wall_s": wall, "rk4_steps": steps[policy], "steps_per_s": rate,
                       "ratio_vs_bare": rate / bare_rate}
    out["bare_rk4_real"] = {"steps_per_s": bare_rate, "best_wall_s": bare_wall}
    return out


def bench_plant_via_python(steps: int, repeats: int) -> dict:
    """The plant alone, one Python call per RK4 step: measures the bindings more than
    the plant. Servo at rest (horizontal), a constant thrust command."""
    scenario = tturt.SCENARIOS["simulation"]
    plant = tturt.Plant(tturt.PlantParams())
    f_cmd = np.array([10.0, -5.0, 8.0, -3.0])
    h = 0.001

    def run():
        state = tturt.PlantState()
        state.eta = np.asarray(scenario.eta0, dtype=float)
        step = plant.step
        for j in range(steps):
            step(state, f_cmd, j * h, h)
        return state

    wall, _ = best_of(repeats, run)
    return {"rk4_steps": steps, "best_wall_s": wall, "steps_per_s": steps / wall}


def bench_numpy(t_end: float, repeats: int) -> dict:
    scenario = tturt.SCENARIOS["simulation"]
    control_period, step = 0.01, 0.001
    steps = round(t_end / control_period) * round(control_period / step)

    def run():
        return reference_model.simulate_reference(
            scenario.eta0, scenario.eta_d, controller=CONTROLLER, tilt_duration=TILT_DURATION,
            t_end=t_end, control_period=control_period, step=step)

    wall, _ = best_of(repeats, run)
    return {"t_end_s": t_end, "rk4_steps": steps, "best_wall_s": wall, "steps_per_s": steps / wall}


def bench_policies(repeats: int) -> list:
    scenario = tturt.SCENARIOS["simulation"]
    rows = []
    for tilt in (0.6, 1.5, 3.0):
        run_ms = {}
        for policy in tturt.model.names.SWITCHING_POLICIES:
            wall, _ = best_of(repeats, lambda: tturt.simulate(scenario.eta0, scenario.eta_d, tilt_duration=tilt,
                                                              switching_policy=policy))
            run_ms[policy] = wall * 1e3
        # One inline evaluation: a state where the rate gate proposes a switch.
        params = tturt.ControllerParams()
        params.policy = tturt.model.names.make_policy("predictive", None)
        params.tilt_duration = tilt
        controller = tturt.SwitchingController(params, tturt.VehicleParams())
        eta, zero = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0]), np.zeros(6)

        def evaluate(n=20):
            for _ in range(n):
                state = tturt.ControllerState()
                controller.step(state, 0, eta, zero, zero, 0.0)
            assert state.evaluations == 1
        wall, _ = best_of(repeats, evaluate)
        rows.append({"tilt_duration": tilt, "run_ms": run_ms, "evaluation_ms": wall / 20 * 1e3})
    return rows


PLANNER_TILT_DURATIONS = (2.5, 3.0, 4.0)  # the servo planner plans from 2.5 s tilts on


def bench_planner(repeats: int) -> list:
    """The median over 10 x repeats ticks of one planning tick of the tilt-control preset:
    the servo at rest, the vehicle off its set point, the plan due at tick 0."""
    eta, eta_d, zero = np.array([0.3, -0.3, 0.0, 0.2, -0.2, 0.4]), np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0]), np.zeros(6)
    rows = []
    for tilt in PLANNER_TILT_DURATIONS:
        controller = tturt.run.simulation.prepare(eta0=list(eta), eta_d=list(eta_d), preset="real-water-tilt-control",
                                                  tilt_duration=tilt, record_every=0).core_args[1]
        walls = []
        for _ in range(10 * repeats):
            state = tturt.ControllerState()
            start = time.perf_counter()
            controller.step(state, 0, eta, zero, eta_d, 0.0)
            walls.append(time.perf_counter() - start)
            if state.evaluations != 1:
                raise RuntimeError(f"T_tilt {tilt:g} s: the tick planned {state.evaluations} times, not once")
        rows.append({"tilt_duration": tilt, "planning_ms": float(np.median(walls)) * 1e3,
                     "rollout_ticks": state.rollout_ticks})
    return rows


def bench_batch(bare_steps_per_s: float, runs: int = 60) -> dict:
    """tturt.run_many with 2 workers over `runs` random starts (metrics only; best of 3),
    against the bare loop's single-core rate measured in the same run. Steps: the RK4
    steps the runs really took (a diverged run stops early)."""
    specs = [tturt.RunSpec(eta0=s, tilt_duration=0.6) for s in tturt.run.simulation.random_starts(runs, 3)]
    tturt.run_many(specs[:4], workers=2)  # warm
    wall, outcomes = best_of(3, lambda: tturt.run_many(specs, workers=2))
    steps = sum(round((o.metrics["diverged_at"] or o.spec.t_end) / o.spec.step) for o in outcomes)
    return {"runs": runs, "wall_s": wall, "steps_per_s": steps / wall,
            "ratio_vs_bare_single_core": steps / wall / bare_steps_per_s}


def bench_sweep(workers: int, repeats: int, **kwargs) -> dict:
    kwargs = kwargs or dict(controllers=["pd", "pdsmc"], tilt_durations=tturt.PAPER_TILT_DURATIONS)
    wall, results = best_of(repeats, lambda: tturt.sweep("simulation", workers=workers, **kwargs))
    steps = sum(r.result.rk4_steps for r in results)
    return {"workers": workers, "runs": len(results), "rk4_steps": steps, "best_wall_s": wall,
            "steps_per_s": steps / wall}


def verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5,
                        help="runs per single-simulation figure; the best is kept (default 5)")
    parser.add_argument("--sweep-repeats", type=int, default=3,
                        help="runs per sweep figure; the best is kept (default 3)")
    parser.add_argument("--numpy-t-end", type=float, default=2.0,
                        help="simulated seconds for the NumPy reference model (default 2)")
    parser.add_argument("--plant-steps", type=int, default=20000,
                        help="RK4 steps for the plant-through-Python figure (0 skips it)")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    parser.add_argument("--write-docs", action="store_true",
                        help="also write the table of docs/speed.md (docs/measured/speed.md)")
    args = parser.parse_args(argv)
    repeats = max(1, args.repeats)
    sweep_repeats = max(1, args.sweep_repeats)

    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count()
    print(f"tturt {tturt.__version__} ({tturt._core.__file__})")
    print(f"Python {platform.python_version()}, NumPy {np.__version__}, {platform.machine()}, "
          f"{cores} usable cores")
    print(f"scenario 'simulation', controller {CONTROLLER}, T_tilt {TILT_DURATION} s\n")

    report: dict = {"cores": cores, "targets": {
        "cpp_steps_per_s": TARGET_CPP_STEPS_PER_S, "ratio_vs_bare": TARGET_RATIO_VS_BARE,
        "ratio_vs_numpy": TARGET_RATIO_VS_NUMPY,
        "sweep_wall_s": TARGET_SWEEP_WALL_S}}

    cpp = bench_cpp(repeats)
    report["cpp_simulate"] = cpp
    ok = cpp["steps_per_s"] >= TARGET_CPP_STEPS_PER_S
    print(f"1. C++ closed loop, {T_END:g} s simulated, best of {repeats}:")
    print(f"   {cpp['rk4_steps']:,} RK4 steps in {cpp['best_wall_s'] * 1e3:.1f} ms = "
          f"{cpp['steps_per_s']:,.0f} steps/s   target >= {TARGET_CPP_STEPS_PER_S:,}  "
          f"[{verdict(ok)}]")
    bare = cpp["bare_rk4"]
    ok = cpp["ratio_vs_bare"] >= TARGET_RATIO_VS_BARE
    print(f"   bare scalar RK4 of the plant (held force, no servo/controller/record), timed in turns: "
          f"{bare['steps_per_s']:,.0f} steps/s")
    print(f"   tturt.simulate / bare RK4 = {cpp['ratio_vs_bare']:.2f}   target >= {TARGET_RATIO_VS_BARE:g}  "
          f"[{verdict(ok)}]")
    real = bench_real_water(repeats)
    report["real_water"] = real
    print(f"   realistic water (seed {real['seed']}: lag, current, CG, noise, model error), against the bare RK4 "
          f"with the same terms ({real['bare_rk4_real']['steps_per_s']:,.0f} steps/s):")
    for policy in ("paper", "predictive"):
        r = real[policy]
        ok = r["ratio_vs_bare"] >= TARGET_RATIO_VS_BARE
        print(f"   {policy}: {r['steps_per_s']:,.0f} steps/s ({r['best_wall_s'] * 1e3:.1f} ms a run) = "
              f"{r['ratio_vs_bare']:.2f}   target >= {TARGET_RATIO_VS_BARE:g}  [{verdict(ok)}]")
    if args.plant_steps > 0:
        plant = bench_plant_via_python(args.plant_steps, repeats)
        report["plant_via_python"] = plant
        print(f"   plant alone via Python calls (binding overhead dominates, no target): "
              f"{plant['steps_per_s']:,.0f} steps/s")

    ref = bench_numpy(args.numpy_t_end, repeats)
    report["numpy_reference"] = ref
    ratio = cpp["steps_per_s"] / ref["steps_per_s"]
    report["ratio_cpp_vs_numpy"] = ratio
    ok = ratio >= TARGET_RATIO_VS_NUMPY
    print(f"2. NumPy reference model, {args.numpy_t_end:g} s simulated, best of {repeats}:")
    print(f"   {ref['rk4_steps']:,} RK4 steps in {ref['best_wall_s']:.3f} s = "
          f"{ref['steps_per_s']:,.0f} steps/s")
    print(f"   C++ / NumPy = {ratio:,.0f}x   target >= {TARGET_RATIO_VS_NUMPY:,.0f}x  [{verdict(ok)}]")

    print(f"3. The paper's sweep (PD, PD-SMC; 0.3-1.5 s), best of {sweep_repeats}:")
    report["sweep"] = []
    for workers in (2, 1):
        sw = bench_sweep(workers, sweep_repeats)
        report["sweep"].append(sw)
        ok = sw["best_wall_s"] < TARGET_SWEEP_WALL_S
        print(f"   workers={workers}: {sw['runs']} runs, {sw['rk4_steps']:,} RK4 steps in "
              f"{sw['best_wall_s']:.3f} s wall ({sw['steps_per_s']:,.0f} steps/s)   "
              f"target < {TARGET_SWEEP_WALL_S:g} s  [{verdict(ok)}]")
    if cores < 2:
        print("   (only one usable core: workers=2 cannot run in parallel here)")
    sw = bench_sweep(2, 1, variants=None)
    report["default_sweep"] = sw
    print(f"   default sweep (4 variants x 9 durations, workers=2): {sw['runs']} runs in {sw['best_wall_s']:.2f} s wall")

    batch = bench_batch(cpp["bare_rk4"]["steps_per_s"])
    report["run_many"] = batch
    ok = batch["ratio_vs_bare_single_core"] >= TARGET_BATCH_VS_BARE
    print(f"   run_many, 2 workers, {batch['runs']} metrics-only runs of 60 s: {batch['steps_per_s']:,.0f} steps/s "
          f"= {batch['ratio_vs_bare_single_core']:.2f} x the bare single-core rate   target >= "
          f"{TARGET_BATCH_VS_BARE:g}  [{verdict(ok)}]")

    report["policies"] = bench_policies(repeats)
    print("4. Switching policies: one 60 s run (paper scenario, best of "
          f"{repeats}) and one predictive evaluation:")
    for row in report["policies"]:
        print(f"   T_tilt {row['tilt_duration']:g} s: " + ", ".join(
            f"{name} {ms:.0f} ms" for name, ms in row["run_ms"].items())
              + f"; one evaluation {row['evaluation_ms']:.2f} ms")
    report["planner"] = bench_planner(repeats)
    print("   one servo planning tick (real-water-tilt-control, median): " + ", ".join(
        f"T_tilt {row['tilt_duration']:g} s {row['planning_ms']:.2f} ms ({row['rollout_ticks']} rollout ticks)"
        for row in report["planner"]))

    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    if args.write_docs:
        measured.write("speed", markdown_table(report, repeats), argv)
    return 0


def markdown_table(report: dict, repeats: int) -> str:
    """The report as docs/speed.md's table: measure, result, target."""
    cpp, ref, batch = report["cpp_simulate"], report["numpy_reference"], report["run_many"]
    paper2, paper1 = report["sweep"]
    rows = [
        (f"C++ closed loop (`tturt.simulate`, {T_END:g} s, {CONTROLLER}, {TILT_DURATION:g} s tilts), RK4 steps/s on "
         f"one core, best of {repeats}", f"{cpp['steps_per_s'] / 1e6:.2f} million ({cpp['best_wall_s'] * 1e3:.0f} ms a run)",
         f">= {TARGET_CPP_STEPS_PER_S / 1e6:g} million"),
        ("the same against a bare scalar RK4 of the plant (`_core.bare_rk4`: diagonal M, C(nu), quadratic D, J(eta), "
         "held force, no servo, controller or record), timed in turns",
         f"{cpp['ratio_vs_bare']:.2f} (the bare loop at {cpp['bare_rk4']['steps_per_s'] / 1e6:.1f} M steps/s)",
         f">= {TARGET_RATIO_VS_BARE:g}"),
        *[(f"realistic water ({policy}; seed {report['real_water']['seed']}: 0.15 s lag, current, CG offset, noise, "
           "model error) against the bare RK4 with the same terms (`_core.bare_rk4_real`), timed in turns",
           f"{report['real_water'][policy]['ratio_vs_bare']:.2f} ({report['real_water'][policy]['steps_per_s'] / 1e6:.2f}"
           f" M steps/s, {report['real_water'][policy]['best_wall_s'] * 1e3:.0f} ms a run; the bare loop at "
           f"{report['real_water']['bare_rk4_real']['steps_per_s'] / 1e6:.1f} M)", f">= {TARGET_RATIO_VS_BARE:g}")
          for policy in ("paper", "predictive")],
        (f"`run_many`, 2 workers, {batch['runs']} metrics-only runs, against the bare single-core rate",
         f"{batch['ratio_vs_bare_single_core']:.2f} x", f">= {TARGET_BATCH_VS_BARE:g} x"),
        ("pure-NumPy reference model", f"{ref['steps_per_s']:,.0f} steps/s", ""),
        ("C++ / NumPy", f"{report['ratio_cpp_vs_numpy']:,.0f} x", f">= {TARGET_RATIO_VS_NUMPY:,.0f} x"),
        (f"the paper's sweep ({paper2['runs']} runs x 60 s simulated), 2 workers / 1 worker",
         f"{paper2['best_wall_s']:.2f} / {paper1['best_wall_s']:.2f} s wall", f"< {TARGET_SWEEP_WALL_S:g} s"),
        (f"default sweep ({report['default_sweep']['runs']} runs), 2 workers",
         f"{report['default_sweep']['best_wall_s']:.2f} s wall", ""),
    ]
    for row in report["policies"]:
        names = " / ".join(row["run_ms"])
        rows.append((f"one 60 s run, T_tilt {row['tilt_duration']:g} s: {names}",
                     " / ".join(f"{ms:.0f}" for ms in row["run_ms"].values()) + " ms", ""))
    rows.append(("one predictive evaluation (both rollouts), T_tilt " +
                 " / ".join(f"{row['tilt_duration']:g}" for row in report["policies"]) + " s",
                 " / ".join(f"{row['evaluation_ms']:.2f}" for row in report["policies"]) + " ms", ""))
    rows.append(("one servo planning tick of the `real-water-tilt-control` preset (seven candidates), median, T_tilt " +
                 " / ".join(f"{row['tilt_duration']:g}" for row in report["planner"]) + " s",
                 " / ".join(f"{row['planning_ms']:.2f}" for row in report["planner"]) + " ms",
                 "< 10 ms (the daemon's period at 100 Hz)"))
    lines = ["| measure | result | target |", "|---|---|---|"] + [f"| {m} | {r} | {t} |" for m, r, t in rows]
    return "\n".join(lines)


if __name__ == "__main__":
    try:
        main()
    except Exception as exc:  # a report: say what went wrong, never fail the caller
        print(f"benchmark error: {exc!r}", file=sys.stderr)
    sys.exit(0)
