"""`tturt sweep`: controller variants over tilting durations, and its tables and files."""
from __future__ import annotations

import csv
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from ..model.scenarios import PAPER_TILT_DURATIONS, SCENARIOS
from ..model.library import PRESETS
from ..model.names import CONTROLLERS, LAW_DISPLAY, SWITCHING_POLICIES
from ..run.simulation import CONVERGENCE_WINDOW
from ..files.export import CSV_LINE_END
from ..run.runs import RunSpec, to_json
from .args import (check_tilt_duration, default, given, simulate_default)
from ..studies.sweep import (DEFAULT_VARIANTS, PRESET_GAINS, SWEEP_TILT_DURATIONS, check_variant, parse_variant, preset_variant,
                    sweep, trajectory_arrays)
from .common import (_positive_int, add_engine_option, add_force_option, add_plant_options, add_restrict_option, add_scenario_options,
                     add_water_option, output_session, plant_options_from_args)


TABLE_COLUMNS = ("controller", "switching", "gains", "T_tilt [ms]", "converged", "final max |d|", "mean |d| norm", "switches", "paper")


def format_table(records: list[dict]) -> str:
    rows = [TABLE_COLUMNS]
    for r in records:
        rows.append((
            LAW_DISPLAY.get(r["controller"], r["controller"]),
            r.get("switching_policy", "paper"),
            r.get("gains", "table1"),
            f"{r['tilt_duration'] * 1000:.0f}",
            "yes" if r["converged"] else ("DIVERGED" if r["diverged"] else "no"),
            f"{r['final_max_dimless']:.3f}",
            f"{r['mean_error_norm']:.3f}",
            str(r["switches"]),
            r["paper_claim"],
        ))
    widths = [max(len(row[i]) for row in rows) for i in range(len(TABLE_COLUMNS))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def format_comparison(records: list[dict]) -> str:
    """PD-SMC's mean error norm relative to PD per tilting duration (the paper's Fig 9 claim)."""
    by_key = {(r["controller"], r["tilt_duration"]): r for r in records
              if r.get("switching_policy") == "paper" and r.get("gains") == "table1"}
    lines = []
    for duration in sorted({r["tilt_duration"] for r in records}):
        pd, smc = by_key.get(("pd", duration)), by_key.get(("pdsmc", duration))
        if not (pd and smc):
            continue
        failed = [name for name, r in (("PD", pd), ("PD-SMC", smc))
                  if r["diverged"] or not math.isfinite(r["mean_error_norm"])]
        if failed or not pd["mean_error_norm"] > 0:
            why = f"{' and '.join(failed)} diverged" if failed else "PD's error norm is 0"
            lines.append(f"  {duration * 1000:5.0f} ms: n/a ({why})")
            continue
        change = 100.0 * (smc["mean_error_norm"] / pd["mean_error_norm"] - 1.0)
        lines.append(f"  {duration * 1000:5.0f} ms: PD-SMC error norm {change:+.0f}% vs PD")
    return "\n".join(lines)


def write_sweep_outputs(out: Path, scenario: str, results) -> list[Path]:
    from ..studies import plots  # matplotlib only when figures are wanted

    from .._version import __version__
    from ..run.runs import SCHEMA_VERSION

    out.mkdir(parents=True, exist_ok=True)
    records = [r.record() for r in results]
    written = [out / "results.json", out / "results.csv", out / "runs.npz", out / "timing.json"]
    # Deterministic files (identical reruns, identical bytes); wall-clock times apart.
    document = {"schema_version": SCHEMA_VERSION, "tturt_version": __version__, "scenario": scenario,
                "results": [{**to_json(rec), "spec": r.result.spec.to_dict()} for rec, r in zip(records, results)]}
    with open(written[0], "w") as f:
        json.dump(document, f, indent=2)
    with open(written[1], "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(records[0]), lineterminator=CSV_LINE_END)
        writer.writeheader()
        writer.writerows(records)
    with open(written[3], "w") as f:
        json.dump({"runs": [{"controller": r.case.controller, "switching_policy": r.case.switching_policy,
                             "gains": r.case.gains, "tilt_duration": r.case.tilt_duration,
                             "wall_time_s": r.wall_time} for r in results]}, f, indent=2)
    # Every trajectory, so nothing computed is lost (keys never collide: sweep.run_key).
    np.savez_compressed(written[2], **trajectory_arrays(results))

    figures = plots.sweep_figures(results, scenario)  # names never collide either
    for name, fig in figures.items():
        fig.savefig(out / name, dpi=110)
        written.append(out / name)
    return written


def cmd_sweep(args) -> int:
    with output_session(args.out, "tturt sweep", args.force):
        return _sweep(args)


def _sweep(args) -> int:
    from tqdm import tqdm

    options = {name: getattr(args, name) for name in ("t_end", "restrict_xy_in_vertical", "water", "preset")
               if given(getattr(args, name))}
    options.update(plant_options_from_args(args))
    if args.preset is not None and not given(args.variants):  # the preset's own variant, its gains
        variants = [preset_variant(args.preset)]
    else:
        gains = "table1" if args.preset is None else PRESET_GAINS  # a variant naming none
        variants = ([(c, "paper", gains) for c in args.controllers] if args.controllers
                    else [parse_variant(v, args.preset) for v in args.variants])
    if args.gains:  # one gain set (a name or a file, e.g. tturt tune's) for every variant
        variants = list(dict.fromkeys((c, p, args.gains) for c, p, _ in variants))
        for variant in variants:
            check_variant(*variant, preset=args.preset)
    for duration in args.durations:
        check_tilt_duration("--durations", duration)
    t_end = args.t_end if given(args.t_end) or args.scenario in SCENARIOS else \
        RunSpec.from_scenario(args.scenario).scenario_of().simulation.t_end
    check_sweep_memory(t_end, len(set(variants)) * len(set(args.durations)))
    executor = None
    if args.scheduler:
        from ..run.runs import connect

        executor = connect(args.scheduler)
    total = len(set(variants)) * len(args.durations)
    start = time.perf_counter()
    with tqdm(total=total, desc=f"sweep ({args.scenario})", unit="run", disable=args.quiet, file=sys.stderr) as bar:
        results = sweep(args.scenario, variants=variants, tilt_durations=args.durations, workers=args.workers,
                        executor=executor, on_done=lambda done: bar.update(done - bar.n), engine=args.engine,
                        **options)
    wall = time.perf_counter() - start
    records = [r.record() for r in results]
    steps = sum(r.result.rk4_steps for r in results)
    description = SCENARIOS[args.scenario].description if args.scenario in SCENARIOS else "a scenario file"
    print(f"Scenario '{args.scenario}': {description}" + (f", vehicle {args.vehicle}" if args.vehicle else ""))
    if args.restrict_xy_in_vertical:
        print("Plant: the paper's simplification, x and y held while the thrusters are vertical")
    print(f"converged = every dimensionless error < 1 over the last {CONVERGENCE_WINDOW:g} s of {t_end:g} s\n")
    print(format_table(records))
    comparison = format_comparison(records)
    if comparison:
        print("\nMean error norm, PD-SMC relative to PD (paper, experiments: -25%):")
        print(comparison)
    print(f"\n{len(results)} runs, {steps:,} RK4 steps in {wall:.2f} s wall ({args.workers} workers)")
    if args.out:
        written = write_sweep_outputs(Path(args.out), args.scenario, results)
        print(f"wrote {len(written)} files to {args.out}/: " + ", ".join(p.name for p in written))
    return 0


def check_sweep_memory(t_end: float, runs: int, control_period: float = 0.01) -> None:
    """sweep keeps every trajectory for its figures: refuse up front what would not fit."""
    from .._ext import _core

    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"--t-end must be a finite number > 0, got {t_end:g}")
    rows = math.ceil(t_end / control_period - 1e-9)
    need = rows * _core.RECORD_BYTES_PER_TICK * runs
    if need > _core.MAX_RECORD_BYTES:
        raise ValueError(f"--t-end {t_end:g}: the sweep keeps all {runs} trajectories for its figures "
                         f"({rows:,} rows each) and would need {need / 2**20:,.1f} MiB, more than the "
                         f"{_core.MAX_RECORD_BYTES / 2**20:,.0f} MiB allowed: lower --t-end or run fewer cases")


def _add_sweep_parser(sub) -> None:
    """`tturt sweep`: controller variants over tilting durations."""
    p = sub.add_parser("sweep", help="controllers and switching policies over tilting durations (Figs 5 and 9)")
    add_scenario_options(p, "start and set point, or a whole run whose controller, policy and tilt the sweep varies")
    p.add_argument("--durations", type=float, nargs="+", default=list(SWEEP_TILT_DURATIONS),
                   metavar="SECONDS", help="tilting durations, s (default: %(default)s; the paper's: "
                   + " ".join(f"{d:g}" for d in PAPER_TILT_DURATIONS) + ")")
    p.add_argument("--variants", nargs="+", metavar="LAW[/POLICY]",
                   default=default(["/".join(v) for v in DEFAULT_VARIANTS]),
                   help="controller/switching policy/gain set, e.g. pdsmc/predictive/tuned (default: %(default)s; "
                        f"laws: {', '.join(sorted(CONTROLLERS))}; policies: {', '.join(SWITCHING_POLICIES)}; "
                        "gains: table1, tuned)")
    p.add_argument("--controllers", nargs="+", choices=sorted(CONTROLLERS),
                   help="shorthand: these controllers with the paper's switching rule (replaces --variants)")
    p.add_argument("--t-end", type=float, default=simulate_default("t_end"), help="simulated time per run, s")
    p.add_argument("--workers", type=_positive_int, default=min(4, os.cpu_count() or 1),
                   help="parallel runs (default: %(default)s)")
    p.add_argument("--out", metavar="DIR", help="write results.json, results.csv, runs.npz, timing.json and "
                   "figures here")
    add_force_option(p)
    add_engine_option(p)
    p.add_argument("--gains", metavar="NAME|FILE", help="one gain set for every variant: 'table1', 'tuned' or a "
                   "gains JSON file such as tturt tune writes (default: each variant's own)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler (the distributed extra)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--preset", metavar="NAME|FILE",
                   help=f"a controller preset ({', '.join(PRESETS)}, or a YAML file) under every variant: the "
                        "variants' law and policy over it, its gains unless a variant or --gains names some "
                        "(default variant: the preset's own)")
    add_plant_options(p)
    add_water_option(p)
    add_restrict_option(p)
    p.set_defaults(func=cmd_sweep)
