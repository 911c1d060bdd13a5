#!/usr/bin/env python3
"""Wall time and Python overhead of a big stability map (`tturt map`).

Runs the default map (PD-SMC; the paper's rule, rate gate, predictive; the nine default
tilting durations; 60 s runs) with enough random starts for --runs runs (default 10,000:
371 starts x 27 cells = 10,017 runs) on local threads, exactly as `tturt map` does
(stability_map.run_map + write_outputs: runs.jsonl, map.json, map.csv, figures), into a
temporary folder. It times every call of the C++ simulator (tturt._core.simulate, or
simulate_batch with --engine batched or auto, the default) and reports:

  - wall time of the whole map (specs, runs, statistics, files, figures) and of the runs alone;
  - the Python overhead: (wall x workers - sum of the C++ simulate times) / (wall x workers),
    over the runs alone and over the whole map, and per run in ms; split into the part in
    the workers' tasks (RunSpec.run's checks, result arrays, metrics) and the rest
    (scheduling, runs.jsonl, waiting for the GIL).

Targets: the 10,000-run map in <= 90 s on this 2-core machine, overhead < 5 %; with
--water realistic (every start its own real-water draw), <= 20 s.
A report, not a test: exit 0 whatever the numbers. It takes minutes at 10,000 runs.

    python tools/benchmark_map.py [--runs 10000] [--workers 2] [--gains table1] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

import measured  # tools/measured.py, beside this script
import tturt
from tturt import _core
from tturt.studies import stability_map

TARGET_WALL_S = 90.0
TARGET_REAL_WALL_S = 20.0
TARGET_OVERHEAD = 0.05


class CoreTimer:
    """Wraps tturt._core.simulate and simulate_batch (looked up at each call) to sum their
    wall time over every thread, counting the runs; the wrapper costs about a microsecond
    a call."""

    NAMES = ("simulate", "simulate_batch")

    def __init__(self):
        self.total = 0.0
        self.calls = 0
        self._lock = threading.Lock()
        self._originals = {}

    def __enter__(self):
        for name in self.NAMES:
            self._originals[name] = original = getattr(_core, name)

            def timed(*args, _original=original, _batch=name == "simulate_batch"):
                start = time.perf_counter()
                try:
                    return _original(*args)
                finally:
                    elapsed = time.perf_counter() - start
                    with self._lock:
                        self.total += elapsed
                        self.calls += len(args[0]) if _batch else 1

            setattr(_core, name, timed)
        return self

    def __exit__(self, *exc):
        for name, original in self._originals.items():
            setattr(_core, name, original)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=10_000, help="at least this many runs (default: %(default)s)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="threads (default: %(default)s)")
    ap.add_argument("--gains", default="table1", help="gain set of the map (default: %(default)s)")
    ap.add_argument("--t-end", type=float, default=60.0, help="s per run (default: %(default)g)")
    ap.add_argument("--water", default="still", choices=["still", "realistic"], help="(default: %(default)s)")
    ap.add_argument("--engine", default="auto", choices=["auto", "batched", "scalar"],
                    help="run_many's engine (default: %(default)s)")
    ap.add_argument("--out", help="keep the map here (default: a temporary folder, removed)")
    ap.add_argument("--json", help="write the numbers here")
    ap.add_argument("--write-docs", action="store_true", help="also write docs/measured/speed-map.md (docs/speed.md)")
    args = ap.parse_args(argv)

    cells = len(stability_map.DEFAULT_CONTROLLERS) * len(stability_map.DEFAULT_POLICIES) * len(
        stability_map.DEFAULT_DURATIONS)
    starts = math.ceil(args.runs / cells)
    settings = stability_map.MapSettings(starts=starts, t_end=args.t_end, gains=args.gains, water=args.water).checked()
    folder = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="tturt-map-bench-"))
    if args.out and (folder / "runs.jsonl").exists():
        print(f"{folder} already holds runs: a resumed map measures nothing; use an empty folder", file=sys.stderr)
        return 2
    print(f"map: {starts} starts x {cells} cells = {starts * cells} runs of {args.t_end:g} s, "
          f"{args.workers} threads, gains {args.gains}, {args.water} water, engine {args.engine}; tturt {tturt.__version__}, "
          f"{platform.machine()}, {os.cpu_count()} CPUs", flush=True)
    try:
        with CoreTimer() as core:
            start = time.perf_counter()
            result = stability_map.run_map(settings, folder, workers=args.workers, progress=True, engine=args.engine)
            written = stability_map.write_outputs(folder, result)
            wall = time.perf_counter() - start
        timing = result.timing
        runs = timing["ran"]
        runs_wall = timing["run_many_s"]
        in_tasks = timing["sum_run_wall_s"]
        report = {
            "runs": runs, "starts": starts, "cells": cells, "workers": args.workers, "t_end_s": args.t_end,
            "gains": args.gains, "water": args.water, "engine": args.engine, "tturt_version": tturt.__version__,
            "wall_s": wall, "runs_wall_s": runs_wall,
            "build_specs_s": timing["build_specs_s"], "statistics_s": timing["statistics_s"],
            "write_data_s": timing["write_data_s"], "figures_s": timing["figures_s"],
            "core_simulate_calls": core.calls, "sum_core_simulate_s": core.total,
            "mean_core_simulate_ms": 1e3 * core.total / max(core.calls, 1),
            "sum_task_s": in_tasks,
            "overhead_runs": 1.0 - core.total / (runs_wall * args.workers),
            "overhead_map": 1.0 - core.total / (wall * args.workers),
            "overhead_per_run_ms": 1e3 * (runs_wall * args.workers - core.total) / max(runs, 1),
            "overhead_in_tasks_per_run_ms": 1e3 * (in_tasks - core.total) / max(runs, 1),
            "overhead_outside_tasks_per_run_ms": 1e3 * (runs_wall * args.workers - in_tasks) / max(runs, 1),
            "map_json_bytes": (folder / "map.json").stat().st_size,
            "convergence": {f"{c['switching_policy']} {c['tilt_duration']:g}": c["convergence_rate"]
                            for c in result.cells},
        }
    finally:
        if not args.out:
            shutil.rmtree(folder, ignore_errors=True)
    if core.calls != runs:
        print(f"warning: {core.calls} simulator calls for {runs} runs", file=sys.stderr)

    def verdict(ok):
        return "meets" if ok else "MISSES"

    r = report
    target = TARGET_REAL_WALL_S if args.water == "realistic" else TARGET_WALL_S
    print(f"\n{r['runs']} runs, {r['workers']} workers")
    print(f"  whole map: {r['wall_s']:.1f} s wall (target <= {target:g} s: {verdict(r['wall_s'] <= target)})"
          f" = specs {r['build_specs_s']:.1f} + runs {r['runs_wall_s']:.1f} + statistics {r['statistics_s']:.1f}"
          f" + map.json/csv {r['write_data_s']:.1f} + figures {r['figures_s']:.1f} s")
    print(f"  C++ simulate: {r['sum_core_simulate_s']:.1f} s in {r['core_simulate_calls']} calls, "
          f"{r['mean_core_simulate_ms']:.2f} ms per run")
    print(f"  Python overhead over the runs: {100 * r['overhead_runs']:.1f} % (target < {100 * TARGET_OVERHEAD:g} %: "
          f"{verdict(r['overhead_runs'] < TARGET_OVERHEAD)}), {r['overhead_per_run_ms']:.2f} ms per run: "
          f"{r['overhead_in_tasks_per_run_ms']:.2f} ms in the tasks (checks, result arrays, metrics), "
          f"{r['overhead_outside_tasks_per_run_ms']:.2f} ms outside (scheduling, runs.jsonl, GIL)")
    print(f"  Python overhead over the whole map: {100 * r['overhead_map']:.1f} %")
    print(f"  map.json: {r['map_json_bytes'] / 1e6:.1f} MB; files: {', '.join(p.name for p in written)}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
        print(f"wrote {args.json}")
    if args.write_docs:
        measured.write("speed-map" if args.water == "still" else "speed-map-real", "\n".join([
            "| measure | result | target |", "|---|---|---|",
            f"| a {r['runs']:,}-run map ({r['starts']} starts x {r['cells']} cells, {r['t_end_s']:g} s runs, "
            f"{r['water']} water, {r['workers']} threads, engine {r['engine']}) | {r['wall_s']:.0f} s wall (runs "
            f"{r['runs_wall_s']:.0f} s, figures and files {r['write_data_s'] + r['figures_s']:.0f} s) | <= {target:g} s |",
            f"| its Python overhead per run (wall x workers minus the C++ time, over the runs) | "
            f"{100 * r['overhead_runs']:.1f} % ({r['overhead_per_run_ms']:.2f} ms a run) | < {100 * TARGET_OVERHEAD:g} % |",
        ]), argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
