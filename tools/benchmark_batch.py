#!/usr/bin/env python3
"""The batched engine against the scalar one and the bare scalar limit, on one core.

For still water (ideal thrusters) and real water (tturt.model.water's realistic draws:
60 N thrusters with a 0.15 s lag, a current, a CG offset, noise, model error), and per
switching policy, --runs random starts (60 s, metrics only) go through
_core.simulate_batch at 1 lane (the scalar engine: Simulate run by run) and at 2, 4 and 8
lanes, in one thread, best of --repeats, timed in turns with the bare scalar RK4 of the
same terms (benchmark.py's: _core.bare_rk4, _core.bare_rk4_real). Throughput is RK4 steps
per second, the predictive policy's rollout steps counted with the plant's.

Targets (issue 19): batched throughput per core >= 3x the bare scalar limit with AVX2, >= 5x
with AVX-512F where present. Every lane's metrics are checked equal to the scalar engine's
(an error otherwise). A report, not a test: exit 0 whatever the figures.

    python tools/benchmark_batch.py [--runs 48] [--repeats 3] [--json FILE] [--write-docs]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import benchmark  # tools/benchmark.py: the bare loops' terms
import measured
import tturt
from tturt._ext import _core
from tturt.model.water import WATERS
from tturt.run import simulation

TARGETS = {"avx2": 3.0, "avx512f": 5.0}
POLICIES = ("paper", "rate-gate", "predictive")
LANES = (1, 2, 4, 8)


def prepared_runs(water: str, policy: str, runs: int) -> list:
    """The core's arguments of `runs` random starts to the paper's set point."""
    scenario = tturt.SCENARIOS["simulation"]
    return [simulation.prepare(eta0=list(eta0), eta_d=list(scenario.eta_d), controller=benchmark.CONTROLLER,
                               tilt_duration=benchmark.TILT_DURATION, t_end=benchmark.T_END, switching_policy=policy,
                               water=water, seed=seed, record_every=0).core_args
            for seed, eta0 in enumerate(simulation.random_starts(runs, 7))]


def bare_rate(water: str, segments: int) -> callable:
    """A call of the bare loop of `segments` segments, and its steps."""
    scenario = tturt.SCENARIOS["simulation"]
    eta0, nu0 = np.asarray(scenario.eta0, dtype=float), np.zeros(6)
    if water == "still":
        tau = _core.thrust_matrix(0.0) @ np.asarray(benchmark.BARE_THRUST)
        return lambda: _core.bare_rk4(benchmark.BARE_SEGMENT_STEPS, eta0, nu0, tau, 0.001, segments)
    drawn = WATERS["realistic"].conditions(benchmark.REAL_WATER_SEED)
    vehicle = _core.VehicleParams()
    terms = dict(eta0=eta0, nu0=nu0, thrust0=np.zeros(4), b=_core.thrust_matrix(0.0),
                 f_cmd=np.asarray(benchmark.BARE_THRUST), time_constant=drawn["thrust_time_constant"],
                 current=np.asarray(drawn["current"], dtype=float), cg_offset=np.asarray(drawn["cg_offset"], dtype=float),
                 weight=vehicle.dry_mass * vehicle.gravity, noise_every=10, seed=1, repeats=segments)
    return lambda: _core.bare_rk4_real(benchmark.BARE_SEGMENT_STEPS, **terms)


def measure(water: str, policy: str, runs: int, repeats: int) -> dict:
    args = prepared_runs(water, policy, runs)
    reference = _core.simulate_batch(args, 1)
    steps = sum(log.rk4_steps + log.rollout_steps for log in reference)
    segments = 200
    bare = bare_rate(water, segments)
    bare()
    walls = {lanes: float("inf") for lanes in LANES}
    bare_wall = float("inf")
    for _ in range(repeats):  # in turns: a slow spell of the machine hits every width
        for lanes in LANES:
            start = time.perf_counter()
            logs = _core.simulate_batch(args, lanes)
            walls[lanes] = min(walls[lanes], time.perf_counter() - start)
            for i, (got, want) in enumerate(zip(logs, reference)):
                if repr(got.metrics) != repr(want.metrics) or got.switches != want.switches:
                    raise RuntimeError(f"{water} {policy}: run {i} at {lanes} lanes differs from the scalar engine")
        start = time.perf_counter()
        bare()
        bare_wall = min(bare_wall, time.perf_counter() - start)
    bare_steps_per_s = segments * benchmark.BARE_SEGMENT_STEPS / bare_wall
    return {"water": water, "policy": policy, "runs": runs, "rk4_steps": steps,
            "bare_steps_per_s": bare_steps_per_s,
            "lanes": {lanes: {"wall_s": wall, "steps_per_s": steps / wall, "vs_bare": steps / wall / bare_steps_per_s,
                              "vs_scalar": walls[1] / wall} for lanes, wall in walls.items()}}


def table(rows: list, isa: str) -> str:
    target = TARGETS.get(isa)
    head = "| water | policy | bare limit (M steps/s) | " + " | ".join(
        f"{lanes} lane{'s' if lanes > 1 else ''}" for lanes in LANES) + " |"
    lines = [head, "|" + "---|" * (3 + len(LANES))]
    for r in rows:
        cells = [f"{r['lanes'][lanes]['steps_per_s'] / 1e6:.2f} M = {r['lanes'][lanes]['vs_bare']:.2f} x"
                 + ("" if lanes == 1 else f" ({r['lanes'][lanes]['vs_scalar']:.2f} x scalar)") for lanes in LANES]
        lines.append(f"| {r['water']} | {r['policy']} | {r['bare_steps_per_s'] / 1e6:.2f} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(f"Instruction set: {isa} (widest {_core.batch_lanes()} lanes); target per core: "
                 + (f">= {target:g} x the bare limit" if target else "none for this set") + ".")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=48, help="random starts per cell (default: %(default)s)")
    ap.add_argument("--repeats", type=int, default=3, help="best of (default: %(default)s)")
    ap.add_argument("--policies", nargs="+", default=list(POLICIES), help="(default: %(default)s)")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--write-docs", action="store_true", help="also write docs/measured/speed-batch.md")
    args = ap.parse_args(argv)
    isa = _core.batch_instruction_set()
    print(f"tturt {tturt.__version__}: the batched engine on {isa}, {args.runs} runs a cell, one thread, "
          f"best of {args.repeats}", flush=True)
    rows = []
    for water in ("still", "realistic"):
        for policy in args.policies:
            rows.append(measure(water, policy, args.runs, args.repeats))
            r = rows[-1]
            print(f"  {water:9s} {policy:10s} bare {r['bare_steps_per_s'] / 1e6:.2f} M steps/s; " + ", ".join(
                f"{lanes}: {v['vs_bare']:.2f} x" for lanes, v in r["lanes"].items()), flush=True)
    text = table(rows, isa)
    print("\n" + text)
    if args.json:
        Path(args.json).write_text(json.dumps({"isa": isa, "rows": rows}, indent=1) + "\n")
    if args.write_docs:
        measured.write("speed-batch", text, argv)
    return 0


if __name__ == "__main__":
    try:
        main()
    except Exception as exc:  # a report: say what went wrong, never fail the caller
        print(f"benchmark_batch error: {exc!r}", file=sys.stderr)
    sys.exit(0)
